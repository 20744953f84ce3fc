// Small glTF documents shared by the glTF writer unit test and
// write_sample_glb, whose output the Khronos validator checks.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "formats/gltf/gltf_writer.h"
#include "formats/image/png.h"

namespace kiln::samples {

using Rgb16 = std::array<uint16_t, 3>;

// A size x size checkerboard of two colours as PNG; the squares of `b` have
// alpha `b_alpha`.
inline std::vector<uint8_t> checker_png(int size, Rgb16 a, Rgb16 b, uint16_t b_alpha = 65535) {
  std::vector<uint16_t> px;
  px.reserve(size_t(size) * size_t(size) * 4);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const bool first = (x / 4 + y / 4) % 2 == 0;
      const Rgb16& c = first ? a : b;
      px.insert(px.end(), {c[0], c[1], c[2], first ? uint16_t(65535) : b_alpha});
    }
  return encode_png_rgba8(px.data(), size, size);
}

// A document of one node per mesh, each node named as its mesh.
inline GltfDocument one_node_per_mesh(std::string scene_name, std::vector<GltfMesh> meshes) {
  GltfDocument d;
  d.scene_name = std::move(scene_name);
  for (size_t i = 0; i < meshes.size(); ++i) d.nodes.push_back({meshes[i].name, int(i), nullptr});
  d.meshes = std::move(meshes);
  return d;
}

// A unit cube centred on `centre` (positions within 0.5 of it on each axis):
// 6 faces of 4 vertices each (24), 12 counter-clockwise triangles (36
// indices), outward face normals and a full [0, 1] UV square per face.
inline GltfPrimitive cube_primitive(int material, glm::vec3 centre = glm::vec3(0.0f)) {
  // Each face: normal n and in-plane axes u, v with cross(u, v) == n, so the
  // quad (-u-v, u-v, u+v, -u+v) winds counter-clockwise seen from outside.
  const glm::vec3 X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1);
  const glm::vec3 faces[6][3] = {{X, Y, Z},  {-X, Z, Y}, {Y, Z, X},
                                 {-Y, X, Z}, {Z, X, Y},  {-Z, Y, X}};
  const glm::vec2 corner_uv[4] = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  const glm::vec2 corner_sign[4] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  GltfPrimitive p;
  p.material = material;
  for (const auto& f : faces) {
    uint32_t base = uint32_t(p.positions.size());
    for (int c = 0; c < 4; ++c) {
      p.positions.push_back(centre +
                            0.5f * (f[0] + corner_sign[c].x * f[1] + corner_sign[c].y * f[2]));
      p.normals.push_back(f[0]);
      p.uv0.push_back(corner_uv[c]);
    }
    p.indices.insert(p.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  }
  return p;
}

// cube_primitive with tangents: along each face's first corner edge, where
// u grows (w = +1, as v grows against the face's second axis).
inline GltfPrimitive tangent_cube_primitive(int material, glm::vec3 centre = glm::vec3(0.0f)) {
  GltfPrimitive p = cube_primitive(material, centre);
  for (size_t face = 0; face < 6; ++face) {
    const glm::vec3 u = glm::normalize(p.positions[face * 4 + 1] - p.positions[face * 4]);
    for (int c = 0; c < 4; ++c) p.tangents.push_back(glm::vec4(u, 1.0f));
  }
  return p;
}

// The 12 edges of the unit cube around `centre` as a line list, with one
// colour per corner.
inline GltfPrimitive cube_edges(glm::vec3 centre = glm::vec3(0.0f)) {
  GltfPrimitive p;
  p.mode = GltfMode::lines;
  for (int i = 0; i < 8; ++i) {
    const glm::vec3 corner(i & 1, (i >> 1) & 1, (i >> 2) & 1);
    p.positions.push_back(centre + corner - 0.5f);
    p.colors.push_back(glm::vec4(corner, 1.0f));
  }
  for (uint32_t i = 0; i < 8; ++i)
    for (uint32_t bit : {1u, 2u, 4u})
      if (!(i & bit)) p.indices.insert(p.indices.end(), {i, i | bit});
  return p;
}

// The cube with one material whose base colour is a checker PNG.
inline GltfDocument textured_cube() {
  GltfMesh cube{"cube", {cube_primitive(0)}, nullptr};
  GltfDocument d = one_node_per_mesh("cube", {cube});
  d.images.push_back({"checker", checker_png(16, {65535, 32768, 0}, {0, 16384, 65535})});
  GltfMaterial m;
  m.name = "checker";
  m.base_color_factor = {0.8f, 0.9f, 1.0f, 1.0f};
  m.metallic_factor = 0.25f;
  m.roughness_factor = 0.6f;
  m.base_color_image = 0;
  d.materials.push_back(m);
  return d;
}

// A flat grid of (cells + 1)^2 vertices in the XZ plane at y = -1 over
// [-2, 2], facing +Y, with UVs over [0, uv_scale].
inline GltfPrimitive grid_primitive(uint32_t cells, int material, float uv_scale = 1.0f) {
  GltfPrimitive p;
  p.material = material;
  const uint32_t n = cells + 1;
  for (uint32_t z = 0; z < n; ++z)
    for (uint32_t x = 0; x < n; ++x) {
      glm::vec2 uv(float(x) / float(cells), float(z) / float(cells));
      p.positions.push_back({uv.x * 4.0f - 2.0f, -1.0f, uv.y * 4.0f - 2.0f});
      p.normals.push_back({0, 1, 0});
      p.uv0.push_back(uv * uv_scale);
    }
  for (uint32_t z = 0; z < cells; ++z)
    for (uint32_t x = 0; x < cells; ++x) {
      uint32_t i = z * n + x;
      // Counter-clockwise seen from +Y.
      p.indices.insert(p.indices.end(), {i, i + n, i + 1, i + 1, i + n, i + n + 1});
    }
  return p;
}

// Exercises the material and index paths: all five texture slots (on a cube
// with tangents, which its normal texture needs), a mesh
// with a 32-bit index buffer (66049 vertices), a primitive without material,
// normals or UVs, an empty primitive that must be skipped, non-default
// factors everywhere and an unused, unnamed material with glTF's defaults
// (which must be written as {}, never null). Meshes "cube", "grid" and
// "bare", one node each.
inline GltfDocument mixed_scene() {
  GltfPrimitive bare;  // one triangle, nothing but positions
  bare.positions = {{0, 1, 0}, {1, 1, 0}, {0, 2, 0}};
  bare.indices = {0, 1, 2};
  GltfPrimitive empty;  // vertices but no triangles: skipped
  empty.positions = {{0, 0, 0}};
  GltfDocument d = one_node_per_mesh("mixed", {{"cube", {tangent_cube_primitive(0)}, nullptr},
                                               {"grid", {grid_primitive(256, 1)}, nullptr},
                                               {"bare", {bare, empty}, nullptr}});
  d.images.push_back({"grey", checker_png(8, {65535, 65535, 65535}, {32768, 32768, 32768})});
  d.images.push_back({"orm", checker_png(8, {0, 32768, 65535}, {0, 65535, 0})});
  d.images.push_back({"normal", checker_png(8, {32768, 32768, 65535}, {40000, 30000, 65535})});

  GltfMaterial full;
  full.name = "full";
  full.base_color_factor = {1.0f, 0.5f, 0.25f, 1.0f};
  full.metallic_factor = 1.0f;
  full.roughness_factor = 0.3f;
  full.emissive_factor = {0.1f, 0.2f, 0.3f};
  full.normal_scale = 0.5f;
  full.occlusion_strength = 0.75f;
  full.double_sided = true;
  full.base_color_image = 0;
  full.metallic_roughness_image = 1;
  full.normal_image = 2;
  full.occlusion_image = 1;  // shares the texture of metallic_roughness_image
  full.emissive_image = 0;
  d.materials.push_back(full);
  GltfMaterial plain;
  plain.name = "plain";
  d.materials.push_back(plain);
  GltfMaterial gltf_defaults;
  gltf_defaults.metallic_factor = 1.0f;
  d.materials.push_back(gltf_defaults);
  return d;
}

// A quad in the XY plane over [-1, 1]^2 at z = `z`, facing +Z, of 2 x 2
// cells: normals, tangents along +X (w = +1, as the UVs run along +X and
// +Y), uv0 over [0, 1] and uv1 over [0.25, 0.75].
inline GltfPrimitive tangent_quad(int material, float z) {
  GltfPrimitive p;
  p.material = material;
  for (int y = 0; y <= 2; ++y)
    for (int x = 0; x <= 2; ++x) {
      const glm::vec2 uv(float(x) / 2.0f, float(y) / 2.0f);
      p.positions.push_back({uv.x * 2.0f - 1.0f, uv.y * 2.0f - 1.0f, z});
      p.normals.push_back({0, 0, 1});
      p.tangents.push_back({1, 0, 0, 1});
      p.uv0.push_back({uv.x, 1.0f - uv.y});
      p.uv1.push_back(0.25f + 0.5f * uv);
    }
  for (uint32_t y = 0; y < 2; ++y)
    for (uint32_t x = 0; x < 2; ++x) {
      const uint32_t i = y * 3 + x;
      p.indices.insert(p.indices.end(), {i, i + 1, i + 4, i, i + 4, i + 3});
    }
  return p;
}

// Everything else the writer knows: several meshes and nodes, a line list
// (on its own and with triangles in one mesh), tangents, vertex colours, uv1,
// UVs outside [0, 1], alpha blend and mask, mesh and node extras, a mesh used
// by two nodes, an empty node and a node whose mesh has nothing to draw.
inline GltfDocument features_scene() {
  GltfDocument d;
  d.scene_name = "features";
  d.images.push_back({"leaf", checker_png(8, {0, 40000, 0}, {0, 0, 0}, 0)});
  d.images.push_back({"bumps", checker_png(8, {32768, 32768, 65535}, {36000, 30000, 60000})});
  d.images.push_back({"ao", checker_png(8, {65535, 65535, 65535}, {50000, 50000, 50000})});

  GltfMaterial glass;  // 0
  glass.name = "glass";
  glass.base_color_factor = {0.6f, 0.8f, 1.0f, 0.4f};
  glass.roughness_factor = 0.1f;
  glass.alpha_mode = GltfAlphaMode::blend;
  d.materials.push_back(glass);
  GltfMaterial leaf;  // 1
  leaf.name = "leaf";
  leaf.alpha_mode = GltfAlphaMode::mask;
  leaf.alpha_cutoff = 0.3f;
  leaf.double_sided = true;
  leaf.base_color_image = 0;
  d.materials.push_back(leaf);
  GltfMaterial bumpy;  // 2
  bumpy.name = "bumpy";
  bumpy.normal_image = 1;
  bumpy.normal_scale = 0.8f;
  bumpy.occlusion_image = 2;
  bumpy.occlusion_strength = 0.5f;
  bumpy.emissive_factor = {0.05f, 0.0f, 0.0f};
  d.materials.push_back(bumpy);

  GltfPrimitive coloured = cube_primitive(0, {2, 0, 0});
  for (const glm::vec3& n : coloured.normals)
    coloured.colors.push_back(glm::vec4(glm::abs(n), 0.5f));

  GltfMesh wire{"wire", {cube_edges({-2, 0, 0})}, nullptr};
  GltfMesh outlined{"outlined", {cube_primitive(-1, {0, 2, 0}), cube_edges({0, 2, 0})}, nullptr};
  GltfMesh glass_cube{"glass_cube", {coloured}, {{"tags", {"glass", "coloured"}}, {"lod", 0}}};
  GltfMesh leaves{"leaves", {grid_primitive(4, 1, 3.0f)}, {{"tiling", 3}}};
  GltfMesh panel{"panel", {tangent_quad(2, 1.5f)}, nullptr};
  GltfPrimitive nothing;  // positions but no indices: nothing to draw
  nothing.positions = {{0, 0, 0}};
  GltfMesh ghost{"ghost", {nothing}, nullptr};
  d.meshes = {wire, outlined, glass_cube, leaves, panel, ghost};

  d.nodes.push_back({"wire", 0, nullptr});
  d.nodes.push_back({"outlined", 1, nullptr});
  d.nodes.push_back({"glass_cube", 2, {{"note", "shares its mesh with glass_cube_again"}}});
  d.nodes.push_back({"glass_cube_again", 2, nullptr});
  d.nodes.push_back({"leaves", 3, nullptr});
  d.nodes.push_back({"panel", 4, nullptr});
  d.nodes.push_back({"ghost", 5, nullptr});
  d.nodes.push_back({"marker", -1, {{"kind", "spawn point"}}});
  return d;
}

// The documents write_sample_glb writes, by file stem.
struct NamedDocument {
  const char* stem;
  GltfDocument document;
};

inline std::vector<NamedDocument> all_documents() {
  return {{"cube", textured_cube()},
          {"mixed", mixed_scene()},
          {"features", features_scene()},
          {"empty", GltfDocument{}}};
}

}  // namespace kiln::samples
