// Feeds arbitrary bytes to the OBJ reader from memory, with mtllib paths
// checked against an empty project folder. Every input must end in a mesh
// whose corners index its arrays or a std::runtime_error: no crash, no hang,
// no sanitizer report, no other exception.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "formats/io/read_scope.h"
#include "formats/obj/obj_reader.h"

namespace {

const std::filesystem::path& empty_folder() {
  static const std::filesystem::path dir = [] {
    char name[] = "/tmp/kiln-fuzz-obj-XXXXXX";
    if (!mkdtemp(name)) std::abort();
    return std::filesystem::path(name);
  }();
  return dir;
}

[[noreturn]] void bad(const char* what) {
  std::fprintf(stderr, "%s\n", what);
  std::abort();
}

void check_corners(const std::vector<uint32_t>& corners, size_t count, bool optional) {
  for (uint32_t i : corners)
    if (i >= count && !(optional && i == kiln::kObjNone)) bad("corner index out of range");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  static const kiln::ReadScope scope(empty_folder());
  try {
    const kiln::ObjMesh m = kiln::read_obj_text(text, "fuzz.obj", &scope, empty_folder());
    const size_t corners = m.corner_position.size();
    if (m.corner_uv.size() != corners || m.corner_normal.size() != corners)
      bad("corner arrays differ in length");
    if (m.face_begin.empty() || m.face_begin.back() != corners)
      bad("faces do not end at the corners");
    if (m.face_material.size() != m.face_count()) bad("one material per face");
    if (!m.colors.empty() && m.colors.size() != m.positions.size()) bad("one colour per vertex");
    check_corners(m.corner_position, m.positions.size(), false);
    check_corners(m.corner_uv, m.uvs.size(), true);
    check_corners(m.corner_normal, m.normals.size(), true);
    check_corners(m.face_material, m.materials.size(), false);
  } catch (const std::runtime_error&) {
  }
  return 0;
}
