// Small glTF scenes shared by the GLB writer unit test and write_sample_glb,
// whose output the Khronos validator checks.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "formats/gltf/glb_writer.h"
#include "formats/image/png.h"

namespace kiln::samples {

using Rgb16 = std::array<uint16_t, 3>;

// A size x size checkerboard of two opaque colours, as PNG.
inline std::vector<uint8_t> checker_png(int size, Rgb16 a, Rgb16 b) {
  std::vector<uint16_t> px;
  px.reserve(size_t(size) * size_t(size) * 4);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const Rgb16& c = ((x / 4 + y / 4) % 2 == 0) ? a : b;
      px.insert(px.end(), {c[0], c[1], c[2], 65535});
    }
  return encode_png_rgba8(px.data(), size, size);
}

// A unit cube centred on the origin (positions in [-0.5, 0.5]): 6 faces of 4
// vertices each (24), 12 counter-clockwise triangles (36 indices), outward
// face normals and a full [0, 1] UV square per face.
inline GltfPrimitive cube_primitive(int material) {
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
      p.positions.push_back(0.5f * (f[0] + corner_sign[c].x * f[1] + corner_sign[c].y * f[2]));
      p.normals.push_back(f[0]);
      p.uv0.push_back(corner_uv[c]);
    }
    p.indices.insert(p.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  }
  return p;
}

// The cube with one material whose base colour is a checker PNG.
inline GltfScene textured_cube() {
  GltfScene s;
  s.name = "cube";
  s.images.push_back({checker_png(16, {65535, 32768, 0}, {0, 16384, 65535})});
  GltfMaterial m;
  m.name = "checker";
  m.base_color_factor = {0.8f, 0.9f, 1.0f, 1.0f};
  m.metallic_factor = 0.25f;
  m.roughness_factor = 0.6f;
  m.base_color_image = 0;
  s.materials.push_back(m);
  s.primitives.push_back(cube_primitive(0));
  return s;
}

// A flat grid of (cells + 1)^2 vertices in the XZ plane, facing +Y.
inline GltfPrimitive grid_primitive(uint32_t cells, int material) {
  GltfPrimitive p;
  p.material = material;
  const uint32_t n = cells + 1;
  for (uint32_t z = 0; z < n; ++z)
    for (uint32_t x = 0; x < n; ++x) {
      glm::vec2 uv(float(x) / float(cells), float(z) / float(cells));
      p.positions.push_back({uv.x * 4.0f - 2.0f, -1.0f, uv.y * 4.0f - 2.0f});
      p.normals.push_back({0, 1, 0});
      p.uv0.push_back(uv);
    }
  for (uint32_t z = 0; z < cells; ++z)
    for (uint32_t x = 0; x < cells; ++x) {
      uint32_t i = z * n + x;
      // Counter-clockwise seen from +Y.
      p.indices.insert(p.indices.end(), {i, i + n, i + 1, i + 1, i + n, i + n + 1});
    }
  return p;
}

// Exercises every writer path at once: all five texture slots, a primitive
// with a 32-bit index buffer (66049 vertices), a primitive without material,
// normals or UVs, an empty primitive that must be skipped, non-default
// factors everywhere and an unused, unnamed material with glTF's defaults
// (which tinygltf alone would write as null).
inline GltfScene mixed_scene() {
  GltfScene s;
  s.name = "mixed";
  s.images.push_back({checker_png(8, {65535, 65535, 65535}, {32768, 32768, 32768})});
  s.images.push_back({checker_png(8, {0, 32768, 65535}, {0, 65535, 0})});
  s.images.push_back({checker_png(8, {32768, 32768, 65535}, {40000, 30000, 65535})});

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
  s.materials.push_back(full);
  GltfMaterial plain;
  plain.name = "plain";
  s.materials.push_back(plain);
  GltfMaterial gltf_defaults;
  gltf_defaults.metallic_factor = 1.0f;
  s.materials.push_back(gltf_defaults);

  s.primitives.push_back(cube_primitive(0));
  s.primitives.push_back(grid_primitive(256, 1));
  GltfPrimitive bare;  // one triangle, nothing but positions
  bare.positions = {{0, 1, 0}, {1, 1, 0}, {0, 2, 0}};
  bare.indices = {0, 1, 2};
  s.primitives.push_back(bare);
  GltfPrimitive empty;  // vertices but no triangles: skipped
  empty.positions = {{0, 0, 0}};
  s.primitives.push_back(empty);
  return s;
}

}  // namespace kiln::samples
