#include "baker/bake/preview.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "baker/mesh/tangents.h"
#include "packer/program_kinds.h"
#include "packer/vertex_layout.h"

namespace kiln {

namespace {

// Reads attributes of a GeoBuffer's vertices, wherever the program put them:
// the vertex buffer, or (dynamic) the "attributes" stream beside it.
class VertexReader {
 public:
  explicit VertexReader(const GeoBuffer& gb) : gb_(gb) {
    for (const GeoStream& s : gb.streams)
      if (s.name == "attributes" && s.count == gb.vertex_count) extra_ = &s;
  }

  bool has(const char* semantic) const {
    return gb_.layout.find(semantic) || (extra_ && extra_->layout.find(semantic));
  }

  // Every vertex's value of `semantic` (xyzw, unused components 0), or an
  // empty vector when the GeoBuffer has no such attribute.
  std::vector<glm::vec4> read(const char* semantic) const {
    const VertexLayout* layout = &gb_.layout;
    const uint8_t* base = gb_.vertices.data();
    if (!layout->find(semantic)) {
      if (!extra_ || !extra_->layout.find(semantic)) return {};
      layout = &extra_->layout;
      base = extra_->bytes.data();
    }
    const VertexAttribute& a = *layout->find(semantic);
    const size_t stride = layout->stride;
    std::vector<glm::vec4> out(gb_.vertex_count);
    // Each vertex on its own: the values do not depend on the thread count.
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, gb_.vertex_count, 4096),
                      [&](const tbb::blocked_range<uint32_t>& r) {
                        for (uint32_t v = r.begin(); v < r.end(); ++v)
                          out[v] =
                              read_attribute(a, base + size_t(v) * stride, gb_.position_decode);
                      });
    return out;
  }

 private:
  const GeoBuffer& gb_;
  const GeoStream* extra_ = nullptr;
};

std::vector<glm::vec3> xyz(const std::vector<glm::vec4>& v) {
  std::vector<glm::vec3> out(v.size());
  for (size_t i = 0; i < v.size(); ++i) out[i] = glm::vec3(v[i]);
  return out;
}

std::vector<glm::vec2> xy(const std::vector<glm::vec4>& v) {
  std::vector<glm::vec2> out(v.size());
  for (size_t i = 0; i < v.size(); ++i) out[i] = glm::vec2(v[i]);
  return out;
}

std::vector<uint32_t> read_indices(const GeoBuffer& gb) {
  std::vector<uint32_t> out(gb.index_count);
  if (gb.index_source == IndexSource::SharedQuads) {
    static constexpr uint32_t kQuad[6] = {0, 1, 2, 0, 2, 3};
    for (uint32_t i = 0; i < gb.index_count; ++i) out[i] = (i / 6) * 4 + kQuad[i % 6];
    return out;
  }
  if (gb.indices.size() < size_t(gb.index_count) * gb.index_size)
    throw std::runtime_error("GeoBuffer of program '" + gb.program + "' has too few index bytes");
  for (uint32_t i = 0; i < gb.index_count; ++i) {
    if (gb.index_size == 2) {
      uint16_t v;
      std::memcpy(&v, gb.indices.data() + size_t(i) * 2, 2);
      out[i] = v;
    } else {
      std::memcpy(&out[i], gb.indices.data() + size_t(i) * 4, 4);
    }
  }
  return out;
}

[[noreturn]] void missing(const GeoBuffer& gb, const char* semantic) {
  throw std::runtime_error("GeoBuffer of program '" + gb.program + "' has no '" + semantic +
                           "' attribute");
}

std::vector<glm::vec4> require(const VertexReader& r, const GeoBuffer& gb, const char* semantic) {
  std::vector<glm::vec4> v = r.read(semantic);
  if (v.empty() && gb.vertex_count > 0) missing(gb, semantic);
  return v;
}

// static and dynamic: the vertices as stored.
GltfPrimitive surface_primitive(const GeoBuffer& gb, bool tangents_are_real) {
  VertexReader r(gb);
  GltfPrimitive p;
  p.positions = xyz(require(r, gb, "position"));
  p.normals = xyz(r.read("normal"));
  if (tangents_are_real) p.tangents = r.read("tangent");
  p.uv0 = xy(r.read("uv0"));
  p.uv1 = xy(r.read("uv1"));
  p.colors = r.read("color0");
  p.indices = read_indices(gb);
  return p;
}

// sprites and trees: every quad at rest, as the shader would expand it for a
// viewer looking straight at it.
GltfPrimitive quad_primitive(const GeoBuffer& gb, bool trees) {
  VertexReader r(gb);
  const std::vector<glm::vec4> center = require(r, gb, "center");
  const std::vector<glm::vec4> corner = require(r, gb, "corner");
  const std::vector<glm::vec4> size = require(r, gb, "size");
  const std::vector<glm::vec4> normal = r.read("normal");
  GltfPrimitive p;
  p.positions.resize(gb.vertex_count);
  p.normals.resize(gb.vertex_count);
  p.uv0 = xy(r.read("uv0"));
  p.colors = r.read("color0");
  const glm::vec3 up_axis(0.0f, 1.0f, 0.0f);
  for (uint32_t v = 0; v < gb.vertex_count; ++v) {
    glm::vec3 n = normal.empty() ? glm::vec3(0.0f, 0.0f, 1.0f) : glm::vec3(normal[v]);
    const glm::vec3 c(center[v]);
    const glm::vec2 k(corner[v]);
    const float s = size[v].x;
    if (trees) {
      glm::vec3 facing(n.x, 0.0f, n.z);
      const float len = glm::length(facing);
      facing = len > 1e-4f ? facing / len : glm::vec3(0.0f, 0.0f, 1.0f);
      const glm::vec3 right = glm::cross(up_axis, facing);
      p.positions[v] = c + k.x * s * 0.5f * right + k.y * s * up_axis;
      p.normals[v] = facing;
    } else {
      const float len = glm::length(n);
      n = len > 1e-12f ? n / len : glm::vec3(0.0f, 0.0f, 1.0f);
      // Any axis not along the normal gives the quad an orientation; world up
      // keeps upright sprites upright.
      const glm::vec3 ref = std::abs(n.y) < 0.99f ? up_axis : glm::vec3(0.0f, 0.0f, 1.0f);
      const glm::vec3 right = glm::normalize(glm::cross(ref, n));
      const glm::vec3 up = glm::cross(n, right);
      p.positions[v] = c + (k.x * right + k.y * up) * (s * 0.5f);
      p.normals[v] = n;
    }
  }
  p.indices = read_indices(gb);
  return p;
}

// thicklines: quad k's first vertex holds the edge (position -> other_end).
GltfPrimitive thickline_primitive(const GeoBuffer& gb) {
  VertexReader r(gb);
  const std::vector<glm::vec4> pos = require(r, gb, "position");
  const std::vector<glm::vec4> other = require(r, gb, "other_end");
  GltfPrimitive p;
  p.mode = GltfMode::lines;
  const uint32_t edges = gb.vertex_count / 4;
  p.positions.resize(size_t(edges) * 2);
  p.indices.resize(size_t(edges) * 2);
  for (uint32_t k = 0; k < edges; ++k) {
    p.positions[2 * k] = glm::vec3(pos[4 * k]);
    p.positions[2 * k + 1] = glm::vec3(other[4 * k]);
    p.indices[2 * k] = 2 * k;
    p.indices[2 * k + 1] = 2 * k + 1;
  }
  return p;
}

// outlines and finns: already a line list.
GltfPrimitive edge_primitive(const GeoBuffer& gb) {
  VertexReader r(gb);
  GltfPrimitive p;
  p.mode = GltfMode::lines;
  p.positions = xyz(require(r, gb, "position"));
  p.indices = read_indices(gb);
  return p;
}

// shadow: the light cap, i.e. the caster's own triangles over the first half
// of the vertices (the second half is the copy pushed to infinity).
GltfPrimitive shadow_primitive(const GeoBuffer& gb) {
  VertexReader r(gb);
  std::vector<glm::vec3> pos = xyz(require(r, gb, "position"));
  GltfPrimitive p;
  p.indices = read_indices(gb);
  uint32_t used = 0;
  for (uint32_t i : p.indices) used = std::max(used, i + 1);
  if (used > pos.size()) throw std::runtime_error("shadow GeoBuffer index out of range");
  pos.resize(used);
  p.positions = std::move(pos);
  return p;
}

// MikkTSpace tangents of a triangle primitive, one per vertex: the tangent of
// the first corner on each vertex (corners sharing a vertex share position,
// normal and UV, which is what MikkTSpace welds on).
std::vector<glm::vec4> preview_tangents(const GltfPrimitive& p) {
  Mesh m;
  m.positions = p.positions;
  const size_t tris = p.indices.size() / 3;
  m.face_begin.resize(tris + 1);
  for (size_t t = 0; t <= tris; ++t) m.face_begin[t] = uint32_t(3 * t);
  m.corner_vertex = p.indices;
  m.face_material.assign(tris, 0);
  m.corner_normal.resize(p.indices.size());
  m.corner_uv0.resize(p.indices.size());
  for (size_t c = 0; c < p.indices.size(); ++c) {
    m.corner_normal[c] = p.normals[p.indices[c]];
    m.corner_uv0[c] = p.uv0.empty() ? glm::vec2(0.0f) : p.uv0[p.indices[c]];
  }
  const std::vector<glm::vec4> corner = mikktspace_tangents(m);
  std::vector<glm::vec4> out(p.positions.size(), glm::vec4(1.0f, 0.0f, 0.0f, 1.0f));
  std::vector<uint8_t> set(p.positions.size(), 0);
  for (size_t c = 0; c < p.indices.size(); ++c) {
    const uint32_t v = p.indices[c];
    if (!set[v]) {
      out[v] = corner[c];
      set[v] = 1;
    }
  }
  return out;
}

std::string image_name_part(const std::string& s) {
  std::string out = s;
  for (char& c : out)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) c = '_';
  return out;
}

}  // namespace

PreviewBuilder::PreviewBuilder(std::string scene_name, const PreviewImages& images)
    : images_(images),
      lo_(std::numeric_limits<float>::max()),
      hi_(std::numeric_limits<float>::lowest()) {
  doc_.scene_name = std::move(scene_name);
}

int PreviewBuilder::image_for(const MaterialTexture& t, const std::string& material,
                              const char* slot) {
  if (!t) return -1;
  auto [it, inserted] = image_index_.try_emplace(t.hash, int(doc_.images.size()));
  if (inserted) {
    auto png = images_.find(t.hash);
    if (png == images_.end())
      throw std::logic_error("preview: no PNG for a texture of material '" + material + "'");
    std::string name = image_name_part(material) + "_" + slot;
    // Two materials of one name cannot occur, but a name may repeat across
    // slots of different content in a scene of several projects' files.
    for (int n = 2;; ++n) {
      bool taken = false;
      for (const GltfImage& img : doc_.images) taken = taken || img.name == name;
      if (!taken) break;
      name = image_name_part(material) + "_" + slot + "_" + std::to_string(n);
    }
    doc_.images.push_back({name, png->second});
  }
  return it->second;
}

int PreviewBuilder::material_for(const Material* m, bool lines) {
  if (!m) return -1;
  const bool textured =
      m->base_color || m->metallic_roughness || m->normal || m->occlusion || m->emissive;
  if (!textured) lines = false;  // the material itself serves lines too
  auto [it, inserted] = materials_.try_emplace({m, lines}, int(doc_.materials.size()));
  if (!inserted) return it->second;
  GltfMaterial g;
  g.name = lines ? m->name + "_lines" : m->name;
  g.base_color_factor = m->base_color_factor;
  g.metallic_factor = m->metallic_factor;
  g.roughness_factor = m->roughness_factor;
  g.emissive_factor = m->emissive_factor;
  g.normal_scale = m->normal_scale;
  g.occlusion_strength = m->occlusion_strength;
  g.double_sided = m->double_sided;
  switch (resolved_alpha_mode(*m)) {
    case Material::AlphaMode::mask:
      g.alpha_mode = GltfAlphaMode::mask;
      break;
    case Material::AlphaMode::blend:
      g.alpha_mode = GltfAlphaMode::blend;
      break;
    default:
      g.alpha_mode = GltfAlphaMode::opaque;
  }
  g.alpha_cutoff = m->alpha_cutoff;
  if (!lines) {
    g.base_color_image = image_for(m->base_color, m->name, "base_color");
    g.metallic_roughness_image = image_for(m->metallic_roughness, m->name, "metallic_roughness");
    g.normal_image = image_for(m->normal, m->name, "normal");
    g.occlusion_image = image_for(m->occlusion, m->name, "occlusion");
    g.emissive_image = image_for(m->emissive, m->name, "emissive");
  }
  doc_.materials.push_back(std::move(g));
  return it->second;
}

// The preview geometry of one GeoBuffer of a program of this shape.
static GltfPrimitive primitive_of(ProgramShape shape, const GeoBuffer& gb, bool tangents_are_real) {
  switch (shape) {
    case ProgramShape::sprite_quads:
      return quad_primitive(gb, false);
    case ProgramShape::tree_quads:
      return quad_primitive(gb, true);
    case ProgramShape::thick_lines:
      return thickline_primitive(gb);
    case ProgramShape::edge_lines:
      return edge_primitive(gb);
    case ProgramShape::shadow_volume:
      return shadow_primitive(gb);
    case ProgramShape::surface:
      break;
  }
  return surface_primitive(gb, tangents_are_real);
}

// What a viewer's users need to trace a mesh back to its export and op.
static nlohmann::json preview_extras(const PreviewSource& source) {
  return {{"program", source.program}, {"op", source.op_id}, {"op_hash", source.op_hash}};
}

GltfMesh preview_gltf_mesh(const PreviewSource& source) {
  GltfMesh mesh;
  mesh.name = source.name;
  mesh.extras = preview_extras(source);
  const ProgramKind* kind = find_program_kind(source.program);
  for (const GeoBuffer& gb : *source.geobuffers) {
    GltfPrimitive p =
        primitive_of(kind ? kind->shape : ProgramShape::surface, gb, source.mesh_has_tangents);
    if (p.indices.empty()) continue;
    const bool unshaded = kind && !kind->shaded;
    p.material =
        unshaded || gb.material >= source.materials.size() || !source.materials[gb.material]
            ? -1
            : int(gb.material);
    // Lines show a factors-only copy of a textured material: no normal map.
    const bool normal_mapped = p.material >= 0 && p.mode == GltfMode::triangles &&
                               source.materials[size_t(p.material)]->normal;
    if (!normal_mapped)
      p.tangents.clear();
    else if (p.tangents.empty() && !p.normals.empty())
      p.tangents = preview_tangents(p);
    mesh.primitives.push_back(std::move(p));
  }
  return mesh;
}

PreviewMesh encode_preview_mesh(const PreviewSource& source, const GltfWriteOptions& options) {
  const GltfMesh mesh = preview_gltf_mesh(source);
  PreviewMesh out;
  for (const GltfPrimitive& p : mesh.primitives) {
    for (const glm::vec3& v : p.positions) {
      out.bounds_min = glm::min(out.bounds_min, v);
      out.bounds_max = glm::max(out.bounds_max, v);
    }
  }
  out.encoded = std::make_shared<const GltfEncodedMesh>(
      encode_gltf_mesh(mesh, source.materials.size(), options));
  return out;
}

void PreviewBuilder::add(const PreviewSource& source, const PreviewMesh& preview) {
  GltfMesh mesh;
  mesh.name = source.name;
  mesh.extras = preview_extras(source);
  mesh.encoded = preview.encoded;
  const GltfEncodedMesh& encoded = *preview.encoded;
  for (size_t k = 0; k < encoded.materials.size(); ++k) {
    const int slot = encoded.materials[k];
    mesh.encoded_materials.push_back(slot < 0 ? -1
                                              : material_for(source.materials.at(size_t(slot)),
                                                             encoded.mode(k) == GltfMode::lines));
  }
  lo_ = glm::min(lo_, preview.bounds_min);
  hi_ = glm::max(hi_, preview.bounds_max);
  GltfNode node;
  node.name = source.name;
  node.extras = mesh.extras;
  node.mesh = int(doc_.meshes.size());
  doc_.meshes.push_back(std::move(mesh));
  doc_.nodes.push_back(std::move(node));
}

}  // namespace kiln
