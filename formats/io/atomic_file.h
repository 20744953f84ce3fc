// Writing files so that a reader never sees a half-written one.
#pragma once

#include <chrono>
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

// Files replaced as a set: each is written in full to a temporary file beside
// its final name (`<name>.tmp.<pid>.<n>`), and nothing reaches a final name
// until commit(), so a caller can still give up with every file as it was.
// Temporaries not committed are removed by the destructor.
class StagedFiles {
 public:
  StagedFiles() = default;
  ~StagedFiles();
  StagedFiles(const StagedFiles&) = delete;
  StagedFiles& operator=(const StagedFiles&) = delete;

  // Writes `bytes` to a temporary beside `path` (creating the parent
  // directory), unless `path` already holds exactly `bytes`. Returns whether
  // it staged a write. Throws std::runtime_error naming the path on failure.
  bool stage_if_changed(const std::filesystem::path& path, std::span<const uint8_t> bytes);

  // Renames the staged files into place, in staging order. Throws
  // std::runtime_error naming the path at the first rename that fails: the
  // files before it are replaced, the temporaries of the rest removed.
  void commit();

  // Removes every temporary not yet committed.
  void discard();

 private:
  struct Staged {
    std::filesystem::path temporary, path;
  };
  std::vector<Staged> staged_;
};

// The final name that a temporary of these writes stands for (`a.glb` for
// `a.glb.tmp.4242.7`), or empty when `name` is not such a temporary.
std::string temporary_target(const std::string& name);

// Removes the temporaries of `paths` (files beside them named as above) last
// modified more than `age` ago: a writer renames or removes its own within
// moments, so these were left by one that was killed. Failures are ignored.
// Returns how many it removed.
size_t remove_stale_temporaries(const std::vector<std::filesystem::path>& paths,
                                std::chrono::seconds age);

// Reads a whole file. Throws std::runtime_error naming the path on failure or
// when the file is larger than `max_bytes`.
std::vector<uint8_t> read_file_bytes(const std::filesystem::path& path,
                                     uint64_t max_bytes = uint64_t(1) << 32);

}  // namespace kiln
