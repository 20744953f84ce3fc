#include <chrono>
#include <cstdint>
#include <filesystem>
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

}  // namespace
