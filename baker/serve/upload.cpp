// Unpacking a `kiln serve` upload.
//
// libarchive reads the archive because "a tar archive" is several formats
// (v7, ustar, pax, GNU tar with its long names and sparse files), usually
// inside a compressor, and reading all of them right is a project of its
// own. Its extract-to-disk API is not used: every path is checked here first
// and every file written here, so nothing in the archive chooses where bytes
// land.
#include "baker/serve/upload.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <map>
#include <memory>
#include <string_view>
#include <system_error>
#include <utility>

#include <archive.h>
#include <archive_entry.h>
#include <fmt/format.h>

namespace kiln {
namespace {

// No project needs more; past these the filesystem's own limits (NAME_MAX,
// PATH_MAX) would refuse the path with a less useful message.
constexpr size_t kMaxPathBytes = 1024;
constexpr size_t kMaxPathDepth = 64;

// A path over the limit is shortened in messages: it could be a megabyte.
std::string in_single_quotes(std::string_view path) {
  constexpr size_t kShown = 200;
  if (path.size() <= kShown) return fmt::format("'{}'", path);
  return fmt::format("'{}...'", path.substr(0, kShown));
}

[[noreturn]] void refuse_entry(std::string_view path, std::string_view why) {
  throw UploadError(400, fmt::format("entry {}: {}", in_single_quotes(path), why));
}

std::string error_of(archive* a) {
  const char* text = archive_error_string(a);
  return text ? text : "unknown error";
}

[[noreturn]] void refuse_size(const UploadLimits& limits, std::string_view path) {
  throw UploadError(413, fmt::format("the upload unpacks to more than {} bytes (the server's "
                                     "--max-upload): entry {} goes past it",
                                     limits.max_bytes, in_single_quotes(path)));
}

// The entry's path relative to the upload folder: '/'-separated, without
// empty or "." components, "" for the folder itself. Refuses every path that
// could name something outside the folder. (A NUL cannot occur: libarchive
// hands the path over as a C string.)
std::string relative_path(std::string_view raw) {
  if (raw.empty()) refuse_entry(raw, "an entry needs a path");
  if (raw.size() > kMaxPathBytes)
    refuse_entry(raw, fmt::format("a path may not be longer than {} bytes", kMaxPathBytes));
  // An archive made on Windows can separate folders with '\'; read as part
  // of a name, its files would not land where their author meant.
  if (raw.find('\\') != std::string_view::npos)
    refuse_entry(raw, "a path may not contain '\\': paths in the archive are '/'-separated");
  if (raw.front() == '/') refuse_entry(raw, "a path may not be absolute");
  std::string path;
  size_t depth = 0;
  size_t begin = 0;
  while (begin <= raw.size()) {
    size_t end = std::min(raw.find('/', begin), raw.size());
    std::string_view part = raw.substr(begin, end - begin);
    begin = end + 1;
    if (part.empty() || part == ".") continue;
    if (part == "..") refuse_entry(raw, "a path may not contain '..'");
    if (++depth > kMaxPathDepth)
      refuse_entry(raw, fmt::format("a path may not be more than {} folders deep", kMaxPathDepth));
    if (!path.empty()) path += '/';
    path += part;
  }
  return path;
}

// Links are refused rather than resolved: a link's target is where a later
// entry, or the bake reading the project, would write or read, and it can be
// anywhere. Devices, FIFOs and sockets are no project's files.
void require_file_or_folder(archive_entry* entry, std::string_view path) {
  if (const char* target = archive_entry_hardlink(entry))
    refuse_entry(path, fmt::format("hard links are not accepted (this one is to {}); archive "
                                   "each file's own bytes, e.g. with tar --hard-dereference",
                                   in_single_quotes(target)));
  const char* what = nullptr;
  switch (archive_entry_filetype(entry)) {
    case AE_IFREG:
    case AE_IFDIR:
      return;
    case AE_IFLNK: {
      // GNU tar's -h alone stores a link and its target as hard links,
      // which are refused too, hence both options.
      const char* target = archive_entry_symlink(entry);
      refuse_entry(path, fmt::format("symbolic links are not accepted (this one is to {}); "
                                     "archive the files they point to instead, e.g. with tar "
                                     "--dereference (-h) --hard-dereference",
                                     in_single_quotes(target ? target : "")));
    }
    case AE_IFCHR:
      what = "a character device";
      break;
    case AE_IFBLK:
      what = "a block device";
      break;
    case AE_IFIFO:
      what = "a FIFO";
      break;
    case AE_IFSOCK:
      what = "a socket";
      break;
    default:
      what = "of an unknown type";
      break;
  }
  refuse_entry(path, fmt::format("only files and folders are accepted, and this is {}", what));
}

enum class Kind { file, folder };

// Records `path`, and the folders above it, as `kind`. A second file of one
// path, or a file where a folder is or the other way round, is refused
// rather than letting whichever entry came last win.
void claim(std::map<std::string, Kind>& claimed, const std::string& path, std::string_view raw,
           Kind kind) {
  for (size_t slash = path.find('/'); slash != std::string::npos;
       slash = path.find('/', slash + 1)) {
    auto above = claimed.try_emplace(path.substr(0, slash), Kind::folder).first;
    if (above->second == Kind::file)
      refuse_entry(raw, fmt::format("{} is a file earlier in the archive, not a folder",
                                    in_single_quotes(above->first)));
  }
  auto [it, added] = claimed.try_emplace(path, kind);
  if (added || (it->second == Kind::folder && kind == Kind::folder)) return;
  if (it->second == Kind::folder)
    refuse_entry(raw, "a folder of this path is earlier in the archive");
  refuse_entry(raw, kind == Kind::file ? "the archive holds this file twice"
                                       : "a file of this path is earlier in the archive");
}

[[noreturn]] void throw_errno(std::string_view doing, const std::filesystem::path& target) {
  throw std::system_error(errno, std::generic_category(),
                          fmt::format("{} '{}'", doing, target.string()));
}

class FileDescriptor {
 public:
  explicit FileDescriptor(int fd) : fd_(fd) {}
  ~FileDescriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

void write_all(int fd, const char* data, size_t size, const std::filesystem::path& target) {
  while (size > 0) {
    ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw_errno("cannot write", target);
    data += n;
    size -= size_t(n);
  }
}

// Writes the current entry's data to `target`, adding what it writes to
// `bytes`. O_EXCL|O_NOFOLLOW: the file must be new, so no entry can write
// through a name something else made.
void write_file(archive* a, const std::filesystem::path& target, std::string_view raw,
                uint64_t& bytes, const UploadLimits& limits) {
  FileDescriptor fd(
      ::open(target.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644));
  if (fd.get() < 0) throw_errno("cannot create", target);
  std::vector<char> buffer(size_t(1) << 16);
  for (;;) {
    la_ssize_t n = archive_read_data(a, buffer.data(), buffer.size());
    if (n == 0) break;
    if (n < 0)
      throw UploadError(
          400, fmt::format("damaged archive at entry {}: {}", in_single_quotes(raw), error_of(a)));
    // Counted as read, not as declared: a sparse file's holes unpack too.
    bytes += uint64_t(n);
    if (bytes > limits.max_bytes) refuse_size(limits, raw);
    write_all(fd.get(), buffer.data(), size_t(n), target);
  }
  if (::close(fd.release()) != 0) throw_errno("cannot write", target);
}

std::string entry_path(archive_entry* entry) {
  // The UTF-8 form is there when the locale cannot represent the name.
  const char* path = archive_entry_pathname(entry);
  if (!path) path = archive_entry_pathname_utf8(entry);
  return path ? path : "";
}

}  // namespace

std::vector<std::string> unpack_tar(std::span<const uint8_t> bytes,
                                    const std::filesystem::path& dir, const UploadLimits& limits) {
  if (bytes.empty()) throw UploadError(400, "not a tar archive: the upload is empty");
  std::unique_ptr<archive, decltype(&archive_read_free)> reader(archive_read_new(),
                                                                archive_read_free);
  if (!reader) throw std::bad_alloc();
  archive* a = reader.get();
  // The compressors libarchive decodes in-process, not every filter: a few
  // (lrzip, lzop, grzip) would run an external program on the upload.
  archive_read_support_filter_gzip(a);
  archive_read_support_filter_bzip2(a);
  archive_read_support_filter_xz(a);
  archive_read_support_filter_zstd(a);
  // Every tar variant (v7, ustar, pax, GNU) and no other format.
  archive_read_support_format_tar(a);
  if (archive_read_open_memory(a, bytes.data(), bytes.size()) != ARCHIVE_OK)
    throw UploadError(400, fmt::format("not a tar archive: {}", error_of(a)));

  std::map<std::string, Kind> claimed;
  std::vector<std::string> files;
  uint64_t written = 0;
  size_t entries = 0;
  std::string raw;  // the last entry's path as the archive spells it, for messages
  for (;;) {
    archive_entry* entry = nullptr;
    const int status = archive_read_next_header(a, &entry);
    if (status == ARCHIVE_EOF) break;
    // ARCHIVE_WARN still delivers the entry (e.g. a name the locale cannot
    // represent); ARCHIVE_RETRY, a bad header checksum, does not.
    if (status != ARCHIVE_OK && status != ARCHIVE_WARN) {
      if (entries == 0) throw UploadError(400, fmt::format("damaged archive: {}", error_of(a)));
      throw UploadError(400, fmt::format("damaged archive after entry {}: {}",
                                         in_single_quotes(raw), error_of(a)));
    }
    if (++entries > limits.max_entries)
      throw UploadError(413, fmt::format("the upload has more than {} entries (the server's "
                                         "--max-upload-entries)",
                                         limits.max_entries));
    raw = entry_path(entry);
    const std::string path = relative_path(raw);
    require_file_or_folder(entry, raw);
    // Refused before reading: a compressed upload can declare far more than
    // it is, and writing it first would fill the disk for nothing.
    if (archive_entry_size_is_set(entry) && archive_entry_size(entry) > 0 &&
        uint64_t(archive_entry_size(entry)) > limits.max_bytes - written)
      refuse_size(limits, raw);
    const bool folder = archive_entry_filetype(entry) == AE_IFDIR;
    if (path.empty()) {
      if (folder) continue;  // "." or "./": the upload folder itself
      refuse_entry(raw, "the path names no file");
    }
    claim(claimed, path, raw, folder ? Kind::folder : Kind::file);
    // Every folder on the way was made here (links are refused), so creating
    // them cannot follow anything out of `dir`.
    const std::filesystem::path target = dir / path;
    std::error_code ec;
    std::filesystem::create_directories(folder ? target : target.parent_path(), ec);
    if (ec)
      throw std::system_error(ec, fmt::format("cannot create the folder of '{}'", target.string()));
    if (!folder) {
      write_file(a, target, raw, written, limits);
      files.push_back(path);
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace kiln
