// Laplacian and Taubin smoothing of vertex positions.
#pragma once

#include <cstdint>
#include <vector>

#include "baker/mesh/mesh.h"

namespace kiln {

struct SmoothOptions {
  int iterations = 1;
  float lambda = 0.5f;  // step towards the neighbours' mean, (0, 1]
  // Taubin: each iteration is a lambda step then a mu step (mu < -lambda
  // inflates back what lambda shrank); 0 gives plain Laplacian smoothing.
  float mu = 0.0f;
  // Boundary vertices stay put; otherwise they are smoothed along the
  // boundary only (towards their boundary neighbours), so open edges keep
  // their outline rather than shrinking into the surface.
  bool fix_boundary = true;
};

// The most iterations smooth_positions accepts.
constexpr int kMaxSmoothIterations = 1000;

// Smooths positions with uniform (umbrella) weights: each vertex moves towards
// the mean of its edge neighbours. Jacobi iterations (every vertex reads the
// previous iteration), so the result is independent of thread count. Only
// vertices with a non-zero vertex_mask entry move (empty mask: all move);
// unmasked ones still act as neighbours. Corner normals, when present, are
// recomputed smooth across every edge (normals.h, smoothing angle 180, creases
// not split): smoothing makes a surface smooth.
void smooth_positions(Mesh& mesh, const SmoothOptions& options,
                      const std::vector<uint8_t>& vertex_mask = {});

}  // namespace kiln
