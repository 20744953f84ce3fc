// High-to-low map baking: detail of a high-resolution mesh baked into a
// texture over the UVs of a low-resolution one, by casting rays (Embree).
//
// For every texel, `samples` points spread over the texel (a fixed
// stratified set, the same in every texel) are looked up in the low mesh's
// UV0 layout (glTF convention: u right, v down the image, texel (x, y)
// spanning [x, x + 1] / width by [y, y + 1] / height). A point inside a
// triangle gives a position P and an interpolated normal N on the low mesh.
// Its ray starts at P + frontal_distance * N (or, with a cage, at the cage's
// point of the same triangle and weights) and runs towards P, on to
// rear_distance beyond it; the first high-mesh triangle it meets is the
// sample's surface point. Points of UV0 outside [0, 1] are not baked.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "baker/mesh/mesh.h"
#include "baker/mesh/ray_scene.h"
#include "baker/texture/texture.h"

namespace kiln {

enum class BakeMap {
  // Cosine-weighted visibility of the hemisphere above the high surface's
  // normal, 1 open .. 0 closed within ray_distance (grey, A = 1).
  ao,
  // The high surface's interpolated normal in the low mesh's tangent frame
  // (below), RGB = 0.5 + 0.5 * n, A = 1.
  normal,
  // Signed distance of the high surface above the low one along the ray,
  // grey 0.5 + 0.5 * d / height_range, clamped to [0, 1].
  height,
  // Mean depth of the high mesh behind the surface: rays into the hemisphere
  // below the normal, each counting min(hit distance, ray_distance);
  // ray_distance or more is 1 (thick), 0 paper-thin.
  thickness,
  // The mean direction of the unoccluded AO rays (the high normal where all
  // are blocked), unit, in the tangent frame as `normal`.
  bent_normal,
};

// Parses "ao", "normal", "height", "thickness", "bent_normal".
bool parse_bake_map(const std::string& name, BakeMap& out);

struct MapBakeOptions {
  BakeMap map = BakeMap::normal;
  int width = 512;
  int height = 512;
  float frontal_distance = 0.1f;  // ray start above the low surface (no cage)
  float rear_distance = 0.1f;     // how far the ray runs below the low surface
  int samples = 4;                // points per texel, averaged (>= 1)
  int dilation = 16;              // gutter passes, one texel each
  int rays = 64;                  // secondary rays per sample (ao, thickness, bent_normal)
  float ray_distance = 1.0f;      // their reach
  float offset = 0.001f;          // their origin above the surface, against self-hits
  float height_range = 0.0f;      // height: distance that maps to 0 and 1; 0: the larger of
                                  // frontal and rear distance (the cage's largest offset with one)
};

struct MapBakeStats {
  size_t covered_texels = 0;    // texels with a sample inside a low triangle
  size_t unreached_texels = 0;  // covered, but no sample's ray met the high mesh
  size_t dilated_texels = 0;    // filled from neighbours by dilation
  uint64_t rays = 0;            // every ray cast
  int first_unreached_x = -1;   // the first unreached texel in row order, if any
  int first_unreached_y = -1;
};

// Bakes one map of `high` (the meshes of `high_scene`, in its order) onto
// the UV0 of `low`. `low` needs UV0; its corner normals are used when present
// (else flat face normals, as the packer shades), its corner tangents when
// present (else MikkTSpace over its triangulation, which is what glTF
// previews of it compute), so a normal map decodes in the previews' frame:
// n = normalize(mat3(T, B, N) * (2 * rgb - 1)) with T, B = w * cross(N, T)
// and N interpolated per vertex and normalised, as three.js and Khronos'
// sample viewer do. `cage` (or null) must have low's vertex count and faces.
// Covered texels no ray reached hold the map's neutral value (flat normal,
// AO and thickness 1, height 0.5); texels no low triangle covers are filled
// by `dilation` passes, each averaging the filled 8-neighbours of the texels
// at the border, and the rest hold the neutral value too. Tiles run in
// parallel (TBB); every texel depends only on its own samples, so the bytes
// do not depend on the thread count. Throws std::invalid_argument on bad
// options or meshes (the message names what is wrong).
Texture bake_map(const Mesh& low, const Mesh* cage, const std::vector<const Mesh*>& high,
                 const RayScene& high_scene, const MapBakeOptions& options,
                 MapBakeStats* stats = nullptr);

// Rays bake_map casts at most for a low mesh covering every texel.
uint64_t map_bake_ray_budget(const MapBakeOptions& options);

}  // namespace kiln
