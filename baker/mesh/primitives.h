// Primitive shapes centred on the origin with counter-clockwise front faces
// (glTF: right-handed, Y up), per-corner normals and UVs (corner_uv0, glTF's v
// running down the image). Closed shapes are welded 2-manifolds: seams live in
// the corner attributes, never in the topology. Azimuths start at +Z and grow
// towards +X (counter-clockwise seen from +Y), so u grows to the right seen
// from outside.
#pragma once

#include <cstdint>

#include <glm/glm.hpp>

#include "baker/mesh/mesh.h"

namespace kiln {

// The most faces any primitive makes. Every function below throws
// std::length_error before allocating when its parameters would exceed it.
inline constexpr uint64_t kMaxPrimitiveFaces = 4'000'000;

// A flat grid in the XZ plane facing +Y, segments.x quads along X and
// segments.y along Z; open. u runs along +X, v along +Z (upright seen from
// above with -Z up, like the cube's top). Requires segments >= 1.
Mesh make_grid(glm::vec2 size, glm::ivec2 segments);

// A box of the given size with segments.x, .y, .z quads along the X, Y and Z
// edges. Vertices on the shared edges and corners are welded (8 vertices at 1
// segment); normals are flat per side; each side's UVs span [0, 1], upright
// seen from outside (the top's up is -Z, the bottom's +Z). Requires
// segments >= 1 on every axis.
Mesh make_cube(glm::vec3 size, glm::ivec3 segments);

// A UV sphere with `segments` vertices around and `rings` bands from pole to
// pole (+Y first). Each pole is one vertex ringed by a triangle fan, quads
// elsewhere; the seam at u = 0 shares its vertices, with u = 1 on the corners
// of its second side. Normals are smooth. Requires segments >= 3, rings >= 2.
Mesh make_sphere(float radius, int segments, int rings);

// An icosahedron (a vertex on each pole) whose triangles are each split into
// 4^level, the new points projected onto the sphere: 20 * 4^level triangles,
// 10 * 4^level + 2 vertices, smooth normals. UVs are the icosahedron's net (5
// strips of 4 triangles) scaled uniformly into u in [0, 1], v in [0, 0.48], so
// triangles keep their shape; seams run along the icosahedron's edges.
// Requires level >= 0 (level 8 is the last under the face cap).
Mesh make_icosphere(float radius, int level);

// A cylinder or cone frustum along Y, from y = -height/2 (bottom_radius) to
// +height/2 (top_radius): `facets` quads around, `slices` bands along Y, and
// `rings` bands from the axis to the rim on each cap and cut face. A zero
// radius makes that end an apex: one vertex, no cap. The side spans
// `arc_degrees` of azimuth from +Z; with `caps` a partial arc is a closed
// wedge (flat cut faces from the axis to the rim), without it an open shell;
// a full arc with caps is closed, without them an open tube. Side normals are
// smooth around and follow the slope; caps and cut faces are flat. Side UVs:
// u along the arc, v = 0 at the top; caps are projected from above (top) and
// below (bottom) into the unit square; cut faces run u from the start edge.
// Requires facets >= 3 (>= 1 for a partial arc), slices >= 1, rings >= 1,
// 0 < arc_degrees <= 360, radii >= 0 and not both 0.
Mesh make_cylinder(float bottom_radius, float top_radius, float height, int facets, int slices,
                   int rings, bool caps, float arc_degrees);

// A torus around Y: its tube of radius `minor_radius` follows a circle of
// radius `major_radius` in the XZ plane over `arc_degrees` (from +Z), in
// `slices` quads along the ring and `facets` around the tube, starting
// `phase_degrees` from the outer equator towards +Y. A full arc is closed and
// welded (genus 1); a partial arc is an open bent tube. Smooth normals; u
// runs along the ring, v around the tube. Requires facets >= 3, slices >= 3
// (>= 1 for a partial arc), 0 < arc_degrees <= 360.
Mesh make_torus(float major_radius, float minor_radius, int facets, int slices, float phase_degrees,
                float arc_degrees);

// A flat disc in the XZ plane facing +Y: `facets` around and `rings` bands
// from `inner_radius` to `radius`. Inner radius 0 gives one centre vertex
// ringed by a triangle fan (a disc, Euler characteristic 1), else an annulus
// (0). UVs project the disc from above into the unit square, as the grid's.
// Requires facets >= 3, rings >= 1, 0 <= inner_radius < radius.
Mesh make_disc(float radius, float inner_radius, int facets, int rings);

}  // namespace kiln
