// mesh.import: meshes from glTF (.gltf, .glb) and Wavefront OBJ files.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/weld.h"
#include "baker/ops/mesh_params.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "formats/gltf/gltf_import.h"
#include "formats/io/read_file.h"
#include "formats/obj/obj_reader.h"

namespace kiln {
namespace {

// glTF vertices become mesh vertices one to one (the file splits them at
// every seam); attributes some primitives lack get neutral values.
Mesh mesh_from_gltf(const ImportedScene& scene) {
  Mesh m;
  bool normals = false, tangents = false, uv0 = false, uv1 = false, colors = false;
  for (const ImportedPrimitive& p : scene.primitives) {
    normals |= !p.normals.empty();
    tangents |= !p.tangents.empty();
    uv0 |= !p.uv0.empty();
    uv1 |= !p.uv1.empty();
    colors |= !p.colors.empty();
  }
  std::vector<uint8_t> computed_normal;  // per face: normal left to the face geometry
  for (const ImportedPrimitive& p : scene.primitives) {
    const uint32_t base = uint32_t(m.positions.size());
    m.positions.insert(m.positions.end(), p.positions.begin(), p.positions.end());
    for (size_t t = 0; t < p.triangles.size(); t += 3) {
      for (size_t k = 0; k < 3; ++k) {
        const uint32_t v = p.triangles[t + k];
        m.corner_vertex.push_back(base + v);
        if (normals) m.corner_normal.push_back(p.normals.empty() ? glm::vec3(0.0f) : p.normals[v]);
        if (tangents)
          m.corner_tangent.push_back(p.tangents.empty() ? glm::vec4(1, 0, 0, 1) : p.tangents[v]);
        if (uv0) m.corner_uv0.push_back(p.uv0.empty() ? glm::vec2(0.0f) : p.uv0[v]);
        if (uv1) m.corner_uv1.push_back(p.uv1.empty() ? glm::vec2(0.0f) : p.uv1[v]);
        if (colors) m.corner_color.push_back(p.colors.empty() ? glm::vec4(1.0f) : p.colors[v]);
      }
      m.face_begin.push_back(uint32_t(m.corner_vertex.size()));
      m.face_material.push_back(p.material);
      computed_normal.push_back(normals && p.normals.empty());
    }
  }
  for (size_t f = 0; f < m.face_count(); ++f)
    if (computed_normal[f])
      for (uint32_t c = m.face_begin[f]; c < m.face_begin[f + 1]; ++c)
        m.corner_normal[c] = face_normal(m, f);
  return m;
}

// OBJ vertices are already shared; corners look their vt and vn up. OBJ's v
// runs up the image, glTF's down.
Mesh mesh_from_obj(const ObjMesh& obj) {
  Mesh m;
  m.positions = obj.positions;
  m.face_begin = obj.face_begin;
  m.corner_vertex = obj.corner_position;
  m.face_material = obj.face_material;
  const size_t nc = obj.corner_position.size();
  const bool uvs = std::any_of(obj.corner_uv.begin(), obj.corner_uv.end(),
                               [](uint32_t i) { return i != kObjNone; });
  const bool normals = std::any_of(obj.corner_normal.begin(), obj.corner_normal.end(),
                                   [](uint32_t i) { return i != kObjNone; });
  if (uvs) {
    m.corner_uv0.resize(nc, glm::vec2(0.0f));
    for (size_t c = 0; c < nc; ++c)
      if (obj.corner_uv[c] != kObjNone) {
        const glm::vec2 t = obj.uvs[obj.corner_uv[c]];
        m.corner_uv0[c] = {t.x, 1.0f - t.y};
      }
  }
  if (normals) {
    m.corner_normal.resize(nc);
    for (size_t f = 0; f < m.face_count(); ++f)
      for (uint32_t c = m.face_begin[f]; c < m.face_begin[f + 1]; ++c) {
        const glm::vec3 n =
            obj.corner_normal[c] == kObjNone ? glm::vec3(0.0f) : obj.normals[obj.corner_normal[c]];
        const float len = glm::length(n);
        m.corner_normal[c] = len > 0.0f && std::isfinite(len) ? n / len : face_normal(m, f);
      }
  }
  if (!obj.colors.empty()) {
    m.corner_color.resize(nc);
    for (size_t c = 0; c < nc; ++c)
      m.corner_color[c] = glm::vec4(obj.colors[m.corner_vertex[c]], 1);
  }
  return m;
}

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& ch : ext) ch = char(std::tolower(static_cast<unsigned char>(ch)));
  return ext;
}

Value run_import(OpContext& ctx) {
  const std::filesystem::path file = ctx.param_file("file");
  const std::string ext = lower_extension(file);
  const Limits& limits = ctx.limits();
  auto mesh = std::make_shared<Mesh>();
  try {
    if (ext == ".gltf" || ext == ".glb") {
      *mesh =
          mesh_from_gltf(read_gltf(file, ctx.scope(), limits.max_import_bytes, limits.max_faces));
    } else if (ext == ".obj") {
      *mesh = mesh_from_obj(read_obj(file, ctx.scope(), limits.max_import_bytes));
    } else {
      throw std::runtime_error(in_quotes(file.string()) +
                               ": unknown mesh format (expected .gltf, .glb or .obj)");
    }
  } catch (const std::runtime_error& e) {
    throw OpError("file", std::string("cannot import ") + e.what());
  }
  if (mesh->face_count() == 0)
    throw OpError("file", "cannot import " + in_quotes(file.string()) + ": it holds no faces");
  if (const std::string err = mesh_consistency_error(*mesh); !err.empty())
    throw OpError("file", "cannot import " + in_quotes(file.string()) + ": " + err);
  if (ctx.param_bool("weld")) weld_by_position(*mesh, 0.0f);
  return mesh;
}

OpSpec import_spec() {
  return mesh_op_spec(
      "mesh.import", 1,
      "Reads a glTF (.gltf, .glb) or OBJ file; welds by exact position to recover topology.",
      {
          ParamSpec::Path("file", "mesh.glb",
                          "Mesh file relative to the project file: .gltf, .glb or .obj."),
          ParamSpec::Boolean(
              "weld", true,
              "Merge vertices at exactly the same position; seams stay in the corners."),
      },
      run_import, {});
}

const OpRegistration import_reg{import_spec()};

}  // namespace
}  // namespace kiln
