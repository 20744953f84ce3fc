// Writing files so that a reader never sees a half-written one.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace kiln {

// Writes `bytes` to `path` through a temporary file in the same directory and
// a rename, so an existing file is replaced whole or not at all. Creates the
// parent directory. Throws std::runtime_error naming the path on failure.
void write_file_atomic(const std::filesystem::path& path, std::span<const uint8_t> bytes);

// Same, unless `path` already holds exactly `bytes`: then the file is left
// alone, modification time and all. Returns whether it wrote.
bool write_file_if_changed(const std::filesystem::path& path, std::span<const uint8_t> bytes);

// Same, for text.
void write_file_atomic(const std::filesystem::path& path, const std::string& text);

// Reads a whole file. Throws std::runtime_error naming the path on failure or
// when the file is larger than `max_bytes`.
std::vector<uint8_t> read_file_bytes(const std::filesystem::path& path,
                                     uint64_t max_bytes = uint64_t(1) << 32);

}  // namespace kiln
