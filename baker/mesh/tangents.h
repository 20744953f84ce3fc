// Per-corner tangents by MikkTSpace's method (Morten Mikkelsen's reference
// implementation, which Blender, Unity, Unreal and glTF's sample viewers use).
//
// How it matches the reference: faces are split into triangles as MikkTSpace
// does (quads along the shorter UV diagonal, ties broken by the shorter
// position diagonal; larger faces, which the reference does not take, as a fan
// from their first corner). Corners are identified by value of (position,
// normal, UV), as the reference welds them. Each triangle gets its tangent and
// bitangent from its UV derivatives and an orientation (the sign of its UV
// area); triangles without UV area join any group. Around each welded vertex,
// triangles reachable through shared edges with the same orientation form a
// tangent-space group (the "4-rule groups", in the reference's order). A
// group's tangent is the angle-weighted sum of its triangles' tangents, each
// projected into the plane of the corner normal, normalised; w = +1 for
// orientation-preserving groups, else -1.
//
// The frame is glTF's: bitangent = cross(N, T) * w points towards decreasing
// v (glTF's UV origin is the image's top-left, so that is the image's up and
// a normal map's +Y), and w = +1 for an unmirrored, upright mapping. The
// reference assumes v grows upwards, so it is fed v flipped (1 - v), as
// Blender's glTF exporter does.
// A quad corner in two groups gets their normalised mean. Computed in double
// rather than the reference's float; the reference's angular subgroup split
// is skipped (its default threshold of 180 degrees only splits exactly
// opposite tangents). Only triangles with UV derivatives start groups, as in
// the reference. Corners no group reaches (degenerate triangles, and
// triangles without UV derivatives that no group reaches) take the tangent of
// another corner with the same welded vertex, else any unit vector
// orthogonal to their normal, w = +1 (the reference leaves the latter at
// (1, 0, 0), w = -1, whatever the normal).
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "baker/mesh/mesh.h"

namespace kiln {

// Tangents for every corner from corner_normal and corner_uv0, which must be
// present (std::invalid_argument otherwise). Unit xyz orthogonal to the
// corner normal (for unit normals), w = +-1, in glTF's frame (above).
std::vector<glm::vec4> mikktspace_tangents(const Mesh& mesh);

}  // namespace kiln
