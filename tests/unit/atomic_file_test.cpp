#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "formats/io/atomic_file.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;

TEST(WriteFileIfChanged, LeavesAFileWithTheSameBytesAloneAndReplacesAnyOther) {
  kiln::test::TempDir dir;
  const fs::path p = dir.path() / "sub" / "out.bin";
  std::vector<uint8_t> bytes(3 << 20);  // more than one comparison block
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = uint8_t(i * 7 + 3);
  EXPECT_TRUE(kiln::write_file_if_changed(p, bytes));  // creates the directory too
  EXPECT_EQ(kiln::read_file_bytes(p), bytes);
  const auto old_time = fs::file_time_type::clock::now() - std::chrono::hours(24);
  fs::last_write_time(p, old_time);

  EXPECT_FALSE(kiln::write_file_if_changed(p, bytes));
  EXPECT_EQ(fs::last_write_time(p), old_time);

  // The same size, one byte different near the end of the last block.
  bytes[bytes.size() - 2] ^= 1;
  EXPECT_TRUE(kiln::write_file_if_changed(p, bytes));
  EXPECT_EQ(kiln::read_file_bytes(p), bytes);
  EXPECT_NE(fs::last_write_time(p), old_time);

  bytes.pop_back();
  EXPECT_TRUE(kiln::write_file_if_changed(p, bytes));
  EXPECT_EQ(kiln::read_file_bytes(p), bytes);
  const std::vector<uint8_t> empty;
  EXPECT_TRUE(kiln::write_file_if_changed(p, empty));
  EXPECT_FALSE(kiln::write_file_if_changed(p, empty));
  // No temporary files are left beside the output.
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(p.parent_path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1u);
}

std::vector<uint8_t> bytes_of(const std::string& s) {
  return {s.begin(), s.end()};
}

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(StagedFiles, NothingReachesAFinalNameBeforeCommitAndDiscardRemovesTheTemporaries) {
  kiln::test::TempDir dir;
  const fs::path a = dir.path() / "a.png", b = dir.path() / "b.glb";
  kiln::write_file_atomic(a, bytes_of("old a"));
  kiln::write_file_atomic(b, bytes_of("same b"));
  {
    kiln::StagedFiles staged;
    EXPECT_TRUE(staged.stage_if_changed(a, bytes_of("new a")));
    EXPECT_FALSE(staged.stage_if_changed(b, bytes_of("same b")));
    EXPECT_TRUE(staged.stage_if_changed(dir.path() / "c.kpack", bytes_of("new c")));
    // Staged beside their final names, which still hold what they held.
    const std::vector<std::string> names = names_in(dir.path());
    ASSERT_EQ(names.size(), 4u);
    EXPECT_EQ(names[0], "a.png");
    EXPECT_EQ(kiln::temporary_target(names[1]), "a.png");
    EXPECT_EQ(names[2], "b.glb");
    EXPECT_EQ(kiln::temporary_target(names[3]), "c.kpack");
    EXPECT_EQ(kiln::read_file_bytes(a), bytes_of("old a"));
    staged.discard();
    EXPECT_EQ(names_in(dir.path()), (std::vector<std::string>{"a.png", "b.glb"}));
  }
  {
    kiln::StagedFiles staged;
    EXPECT_TRUE(staged.stage_if_changed(a, bytes_of("new a")));
    // Destroyed uncommitted: the same as discard.
  }
  EXPECT_EQ(names_in(dir.path()), (std::vector<std::string>{"a.png", "b.glb"}));
  EXPECT_EQ(kiln::read_file_bytes(a), bytes_of("old a"));
}

TEST(StagedFiles, CommitReplacesEveryStagedFileAndLeavesNoTemporary) {
  kiln::test::TempDir dir;
  const fs::path a = dir.path() / "a.png", c = dir.path() / "sub" / "c.kpack";
  kiln::write_file_atomic(a, bytes_of("old a"));
  kiln::StagedFiles staged;
  EXPECT_TRUE(staged.stage_if_changed(a, bytes_of("new a")));
  EXPECT_TRUE(staged.stage_if_changed(c, bytes_of("new c")));
  staged.commit();
  EXPECT_EQ(kiln::read_file_bytes(a), bytes_of("new a"));
  EXPECT_EQ(kiln::read_file_bytes(c), bytes_of("new c"));
  EXPECT_EQ(names_in(dir.path()), (std::vector<std::string>{"a.png", "sub"}));
  EXPECT_EQ(names_in(dir.path() / "sub"), std::vector<std::string>{"c.kpack"});
}

TEST(TemporaryTarget, NamesTheFinalFileOfATemporaryAndNothingElse) {
  EXPECT_EQ(kiln::temporary_target("a.glb.tmp.4242.7"), "a.glb");
  EXPECT_EQ(kiln::temporary_target("x.tmp.1.0"), "x");
  EXPECT_EQ(kiln::temporary_target("a.glb"), "");
  EXPECT_EQ(kiln::temporary_target(".tmp.1.2"), "");
  EXPECT_EQ(kiln::temporary_target("a.glb.tmp.42"), "");
  EXPECT_EQ(kiln::temporary_target("a.glb.tmp.4x.7"), "");
  EXPECT_EQ(kiln::temporary_target("a.glb.tmp.42.7b"), "");
  EXPECT_EQ(kiln::temporary_target("a.glb.tnp.42.7"), "");
}

TEST(RemoveStaleTemporaries, RemovesOnlyOldTemporariesOfTheGivenFiles) {
  kiln::test::TempDir dir;
  const auto old_time = fs::file_time_type::clock::now() - std::chrono::hours(2);
  for (const char* name : {"a.png.tmp.1.0", "a.png.tmp.2.5", "other.png.tmp.1.0", "a.png.tmp"}) {
    dir.write(name, "x");
    fs::last_write_time(dir.path() / name, old_time);
  }
  dir.write("a.png.tmp.3.0", "young");
  dir.write("a.png", "output");
  EXPECT_EQ(kiln::remove_stale_temporaries({dir.path() / "a.png"}, std::chrono::hours(1)), 2u);
  EXPECT_EQ(names_in(dir.path()),
            (std::vector<std::string>{"a.png", "a.png.tmp", "a.png.tmp.3.0", "other.png.tmp.1.0"}));
}

}  // namespace
