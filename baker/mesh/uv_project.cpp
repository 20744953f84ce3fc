#include "baker/mesh/uv_project.h"

#include <cmath>

#include "baker/mesh/face_geometry.h"

namespace kiln {
namespace {

constexpr double kPi = 3.14159265358979323846;

// (u, v) of a planar projection along `axis`, upright seen from +axis.
glm::dvec2 planar(glm::dvec3 q, int axis) {
  switch (axis) {
    case 0:
      return {-q.z, -q.y};
    case 1:
      return {q.x, q.z};
    default:
      return {q.x, -q.y};
  }
}

}  // namespace

void uv_project(Mesh& mesh, const UvProjectParams& p, const std::vector<uint8_t>& face_mask) {
  if (mesh.corner_uv0.empty()) mesh.corner_uv0.assign(mesh.corner_count(), glm::vec2(0.0f));
  if (mesh.positions.empty()) return;
  glm::dvec3 lo(mesh.positions[0]), hi(mesh.positions[0]);
  for (const glm::vec3& q : mesh.positions) {
    lo = glm::min(lo, glm::dvec3(q));
    hi = glm::max(hi, glm::dvec3(q));
  }
  const glm::dvec3 center = 0.5 * (lo + hi);
  // A flat extent maps to 0 rather than dividing by zero.
  auto fit = [](double x, double a, double b) { return b > a ? (x - a) / (b - a) : 0.0; };
  auto planar_uv = [&](glm::dvec3 q, int axis) {
    const glm::dvec2 t = planar(q, axis), tlo = planar(lo, axis), thi = planar(hi, axis);
    const glm::dvec2 a = glm::min(tlo, thi), b = glm::max(tlo, thi);
    return glm::dvec2(fit(t.x, a.x, b.x), fit(t.y, a.y, b.y));
  };
  const int ax = p.axis, a1 = (ax + 1) % 3, a2 = (ax + 2) % 3;

  std::vector<glm::dvec2> uv;
  std::vector<uint8_t> on_axis;
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    if (!face_mask.empty() && !face_mask[f]) continue;
    const uint32_t b = mesh.face_begin[f], n = mesh.face_size(f);
    uv.assign(n, glm::dvec2(0.0));
    on_axis.assign(n, 0);
    int axis = ax;
    if (p.mode == UvProjection::box) {
      const glm::dvec3 a = glm::abs(face_area_vector(mesh, f));
      axis = a.x >= a.y && a.x >= a.z ? 0 : a.y >= a.z ? 1 : 2;
    }
    for (uint32_t i = 0; i < n; ++i) {
      const glm::dvec3 q(mesh.positions[mesh.corner_vertex[b + i]]);
      if (p.mode == UvProjection::planar || p.mode == UvProjection::box) {
        uv[i] = planar_uv(q, axis);
        continue;
      }
      const glm::dvec3 d = q - center;
      const double radial = std::hypot(d[a1], d[a2]);
      on_axis[i] = radial <= 1e-9 * (1.0 + glm::length(hi - lo));
      double u = std::atan2(d[a2], d[a1]) / (2.0 * kPi);
      if (u < 0.0) u += 1.0;
      const double v = p.mode == UvProjection::cylindrical ? 1.0 - fit(q[ax], lo[ax], hi[ax])
                                                           : std::atan2(radial, d[ax]) / kPi;
      uv[i] = {u, v};
    }
    if (p.mode == UvProjection::cylindrical || p.mode == UvProjection::spherical) {
      double umin = 2.0, umax = -1.0;
      for (uint32_t i = 0; i < n; ++i)
        if (!on_axis[i]) umin = std::min(umin, uv[i].x), umax = std::max(umax, uv[i].x);
      if (umax - umin > 0.5)
        for (uint32_t i = 0; i < n; ++i)
          if (!on_axis[i] && uv[i].x < 0.5) uv[i].x += 1.0;
      double sum = 0.0;
      int count = 0;
      for (uint32_t i = 0; i < n; ++i)
        if (!on_axis[i]) sum += uv[i].x, ++count;
      for (uint32_t i = 0; i < n; ++i)
        if (on_axis[i]) uv[i].x = count ? sum / count : 0.0;
    }
    for (uint32_t i = 0; i < n; ++i)
      mesh.corner_uv0[b + i] = glm::vec2(uv[i] * glm::dvec2(p.scale) + glm::dvec2(p.offset));
  }
}

}  // namespace kiln
