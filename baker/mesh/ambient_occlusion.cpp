#include "baker/mesh/ambient_occlusion.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include "baker/graph/cancel.h"
#include "baker/mesh/normals.h"
#include "baker/mesh/ray_scene.h"

namespace kiln {
namespace {

float fract(double x) {
  return float(x - std::floor(x));
}

// An orthonormal basis around unit n (Duff et al. 2017), without a branch on
// the poles but for the sign.
void basis(glm::vec3 n, glm::vec3& t, glm::vec3& b) {
  const float s = std::copysign(1.0f, n.z);
  const float a = -1.0f / (s + n.z);
  const float c = n.x * n.y * a;
  t = glm::vec3(1.0f + s * n.x * n.x * a, s * c, -s * n.x);
  b = glm::vec3(c, s + n.y * n.y * a, -n.y);
}

}  // namespace

float radical_inverse(uint32_t k) {
  k = (k << 16) | (k >> 16);
  k = ((k & 0x55555555u) << 1) | ((k & 0xAAAAAAAAu) >> 1);
  k = ((k & 0x33333333u) << 2) | ((k & 0xCCCCCCCCu) >> 2);
  k = ((k & 0x0F0F0F0Fu) << 4) | ((k & 0xF0F0F0F0u) >> 4);
  k = ((k & 0x00FF00FFu) << 8) | ((k & 0xFF00FF00u) >> 8);
  return float(double(k) * 0x1p-32);
}

glm::vec3 ao_ray_direction(glm::vec3 normal, uint32_t vertex, uint32_t k, uint32_t n) {
  // R2 (Roberts): the plastic-number sequence spreads neighbouring vertices'
  // rotations evenly, so banding does not line up across a surface.
  constexpr double a1 = 0.7548776662466927;
  constexpr double a2 = 0.5698402909980532;
  const float r1 = fract(0.5 + a1 * double(vertex));
  const float r2 = fract(0.5 + a2 * double(vertex));
  float u1 = (float(k) + 0.5f) / float(n) + r1;
  float u2 = radical_inverse(k) + r2;
  if (u1 >= 1.0f) u1 -= 1.0f;
  if (u2 >= 1.0f) u2 -= 1.0f;
  // Malley: a uniform disc point lifted to the hemisphere is cosine-weighted.
  // u1 < 1, so z > 0 and no ray runs along the tangent plane.
  const float r = std::sqrt(u1);
  const float phi = 6.28318530717958647692f * u2;
  const float z = std::sqrt(std::max(0.0f, 1.0f - u1));
  glm::vec3 t, b;
  basis(normal, t, b);
  return t * (r * std::cos(phi)) + b * (r * std::sin(phi)) + normal * z;
}

std::vector<glm::vec3> ao_vertex_normals(const Mesh& mesh) {
  Mesh faces;
  faces.positions = mesh.positions;
  faces.face_begin = mesh.face_begin;
  faces.corner_vertex = mesh.corner_vertex;
  return vertex_normals(faces);
}

std::vector<float> vertex_ambient_occlusion(const Mesh& mesh,
                                            const std::vector<const Mesh*>& occluders,
                                            const AoOptions& o) {
  if (o.rays < 1) throw std::invalid_argument("ambient occlusion needs at least one ray");
  if (!(o.distance > 0.0f)) throw std::invalid_argument("ambient occlusion distance must be > 0");
  std::vector<const Mesh*> all{&mesh};
  all.insert(all.end(), occluders.begin(), occluders.end());
  const RayScene scene(all);
  const std::vector<glm::vec3> normals = ao_vertex_normals(mesh);
  const uint32_t n = uint32_t(o.rays);
  std::vector<float> ao(mesh.vertex_count(), 1.0f);
  const size_t grain = std::max<size_t>(1, 16384 / n);
  // Many rays per vertex of a dense mesh take long: a cancelled run stops
  // within a range.
  const CancelCheck check_cancel;
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, mesh.vertex_count(), grain),
      [&](const tbb::blocked_range<size_t>& range) {
        check_cancel();
        std::vector<RTCRay> rays(o.ray_streams ? n : 0);
        for (size_t v = range.begin(); v != range.end(); ++v) {
          const glm::vec3 nv = normals[v];
          if (nv == glm::vec3(0.0f)) continue;
          const glm::vec3 origin = mesh.positions[v] + o.offset * nv;
          uint32_t escaped = 0;
          if (o.ray_streams) {
            for (uint32_t k = 0; k < n; ++k) {
              const glm::vec3 d = ao_ray_direction(nv, uint32_t(v), k, n);
              rays[k] = occlusion_ray(origin, d, 0.0f, o.distance, k);
            }
            scene.occluded(rays.data(), n, true);
            for (uint32_t k = 0; k < n; ++k) escaped += rays[k].tfar >= 0.0f;
          } else {
            for (uint32_t k = 0; k < n; ++k)
              escaped += !scene.occluded(origin, ao_ray_direction(nv, uint32_t(v), k, n), 0.0f,
                                         o.distance);
          }
          ao[v] = float(escaped) / float(n);
        }
      },
      tbb::static_partitioner());
  check_ray_device("casting occlusion rays");
  return ao;
}

}  // namespace kiln
