// Feeds arbitrary bytes to the glTF importer as a hostile file would reach it
// (.glb when they start with the GLB magic, .gltf JSON otherwise), from an
// empty project folder, so external URIs fail cleanly. Every input must end in
// a scene whose indices are in range or a std::runtime_error: no crash, no
// hang, no sanitizer report, no other exception.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>

#include "formats/gltf/gltf_import.h"
#include "formats/io/read_scope.h"

namespace {

const std::filesystem::path& empty_folder() {
  static const std::filesystem::path dir = [] {
    char name[] = "/tmp/kiln-fuzz-gltf-XXXXXX";
    if (!mkdtemp(name)) std::abort();
    return std::filesystem::path(name);
  }();
  return dir;
}

[[noreturn]] void bad(const char* what, size_t p) {
  std::fprintf(stderr, "primitive %zu: %s\n", p, what);
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  static const kiln::ReadScope scope(empty_folder());
  try {
    const kiln::ImportedScene scene = kiln::read_gltf_bytes(
        bytes, "fuzz.gltf", empty_folder(), scope, uint64_t(1) << 24, uint64_t(1) << 18);
    for (size_t p = 0; p < scene.primitives.size(); ++p) {
      const kiln::ImportedPrimitive& prim = scene.primitives[p];
      const size_t n = prim.positions.size();
      if (prim.triangles.size() % 3 != 0) bad("triangle list is not a multiple of 3", p);
      for (uint32_t i : prim.triangles)
        if (i >= n) bad("index out of range", p);
      for (size_t s : {prim.normals.size(), prim.tangents.size(), prim.uv0.size(), prim.uv1.size(),
                       prim.colors.size()})
        if (s != 0 && s != n) bad("attribute count differs from POSITION", p);
      if (prim.material >= scene.materials.size()) bad("material slot out of range", p);
    }
  } catch (const std::runtime_error&) {
  }
  return 0;
}
