// Per-vertex ambient occlusion by ray casting (Embree).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "baker/mesh/mesh.h"

namespace kiln {

struct AoOptions {
  int rays = 64;            // per vertex, >= 1
  float distance = 1.0f;    // hits farther than this do not occlude
  float offset = 0.001f;    // ray origins sit this far along the vertex normal
  bool ray_streams = true;  // rtcOccluded1M per vertex, else one rtcOccluded1 per ray
};

// The van der Corput radical inverse of k in base 2, in [0, 1): bit-reversed
// k over 2^32, the second coordinate of the Hammersley set.
float radical_inverse(uint32_t k);

// Direction k of n of the cosine-weighted hemisphere around unit `normal` for
// vertex `vertex`: a Hammersley point set rotated (Cranley-Patterson) by the
// R2 sequence at the vertex index, mapped by Malley's method. Depends on
// nothing but its arguments, so results do not depend on scheduling.
glm::vec3 ao_ray_direction(glm::vec3 normal, uint32_t vertex, uint32_t k, uint32_t n);

// The normal each vertex's hemisphere is oriented along: the area-weighted
// mean of its faces' normals (vertex_normals on the faces alone), whatever
// the corner normals say.
std::vector<glm::vec3> ao_vertex_normals(const Mesh& mesh);

// One value per vertex in [0, 1]: the fraction of its `rays` cosine-weighted
// rays that travel `distance` without hitting `mesh` or any occluder, an
// estimate of the cosine-weighted visibility of the hemisphere. 1 is
// unoccluded; a vertex without a normal (unused, or its faces cancel) gets 1.
// Rays start at position + offset * normal with tnear 0, so the surface right
// at the vertex cannot hit itself. One Embree scene of the mesh and the
// occluders is built per call; vertices run in parallel in static chunks,
// each value depending only on its vertex, so any thread count gives the same
// bytes.
std::vector<float> vertex_ambient_occlusion(const Mesh& mesh,
                                            const std::vector<const Mesh*>& occluders,
                                            const AoOptions& options);

}  // namespace kiln
