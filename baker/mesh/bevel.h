// Bevelling: chamfering or rounding chosen edges of a mesh.
//
// Scope. Each bevelled edge is replaced by a strip `width` wide on each side
// (measured perpendicular to the edge within each face), flat for one segment
// (a chamfer) or following a circular-arc profile for more. Around a vertex,
// the faces between two consecutive bevelled edges (a "sector") share one new
// vertex:
// - a sector of one face: the point `width` from both bevelled edges, in the
//   face's plane;
// - a sector of two faces: the point on their shared (unbevelled) edge, slid
//   so that it is `width` from the bevelled edges (the mean of the two faces'
//   distances where their angles differ);
// - more faces between two bevelled edges cannot keep every face planar: an
//   error (parameter "edges").
// A vertex with three or more bevelled edges gets a corner patch: one polygon
// for a chamfer, a fan of triangles around a centre on the rounding sphere
// for more segments. Where exactly two bevelled edges meet the strips join
// directly; where one bevelled edge ends, its strip narrows to the vertex.
// So a cube with every edge bevelled keeps its 6 face planes (shrunken) and
// gains 12 edge strips and 8 corner patches; the original face planes stay.
//
// Requirements: every bevelled edge has two faces with opposite windings, and
// every vertex with two or more bevelled edges has a closed, single fan of
// faces (a closed manifold mesh satisfies both). A width that would make a
// face edge vanish or turn over is an error (parameter "width"), never
// clamped: a silently narrower bevel would hide a modelling mistake.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/mesh.h"

namespace kiln {

struct BevelOptions {
  // Distance of the new edges from the bevelled edge, in each face; 0 leaves
  // the mesh unchanged.
  float width = 0.1f;
  // 1: a flat chamfer; n: n quads across each strip on a circular-arc profile.
  int segments = 1;
};

// The most segments bevel_edges accepts.
constexpr int kMaxBevelSegments = 64;
// The most faces bevel_edges makes; more is an error (parameter "segments").
constexpr uint64_t kMaxBevelFaces = 4'000'000;

// Why bevel_edges refused: `param` names the option at fault ("" for the mesh
// itself).
class BevelError : public std::invalid_argument {
 public:
  BevelError(std::string param, const std::string& message)
      : std::invalid_argument(message), param_(std::move(param)) {}
  const std::string& param() const { return param_; }

 private:
  std::string param_;
};

// Per edge of `adj`: 1 where both of its vertices have a non-zero entry in
// vertex_mask (the edges mesh.crease calls selected).
std::vector<uint8_t> edges_between_vertices(const Mesh& mesh, const Adjacency& adj,
                                            const std::vector<uint8_t>& vertex_mask);

// Per edge of `adj`: 1 where the edge has two faces with opposite windings
// whose normals differ by more than `degrees`.
std::vector<uint8_t> edges_sharper_than(const Mesh& mesh, const Adjacency& adj, float degrees);

// Bevels the edges flagged in edge_mask (one entry per edge of
// build_adjacency(mesh)) as described above. Original faces keep their index,
// material and corner attributes (UVs and colours re-interpolated at moved
// corners); strips follow in edge order, then corner patches in vertex order,
// taking their material from a neighbouring face and interpolating its
// neighbours' UVs and colours. Afterwards exactly the new faces are selected.
// Normals, when present, are recomputed smooth below 30 degrees (so a rounded
// bevel shades round, a chamfer stays hard); tangents are dropped; creases on
// bevelled edges are dropped, the others follow their edges. Throws
// BevelError for what it cannot do. Returns the number of faces added.
size_t bevel_edges(Mesh& mesh, const std::vector<uint8_t>& edge_mask, const BevelOptions& options);

}  // namespace kiln
