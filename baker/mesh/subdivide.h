// Catmull-Clark subdivision through OpenSubdiv, with creases, boundary rules
// and face-varying UVs.
#pragma once

#include <cstddef>
#include <cstdint>

#include "baker/mesh/mesh.h"

namespace kiln {

// How boundary vertices move (OpenSubdiv's VtxBoundaryInterpolation).
enum class SubdivBoundary {
  edges_only,        // boundary edges sharp, boundary corners smooth
  edges_and_corners  // boundary edges sharp, corners of valence 2 stay put
};

// Where face-varying data (UVs, colours) is interpolated linearly instead of
// smoothly (OpenSubdiv's FVarLinearInterpolation).
enum class SubdivFVarLinear { none, corners_only, corners_plus1, corners_plus2, boundaries, all };

struct SubdivideOptions {
  int levels = 1;
  SubdivBoundary boundary = SubdivBoundary::edges_and_corners;
  SubdivFVarLinear fvar_linear = SubdivFVarLinear::corners_plus1;
  // Recompute smooth corner normals on the result; false leaves them empty,
  // for a later normals pass of one's own (the packer shades faces flat
  // without any).
  bool normals = true;
};

// The most levels subdivide_catmull_clark accepts.
constexpr int kMaxSubdivideLevels = 4;
// The most faces subdivide_catmull_clark may produce, whatever --max-faces
// says (Limits::max_faces is the op's to check): OpenSubdiv indexes with int
// and the result's 4 corners a quad must stay below 2^31.
constexpr size_t kMaxSubdivideFaces = size_t(1) << 28;

// Faces after `levels` Catmull-Clark steps: every corner becomes a quad in the
// first step, every quad four in each further one.
size_t subdivided_face_count(const Mesh& mesh, int levels);

// Catmull-Clark subdivision of a mesh with faces of any degree. Creases become
// OpenSubdiv edge sharpness (10 = infinitely sharp) and come out on the child
// edges, decremented per level as OpenSubdiv does. UVs and colours are
// face-varying (seams kept), materials and face selection pass to child faces,
// a child vertex is selected when all its parents are; tangents are dropped
// and corner normals recomputed by smooth_corner_normals, smooth across every
// edge but the creased ones (angle-weighted), unless options.normals is
// false (then there are none). levels 0
// returns the mesh unchanged. Requires a consistent mesh,
// 0 <= levels <= kMaxSubdivideLevels and subdivided_face_count <= kMaxSubdivideFaces;
// throws std::invalid_argument otherwise.
Mesh subdivide_catmull_clark(const Mesh& mesh, const SubdivideOptions& options);

}  // namespace kiln
