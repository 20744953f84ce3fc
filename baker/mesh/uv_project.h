// Projected texture coordinates.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "baker/mesh/mesh.h"

namespace kiln {

enum class UvProjection {
  planar,       // along the axis onto the plane across it
  box,          // each face planar along the axis its normal is closest to
  cylindrical,  // u around the axis, v along it
  spherical     // u around the axis, v from the +axis pole to the -axis pole
};

struct UvProjectParams {
  UvProjection mode = UvProjection::planar;
  int axis = 1;  // 0 = X, 1 = Y, 2 = Z
  glm::vec2 scale{1.0f};
  glm::vec2 offset{0.0f};
};

// Writes corner_uv0 of the masked faces (all faces when face_mask is empty) as
// uv * scale + offset, where uv maps the mesh's bounds onto [0, 1]:
// - planar/box: the plane's two axes seen from +axis, upright (v grows
//   downwards, towards -Y, or towards +Z seen from +Y), bounds to [0, 1];
// - cylindrical/spherical: u = angle around the axis through the bounds
//   centre / 360 degrees, counter-clockwise seen from +axis, starting at the
//   next axis (+Y for X, +Z for Y, +X for Z); v = the axis coordinate over the
//   bounds (cylindrical) or the angle from the +axis pole / 180 degrees
//   (spherical). A face straddling the seam gets u > 1 on its far corners
//   instead of spanning the whole texture backwards; corners on the axis take
//   the mean u of the face's other corners.
// Corners of unmasked faces keep their UVs (zero when the mesh had none).
void uv_project(Mesh& mesh, const UvProjectParams& p, const std::vector<uint8_t>& face_mask);

}  // namespace kiln
