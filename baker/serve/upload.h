// A project upload of `kiln serve`: a tar archive (plain or compressed)
// unpacked into a job's folder, refusing every entry that could write or
// point outside it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace kiln {

struct UploadLimits {
  uint64_t max_bytes = 64ull << 20;  // the files' total size once unpacked
  size_t max_entries = 10000;        // files and folders
};

// Why an upload was refused; `status` is the HTTP status to answer with
// (400 for a bad archive or path, 413 when a cap is exceeded). what() names
// the entry, e.g. "entry 'lib/../../x': a path may not contain '..'".
class UploadError : public std::runtime_error {
 public:
  UploadError(int status, const std::string& what) : std::runtime_error(what), status(status) {}
  int status;
};

// Unpacks the tar archive in `bytes` (uncompressed, gzip, xz, bzip2 or zstd:
// libarchive detects which) into `dir`, an existing empty folder. Only
// regular files and folders are accepted; absolute paths, `..` components,
// symbolic and hard links, devices, FIFOs and a second entry of one path are
// refused, as are archives over `limits`. Returns the files written, as
// '/'-separated paths relative to `dir`, sorted. Throws UploadError; the
// folder may then hold part of the archive and is for the caller to remove.
std::vector<std::string> unpack_tar(std::span<const uint8_t> bytes,
                                    const std::filesystem::path& dir, const UploadLimits& limits);

}  // namespace kiln
