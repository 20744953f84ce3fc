// Feeds arbitrary bytes to the upload unpacker of `kiln serve`, into a fresh
// empty folder each time. Every input must end in files inside that folder,
// within the caps, or an UploadError: no crash, no hang, no sanitizer
// report, no other exception, and nothing written beside the folder.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <span>
#include <string>

#include "baker/serve/upload.h"

namespace fs = std::filesystem;

namespace {

const fs::path& parent_folder() {
  static const fs::path dir = [] {
    char name[] = "/tmp/kiln-fuzz-tar-XXXXXX";
    if (!mkdtemp(name)) std::abort();
    return fs::path(name);
  }();
  return dir;
}

[[noreturn]] void bad(const std::string& what) {
  std::fprintf(stderr, "%s\n", what.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const fs::path dir = parent_folder() / "job";
  fs::remove_all(dir);
  fs::create_directory(dir);
  kiln::UploadLimits limits;
  limits.max_bytes = 1 << 20;
  limits.max_entries = 256;
  try {
    uint64_t total = 0;
    for (const std::string& f : kiln::unpack_tar(std::span(data, size), dir, limits)) {
      const fs::path p = dir / f;
      if (fs::symlink_status(p).type() != fs::file_type::regular) bad("not a regular file: " + f);
      total += fs::file_size(p);
    }
    if (total > limits.max_bytes) bad("over the size cap");
    for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir))
      if (e.is_symlink()) bad("a link was made: " + e.path().string());
  } catch (const kiln::UploadError&) {
  }
  for (const fs::directory_entry& e : fs::directory_iterator(parent_folder()))
    if (e.path() != dir) bad("written outside the folder: " + e.path().string());
  return 0;
}
