// Unpacking `kiln serve` uploads: the tar variants and compressors read,
// every entry that could write or point outside the job's folder refused,
// the caps, and damaged or foreign archives.
#include <sys/stat.h>
#include <sys/sysmacros.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <set>
#include <span>
#include <string>
#include <vector>

#include <archive.h>
#include <archive_entry.h>
#include <fmt/format.h>
#include <gtest/gtest.h>

#include "baker/serve/upload.h"
#include "support/temp_dir.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

struct Entry {
  std::string path;
  unsigned type = AE_IFREG;
  std::string data;        // a file's bytes
  std::string link;        // a symbolic link's target
  std::string hardlink;    // a hard link's target
  bool utf8_path = false;  // stored as UTF-8 whatever the locale (pax only)
};

Entry entry(std::string path, unsigned type) {
  Entry e;
  e.path = std::move(path);
  e.type = type;
  return e;
}
Entry file(std::string path, std::string data) {
  Entry e = entry(std::move(path), AE_IFREG);
  e.data = std::move(data);
  return e;
}
Entry folder(std::string path) {
  return entry(std::move(path), AE_IFDIR);
}
Entry symlink(std::string path, std::string target) {
  Entry e = entry(std::move(path), AE_IFLNK);
  e.link = std::move(target);
  return e;
}
Entry hardlink(std::string path, std::string target) {
  Entry e = entry(std::move(path), AE_IFREG);
  e.hardlink = std::move(target);
  return e;
}

la_ssize_t append(archive*, void* out, const void* buffer, size_t size) {
  static_cast<std::string*>(out)->append(static_cast<const char*>(buffer), size);
  return la_ssize_t(size);
}

using FormatSetter = int (*)(archive*);

// An archive of `entries` written by libarchive in `format`, through
// `filter` when given.
std::string archive_of(const std::vector<Entry>& entries,
                       FormatSetter format = archive_write_set_format_pax_restricted,
                       FormatSetter filter = nullptr) {
  std::string out;
  archive* a = archive_write_new();
  EXPECT_EQ(format(a), ARCHIVE_OK) << archive_error_string(a);
  if (filter) {
    EXPECT_EQ(filter(a), ARCHIVE_OK) << archive_error_string(a);
    // As tar and bsdtar write compressed archives: not padded to whole
    // 10240-byte blocks after the compressor, which zstd would take for a
    // damaged second frame.
    archive_write_set_bytes_in_last_block(a, 1);
  }
  EXPECT_EQ(archive_write_open(a, &out, nullptr, append, nullptr), ARCHIVE_OK);
  for (const Entry& e : entries) {
    archive_entry* entry = archive_entry_new();
    archive_entry_set_pathname(entry, e.path.c_str());
    archive_entry_set_filetype(entry, e.type);
    archive_entry_set_perm(entry, e.type == AE_IFDIR ? 0755 : 0644);
    archive_entry_set_size(entry, la_int64_t(e.data.size()));
    if (!e.link.empty()) archive_entry_set_symlink(entry, e.link.c_str());
    if (!e.hardlink.empty()) archive_entry_set_hardlink(entry, e.hardlink.c_str());
    if (e.type == AE_IFCHR || e.type == AE_IFBLK) archive_entry_set_rdev(entry, makedev(1, 3));
    EXPECT_EQ(archive_write_header(a, entry), ARCHIVE_OK)
        << e.path << ": " << archive_error_string(a);
    if (!e.data.empty()) {
      EXPECT_EQ(archive_write_data(a, e.data.data(), e.data.size()), la_ssize_t(e.data.size()));
    }
    archive_entry_free(entry);
  }
  EXPECT_EQ(archive_write_close(a), ARCHIVE_OK) << archive_error_string(a);
  archive_write_free(a);
  return out;
}

std::string tar_of(const std::vector<Entry>& entries) {
  return archive_of(entries);
}

// One ustar header block, written by hand for what libarchive's writer
// refuses (an entry without a path) or cannot write in the C locale (a pax
// path in UTF-8).
std::string ustar_header(const std::string& name, char type, size_t size) {
  std::string h(512, '\0');
  auto put = [&](size_t at, const std::string& s) {
    std::copy(s.begin(), s.end(), h.begin() + at);
  };
  put(0, name);
  put(100, "0000644");
  put(108, "0000000");
  put(116, "0000000");
  put(124, fmt::format("{:011o}", size));
  put(136, "00000000000");
  h[156] = type;
  put(257, std::string("ustar\0"
                       "00",
                       8));
  put(148, "        ");
  unsigned sum = 0;
  for (char c : h) sum += static_cast<unsigned char>(c);
  put(148, fmt::format("{:06o}", sum));
  h[154] = '\0';
  return h;
}

// `data` padded to whole 512-byte tar blocks.
std::string blocks(std::string data) {
  data.resize((data.size() + 511) / 512 * 512, '\0');
  return data;
}

// A pax extended header record: "<length> <key>=<value>\n", the length
// counting its own digits.
std::string pax_record(const std::string& key, const std::string& value) {
  const std::string body = fmt::format(" {}={}\n", key, value);
  size_t length = body.size() + 1;
  while (std::to_string(length).size() + body.size() != length) ++length;
  return std::to_string(length) + body;
}

std::string bytes_of(size_t size, unsigned seed) {
  std::mt19937 random(seed);
  std::string s(size, '\0');
  for (char& c : s) c = static_cast<char>(random());
  return s;
}

std::vector<std::string> unpack(const std::string& bytes, const fs::path& dir,
                                const UploadLimits& limits = {}) {
  return unpack_tar(std::span(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()), dir,
                    limits);
}

// The error unpacking `bytes` throws; fails the test when it throws none.
UploadError refusal(const std::string& bytes, const fs::path& dir,
                    const UploadLimits& limits = {}) {
  try {
    unpack(bytes, dir, limits);
  } catch (const UploadError& e) {
    return e;
  }
  ADD_FAILURE() << "the upload was unpacked";
  return UploadError(0, "");
}

bool contains(const char* text, const std::string& part) {
  return std::string(text).find(part) != std::string::npos;
}

std::string content(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// Every path below `dir`, relative and '/'-separated, folders included.
std::set<std::string> tree(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    out.insert(e.path().lexically_relative(dir).generic_string());
  return out;
}

// A job folder inside a scratch folder, so that a test can check nothing
// was written beside it.
struct JobDir {
  test::TempDir scratch;
  fs::path path = scratch.path() / "job";
  JobDir() { fs::create_directory(path); }
};

TEST(ServeUpload, UnpacksFilesAndFoldersWithTheirExactBytes) {
  JobDir job;
  const std::string big = bytes_of(300000, 1);  // more than one read of the data
  const std::string nuls("\0a\0b\n\r\0", 7);
  const auto files = unpack(tar_of({folder("textures/"), file("textures/wood.png", big),
                                    file("project.json", "{\"ops\": []}\n"), file("empty.txt", ""),
                                    file("deep/er/still/x.bin", nuls), folder("unused")}),
                            job.path);
  EXPECT_EQ(files, (std::vector<std::string>{"deep/er/still/x.bin", "empty.txt", "project.json",
                                             "textures/wood.png"}));
  EXPECT_EQ(content(job.path / "textures/wood.png"), big);
  EXPECT_EQ(content(job.path / "project.json"), "{\"ops\": []}\n");
  EXPECT_EQ(content(job.path / "empty.txt"), "");
  EXPECT_EQ(content(job.path / "deep/er/still/x.bin"), nuls);
  EXPECT_TRUE(fs::is_directory(job.path / "unused"));
  EXPECT_EQ(
      tree(job.path),
      (std::set<std::string>{"deep", "deep/er", "deep/er/still", "deep/er/still/x.bin", "empty.txt",
                             "project.json", "textures", "textures/wood.png", "unused"}));
  EXPECT_EQ(tree(job.scratch.path()).count("project.json"), 0u);
}

TEST(ServeUpload, WritesFilesReadableAndNotExecutable) {
  JobDir job;
  unpack(tar_of({file("run.sh", "#!/bin/sh\n")}), job.path);
  struct stat st {};
  ASSERT_EQ(::stat((job.path / "run.sh").c_str(), &st), 0);
  EXPECT_TRUE(S_ISREG(st.st_mode));
  EXPECT_EQ(st.st_mode & 0111, 0u);
  EXPECT_NE(st.st_mode & 0400, 0u);
}

struct Compression {
  const char* name;
  FormatSetter filter;
};

class ServeUploadCompressed : public testing::TestWithParam<Compression> {};

TEST_P(ServeUploadCompressed, UnpacksACompressedTar) {
  JobDir job;
  const std::string data = bytes_of(100000, 2) + std::string(100000, 'x');
  const std::string bytes = archive_of({folder("a"), file("a/b.bin", data)},
                                       archive_write_set_format_pax_restricted, GetParam().filter);
  EXPECT_LT(bytes.size(), data.size());
  EXPECT_EQ(unpack(bytes, job.path), std::vector<std::string>{"a/b.bin"});
  EXPECT_EQ(content(job.path / "a/b.bin"), data);
}

INSTANTIATE_TEST_SUITE_P(Filters, ServeUploadCompressed,
                         testing::Values(Compression{"gzip", archive_write_add_filter_gzip},
                                         Compression{"bzip2", archive_write_add_filter_bzip2},
                                         Compression{"xz", archive_write_add_filter_xz},
                                         Compression{"zstd", archive_write_add_filter_zstd}),
                         [](const auto& info) { return std::string(info.param.name); });

struct TarFormat {
  const char* name;
  FormatSetter format;
};

class ServeUploadTarFormat : public testing::TestWithParam<TarFormat> {};

TEST_P(ServeUploadTarFormat, UnpacksEveryTarVariantWithLongPaths) {
  JobDir job;
  // Past ustar's 100-byte name field: GNU tar and pax store it in an extra
  // header, ustar in its prefix field.
  const std::string long_path = std::string(80, 'd') + "/" + std::string(90, 'f') + ".txt";
  const auto files = unpack(
      archive_of({file("short.txt", "s"), file(long_path, "long")}, GetParam().format), job.path);
  EXPECT_EQ(files, (std::vector<std::string>{long_path, "short.txt"}));
  EXPECT_EQ(content(job.path / long_path), "long");
}

INSTANTIATE_TEST_SUITE_P(Formats, ServeUploadTarFormat,
                         testing::Values(TarFormat{"ustar", archive_write_set_format_ustar},
                                         TarFormat{"gnutar", archive_write_set_format_gnutar},
                                         TarFormat{"pax", archive_write_set_format_pax},
                                         TarFormat{"pax_restricted",
                                                   archive_write_set_format_pax_restricted}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(ServeUpload, KeepsNonAsciiNamesByteForByte) {
  JobDir job;
  const std::string name = "t\xC3\xA9xtures/\xE6\x9C\xA8.png";  // "téxtures/木.png"
  // ustar keeps the name's bytes; pax stores UTF-8, which the test's C
  // locale cannot represent.
  EXPECT_EQ(unpack(archive_of({file(name, "wood")}, archive_write_set_format_ustar), job.path),
            std::vector<std::string>{name});
  EXPECT_EQ(content(job.path / name), "wood");
  JobDir pax_job;
  const std::string record = pax_record("path", name);
  const std::string pax = ustar_header("PaxHeaders/x", 'x', record.size()) + blocks(record) +
                          ustar_header("x", '0', 4) + blocks("wood") + std::string(1024, '\0');
  EXPECT_EQ(unpack(pax, pax_job.path), std::vector<std::string>{name});
  EXPECT_EQ(content(pax_job.path / name), "wood");
}

TEST(ServeUpload, NormalisesDotSlashPrefixesAndDotComponents) {
  JobDir job;
  // As `tar -C dir -cf x .` writes it: "./" first, every path below it.
  const auto files = unpack(tar_of({folder("./"), folder("./lib/"), file("./lib/./a.txt", "a"),
                                    file("./b.txt", "b"), folder("."), file("c//d.txt", "d")}),
                            job.path);
  EXPECT_EQ(files, (std::vector<std::string>{"b.txt", "c/d.txt", "lib/a.txt"}));
  EXPECT_EQ(tree(job.path), (std::set<std::string>{"b.txt", "c", "c/d.txt", "lib", "lib/a.txt"}));
}

TEST(ServeUpload, AcceptsAFolderEntryTwiceAndAfterItsFiles) {
  JobDir job;
  EXPECT_EQ(unpack(tar_of({file("a/b.txt", "b"), folder("a"), folder("a/")}), job.path),
            std::vector<std::string>{"a/b.txt"});
}

TEST(ServeUpload, RefusesDotDotAndWritesNothingOutsideTheFolder) {
  for (const std::string path : {"lib/../../escape.txt", "../escape.txt", "a/..", ".."}) {
    JobDir job;
    const UploadError e = refusal(tar_of({file("ok.txt", "ok"), file(path, "x")}), job.path);
    EXPECT_EQ(e.status, 400);
    EXPECT_EQ(std::string(e.what()), "entry '" + path + "': a path may not contain '..'");
    EXPECT_EQ(tree(job.scratch.path()), (std::set<std::string>{"job", "job/ok.txt"})) << path;
  }
}

TEST(ServeUpload, RefusesAnAbsolutePath) {
  JobDir job;
  const std::string outside = (job.scratch.path() / "escape.txt").string();
  const UploadError e = refusal(tar_of({file(outside, "x")}), job.path);
  EXPECT_EQ(e.status, 400);
  EXPECT_EQ(std::string(e.what()), "entry '" + outside + "': a path may not be absolute");
  EXPECT_EQ(tree(job.scratch.path()), std::set<std::string>{"job"});
}

TEST(ServeUpload, RefusesABackslashSayingPathsAreSlashSeparated) {
  JobDir job;
  const UploadError e = refusal(tar_of({file("lib\\a.txt", "a")}), job.path);
  EXPECT_EQ(e.status, 400);
  EXPECT_TRUE(contains(e.what(), "entry 'lib\\a.txt': ")) << e.what();
  EXPECT_TRUE(contains(e.what(), "'/'-separated")) << e.what();
  EXPECT_TRUE(tree(job.path).empty());
}

TEST(ServeUpload, RefusesAnEntryWithoutAPath) {
  JobDir job;
  const std::string bytes = ustar_header("a.txt", '0', 1) + blocks("a") + ustar_header("", '0', 0) +
                            std::string(1024, '\0');
  const UploadError e = refusal(bytes, job.path);
  EXPECT_EQ(e.status, 400);
  EXPECT_EQ(std::string(e.what()), "entry '': an entry needs a path");
}

TEST(ServeUpload, RefusesASymbolicLinkSuggestingDereference) {
  JobDir job;
  // The classic escape: a link out of the folder, then a file through it.
  const UploadError e = refusal(
      tar_of({symlink("lib", job.scratch.path().string()), file("lib/escape.txt", "x")}), job.path);
  EXPECT_EQ(e.status, 400);
  EXPECT_TRUE(contains(e.what(), "entry 'lib': symbolic links are not accepted")) << e.what();
  EXPECT_TRUE(contains(e.what(), "tar --dereference (-h) --hard-dereference")) << e.what();
  EXPECT_EQ(tree(job.scratch.path()), std::set<std::string>{"job"});
}

TEST(ServeUpload, RefusesAHardLink) {
  JobDir job;
  const UploadError e = refusal(tar_of({file("a.txt", "a"), hardlink("b.txt", "a.txt")}), job.path);
  EXPECT_EQ(e.status, 400);
  EXPECT_TRUE(contains(e.what(), "entry 'b.txt': hard links are not accepted")) << e.what();
  EXPECT_TRUE(contains(e.what(), "--hard-dereference")) << e.what();
  EXPECT_EQ(tree(job.path), std::set<std::string>{"a.txt"});
}

TEST(ServeUpload, RefusesFifosAndDevices) {
  for (const auto& [type, what] : std::vector<std::pair<unsigned, std::string>>{
           {AE_IFIFO, "a FIFO"}, {AE_IFCHR, "a character device"}, {AE_IFBLK, "a block device"}}) {
    JobDir job;
    const UploadError e = refusal(tar_of({entry("dev/null", type)}), job.path);
    EXPECT_EQ(e.status, 400);
    EXPECT_EQ(std::string(e.what()),
              "entry 'dev/null': only files and folders are accepted, and this is " + what);
    EXPECT_TRUE(tree(job.path).empty());
  }
}

TEST(ServeUpload, RefusesASecondEntryOfOnePath) {
  JobDir job;
  const UploadError e =
      refusal(tar_of({file("a.txt", "first"), file("./a.txt", "second")}), job.path);
  EXPECT_EQ(e.status, 400);
  EXPECT_EQ(std::string(e.what()), "entry './a.txt': the archive holds this file twice");
  EXPECT_EQ(content(job.path / "a.txt"), "first");
}

TEST(ServeUpload, RefusesAFileWhereAFolderIsAndTheOtherWayRound) {
  struct Case {
    std::vector<Entry> entries;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{folder("a"), file("a", "x")}, "entry 'a': a folder of this path is earlier in the archive"},
      {{file("a/b.txt", "b"), file("a", "x")},
       "entry 'a': a folder of this path is earlier in the archive"},
      {{file("a", "x"), folder("a/")}, "entry 'a/': a file of this path is earlier in the archive"},
      {{file("a", "x"), file("a/b.txt", "b")},
       "entry 'a/b.txt': 'a' is a file earlier in the archive, not a folder"},
  };
  for (const Case& c : cases) {
    JobDir job;
    const UploadError e = refusal(tar_of(c.entries), job.path);
    EXPECT_EQ(e.status, 400);
    EXPECT_EQ(std::string(e.what()), c.message);
  }
}

TEST(ServeUpload, RefusesPathsTooLongOrTooDeep) {
  JobDir job;
  // 1024 bytes in components a filesystem takes: accepted.
  std::string longest(200, 'a');
  for (int i = 0; i < 4; ++i) {
    longest += '/';
    longest.append(200, char('b' + i));
  }
  longest += '/';
  longest.append(1024 - longest.size(), 'z');
  ASSERT_EQ(longest.size(), 1024u);
  EXPECT_EQ(unpack(tar_of({file(longest, "x")}), job.path), std::vector<std::string>{longest});

  const UploadError too_long = refusal(tar_of({file(longest + "z", "x")}), job.path);
  EXPECT_EQ(too_long.status, 400);
  EXPECT_TRUE(contains(too_long.what(), "a path may not be longer than 1024 bytes"))
      << too_long.what();

  std::string deepest;
  for (int i = 1; i < 64; ++i) deepest += "d/";
  deepest += 'f';
  EXPECT_EQ(unpack(tar_of({file(deepest, "x")}), job.path), std::vector<std::string>{deepest});
  const UploadError too_deep = refusal(tar_of({file(fmt::format("d/{}", deepest), "x")}), job.path);
  EXPECT_EQ(too_deep.status, 400);
  EXPECT_TRUE(contains(too_deep.what(), "a path may not be more than 64 folders deep"))
      << too_deep.what();
}

TEST(ServeUpload, RefusesOneEntryOverTheSizeCapBeforeWritingIt) {
  JobDir job;
  const UploadError e = refusal(
      archive_of({file("small.txt", std::string(100, 's')), file("big.bin", bytes_of(5000, 3))},
                 archive_write_set_format_pax_restricted, archive_write_add_filter_gzip),
      job.path, {.max_bytes = 1000});
  EXPECT_EQ(e.status, 413);
  EXPECT_EQ(std::string(e.what()),
            "the upload unpacks to more than 1000 bytes (the server's --max-upload): entry "
            "'big.bin' goes past it");
  EXPECT_EQ(tree(job.path), std::set<std::string>{"small.txt"});
}

TEST(ServeUpload, SizeCapCountsTheWholeUpload) {
  std::vector<Entry> entries;
  for (int i = 0; i < 10; ++i)
    entries.push_back(file(fmt::format("f{}.txt", i), std::string(100, 'x')));
  {
    JobDir job;
    EXPECT_EQ(unpack(tar_of(entries), job.path, {.max_bytes = 1000}).size(), 10u);
  }
  entries.push_back(file("last.txt", "x"));
  JobDir job;
  const UploadError e = refusal(tar_of(entries), job.path, {.max_bytes = 1000});
  EXPECT_EQ(e.status, 413);
  EXPECT_TRUE(contains(e.what(), "more than 1000 bytes (the server's --max-upload)")) << e.what();
  EXPECT_TRUE(contains(e.what(), "'last.txt'")) << e.what();
}

TEST(ServeUpload, RefusesMoreEntriesThanTheCap) {
  std::vector<Entry> entries = {folder("a")};
  for (int i = 0; i < 4; ++i) entries.push_back(file(fmt::format("a/{}.txt", i), ""));
  {
    JobDir job;
    EXPECT_EQ(unpack(tar_of(entries), job.path, {.max_entries = 5}).size(), 4u);
  }
  entries.push_back(folder("b"));
  JobDir job;
  const UploadError e = refusal(tar_of(entries), job.path, {.max_entries = 5});
  EXPECT_EQ(e.status, 413);
  EXPECT_EQ(std::string(e.what()),
            "the upload has more than 5 entries (the server's --max-upload-entries)");
}

TEST(ServeUpload, RefusesBytesThatAreNoTarArchive) {
  JobDir job;
  const std::string zip = archive_of({file("a.txt", "a")}, archive_write_set_format_zip);
  const std::string gzipped_text =
      archive_of({file("a.txt", std::string(2000, 't'))}, archive_write_set_format_raw,
                 archive_write_add_filter_gzip);
  for (const std::string& bytes : {bytes_of(4096, 4), zip, gzipped_text, std::string("hello")}) {
    const UploadError e = refusal(bytes, job.path);
    EXPECT_EQ(e.status, 400);
    EXPECT_TRUE(contains(e.what(), "not a tar archive: ")) << e.what();
  }
  EXPECT_STREQ(refusal("", job.path).what(), "not a tar archive: the upload is empty");
  EXPECT_TRUE(tree(job.path).empty());
}

TEST(ServeUpload, RefusesATruncatedArchiveNamingTheEntry) {
  JobDir job;
  const std::string whole =
      tar_of({file("a.txt", "a"), file("b.bin", bytes_of(10000, 5)), file("c.txt", "c")});
  const std::string cut = whole.substr(0, 3 * 512 + 4000);  // inside b.bin's data
  const UploadError e = refusal(cut, job.path);
  EXPECT_EQ(e.status, 400);
  EXPECT_TRUE(contains(e.what(), "damaged archive at entry 'b.bin': ")) << e.what();
}

TEST(ServeUpload, RefusesADamagedHeaderNamingTheEntryBefore) {
  JobDir job;
  std::string bytes = tar_of({file("a.txt", "a"), file("b.txt", "b")});
  const size_t b_header = bytes.find("b.txt");
  ASSERT_NE(b_header, std::string::npos);
  bytes[b_header] = 'c';  // the checksum no longer matches
  const UploadError e = refusal(bytes, job.path);
  EXPECT_EQ(e.status, 400);
  EXPECT_TRUE(contains(e.what(), "damaged archive after entry 'a.txt': ")) << e.what();
}

TEST(ServeUpload, UnpacksAnEmptyArchiveToNothing) {
  JobDir job;
  EXPECT_TRUE(unpack(tar_of({}), job.path).empty());
  EXPECT_TRUE(unpack(archive_of({folder("./")}, archive_write_set_format_gnutar,
                                archive_write_add_filter_gzip),
                     job.path)
                  .empty());
  EXPECT_TRUE(tree(job.path).empty());
}

}  // namespace
}  // namespace kiln
