// Per-face geometry of a Mesh, in double precision.
#pragma once

#include <cstddef>

#include <glm/glm.hpp>

#include "baker/mesh/mesh.h"

namespace kiln {

// Newell's area vector of face f: its length is the face's area and it points
// to the side from which the corners run counter-clockwise. Robust for
// non-planar and non-convex faces; computed relative to the first corner so
// that precision holds far from the origin.
glm::dvec3 face_area_vector(const Mesh& mesh, size_t f);

// The unit normal of face f (the normalised area vector); +Z for a face with
// no area, so shaders never normalise a zero vector.
glm::vec3 face_normal(const Mesh& mesh, size_t f);

// The mean of face f's corner positions.
glm::dvec3 face_centroid(const Mesh& mesh, size_t f);

}  // namespace kiln
