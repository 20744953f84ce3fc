// Deformers: bend, twist, noise and displacement of (selected) vertices.
//
// Each moves only the vertices whose mask entry is non-zero (one per vertex).
// Bend, twist and noise are smooth fields: corner normals go through the
// inverse transpose of the field's Jacobian (central differences in double)
// and tangents through the Jacobian, so smooth shading stays smooth and hard
// edges stay hard. Displacement has no field; see displace_vertices.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "baker/mesh/mesh.h"

namespace kiln {

// Bends the part of the mesh along `axis` (0 = X, 1 = Y, 2 = Z) between
// coordinates lo < hi into a circular arc of `degrees` in the plane of `axis`
// and `toward` (another axis), curving towards +toward; the arc starts at lo
// on the axis line through the origin. Beyond hi the mesh continues straight
// along the arc's end tangent; below lo it is unchanged. 0 degrees is the
// identity.
void bend_vertices(Mesh& mesh, const std::vector<uint8_t>& mask, int axis, int toward,
                   float degrees, float lo, float hi);

// Rotates each vertex about the `axis` line through `center` by
// degrees_per_unit * (its axis coordinate - center's), counter-clockwise
// seen from +axis. Distances to the axis are kept.
void twist_vertices(Mesh& mesh, const std::vector<uint8_t>& mask, int axis, float degrees_per_unit,
                    glm::vec3 center);

// 3D gradient noise (improved-Perlin style) in about [-1, 1], with a
// permutation shuffled by SplitMix from `seed`: the same on every platform.
double gradient_noise3(glm::dvec3 p, uint64_t seed);

// Sum of `octaves` layers of gradient_noise3, octave o at frequency *
// 2^o with weight persistence^o, divided by the sum of the weights (stays in
// about [-1, 1]).
double noise_fbm3(glm::dvec3 p, double frequency, int octaves, double persistence, uint64_t seed);

struct NoiseParams {
  float amplitude = 0.1f;
  double frequency = 1.0;
  int octaves = 3;
  double persistence = 0.5;
  uint64_t seed = 0;
  // false: along each vertex's mean corner normal; true: along X, Y and Z
  // with independent noises scaled by `axes`.
  bool per_axis = false;
  glm::vec3 axes{1.0f};
};

// Displaces vertices by amplitude * noise_fbm3 of their position.
void noise_vertices(Mesh& mesh, const std::vector<uint8_t>& mask, const NoiseParams& p);

// Moves each masked vertex along vertex_normals (normals.h) by offsets[v]. Corner normals
// are then turned with their face: each face's corners rotate by the shortest
// rotation from the face's old normal to its new one (flat faces stay flat).
void displace_vertices(Mesh& mesh, const std::vector<uint8_t>& mask,
                       const std::vector<float>& offsets);

}  // namespace kiln
