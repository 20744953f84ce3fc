#include "baker/mesh/deform.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/normals.h"

namespace kiln {
namespace {

template <class F>
void parallel_over(size_t n, F&& body) {
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, n, 1024),
      [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) body(i);
      },
      tbb::static_partitioner());
}

glm::vec3 normalized_or_zero(glm::dvec3 v) {
  const double len = glm::length(v);
  return len > 0.0 ? glm::vec3(v / len) : glm::vec3(0.0f);
}

// Moves every masked vertex v to f(p, v) and carries corner normals and
// tangents through f's Jacobian at p.
template <class F>
void deform_field(Mesh& mesh, const std::vector<uint8_t>& mask, F&& f) {
  const size_t nv = mesh.vertex_count();
  glm::vec3 lo(INFINITY), hi(-INFINITY);
  for (const glm::vec3& p : mesh.positions) lo = glm::min(lo, p), hi = glm::max(hi, p);
  const double extent = nv ? double(glm::length(hi - lo)) : 1.0;
  // Small against the mesh and any feature of the fields, large against
  // double rounding.
  const double h = 1e-5 * std::max(extent, 1.0);
  const bool frames = !mesh.corner_normal.empty() || !mesh.corner_tangent.empty();
  std::vector<glm::dmat3> jacobian(frames ? nv : 0, glm::dmat3(1.0));
  std::vector<glm::vec3> moved(nv);
  parallel_over(nv, [&](size_t v) {
    const glm::dvec3 p(mesh.positions[v]);
    moved[v] = mask[v] ? glm::vec3(f(p, v)) : mesh.positions[v];
    if (!frames || !mask[v]) return;
    for (int k = 0; k < 3; ++k) {
      glm::dvec3 e(0.0);
      e[k] = h;
      jacobian[v][k] = (f(p + e, v) - f(p - e, v)) / (2.0 * h);
    }
  });
  mesh.positions = std::move(moved);
  if (!frames) return;
  const bool normals = !mesh.corner_normal.empty(), tangents = !mesh.corner_tangent.empty();
  parallel_over(mesh.corner_count(), [&](size_t c) {
    const uint32_t v = mesh.corner_vertex[c];
    if (!mask[v]) return;
    const glm::dmat3& j = jacobian[v];
    if (normals)
      mesh.corner_normal[c] =
          normalized_or_zero(glm::transpose(glm::inverse(j)) * glm::dvec3(mesh.corner_normal[c]));
    if (tangents) {
      glm::vec4& t = mesh.corner_tangent[c];
      t = glm::vec4(normalized_or_zero(j * glm::dvec3(glm::vec3(t))), t.w);
    }
  });
}

uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The 12 cube-edge directions of improved Perlin noise, four repeated to make 16.
const glm::dvec3 kGradients[16] = {
    {1, 1, 0}, {-1, 1, 0}, {1, -1, 0}, {-1, -1, 0}, {1, 0, 1}, {-1, 0, 1}, {1, 0, -1}, {-1, 0, -1},
    {0, 1, 1}, {0, -1, 1}, {0, 1, -1}, {0, -1, -1}, {1, 1, 0}, {-1, 1, 0}, {0, -1, 1}, {0, -1, -1}};

double lattice_dot(int64_t x, int64_t y, int64_t z, glm::dvec3 d, uint64_t seed) {
  uint64_t k = mix64(seed + 0x9e3779b97f4a7c15ULL);
  k = mix64(k ^ uint64_t(x));
  k = mix64(k ^ uint64_t(y));
  k = mix64(k ^ uint64_t(z));
  return glm::dot(kGradients[k >> 60], d);
}

double fade(double t) {
  return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

}  // namespace

double gradient_noise3(glm::dvec3 p, uint64_t seed) {
  const glm::dvec3 cell = glm::floor(p);
  const glm::dvec3 d = p - cell;
  const int64_t x = int64_t(cell.x), y = int64_t(cell.y), z = int64_t(cell.z);
  const double u = fade(d.x), v = fade(d.y), w = fade(d.z);
  double corner[8];
  for (int i = 0; i < 8; ++i) {
    const int dx = i & 1, dy = (i >> 1) & 1, dz = (i >> 2) & 1;
    corner[i] = lattice_dot(x + dx, y + dy, z + dz, d - glm::dvec3(dx, dy, dz), seed);
  }
  auto lerp = [](double a, double b, double t) { return a + t * (b - a); };
  const double x00 = lerp(corner[0], corner[1], u), x10 = lerp(corner[2], corner[3], u);
  const double x01 = lerp(corner[4], corner[5], u), x11 = lerp(corner[6], corner[7], u);
  return lerp(lerp(x00, x10, v), lerp(x01, x11, v), w);
}

double noise_fbm3(glm::dvec3 p, double frequency, int octaves, double persistence, uint64_t seed) {
  double sum = 0.0, weight = 1.0, total = 0.0, f = frequency;
  for (int o = 0; o < octaves; ++o) {
    // Each octave its own seed, so octaves do not line up at the origin.
    sum += weight * gradient_noise3(p * f, seed + uint64_t(o) * 0x632be59bd9b4e019ULL);
    total += weight;
    weight *= persistence;
    f *= 2.0;
  }
  return total > 0.0 ? sum / total : 0.0;
}

void bend_vertices(Mesh& mesh, const std::vector<uint8_t>& mask, int axis, int toward,
                   float degrees, float lo, float hi) {
  if (degrees == 0.0f || !(hi > lo)) return;
  const double theta = double(degrees) * 3.14159265358979323846 / 180.0;
  const double length = double(hi) - double(lo);
  const double radius = length / theta;
  deform_field(mesh, mask, [&](glm::dvec3 p, size_t) {
    const double t = p[axis], d = p[toward];
    if (t <= double(lo)) return p;  // exactly unchanged, not rounded through the arc formula
    const double clamped = std::clamp(t, double(lo), double(hi));
    const double phi = theta * (clamped - double(lo)) / length;
    const double extra = t - clamped;
    const double s = std::sin(phi), c = std::cos(phi);
    p[axis] = double(lo) + (radius - d) * s + extra * c;
    p[toward] = radius - (radius - d) * c + extra * s;
    return p;
  });
}

void twist_vertices(Mesh& mesh, const std::vector<uint8_t>& mask, int axis, float degrees_per_unit,
                    glm::vec3 center) {
  if (degrees_per_unit == 0.0f) return;
  const double rate = double(degrees_per_unit) * 3.14159265358979323846 / 180.0;
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  const glm::dvec3 o(center);
  deform_field(mesh, mask, [&](glm::dvec3 p, size_t) {
    const double angle = rate * (p[axis] - o[axis]);
    const double s = std::sin(angle), c = std::cos(angle);
    const double x = p[a] - o[a], y = p[b] - o[b];
    p[a] = o[a] + x * c - y * s;
    p[b] = o[b] + x * s + y * c;
    return p;
  });
}

void noise_vertices(Mesh& mesh, const std::vector<uint8_t>& mask, const NoiseParams& np) {
  if (np.amplitude == 0.0f) return;
  const double amp = np.amplitude;
  if (np.per_axis) {
    const glm::dvec3 axes(np.axes);
    deform_field(mesh, mask, [&](glm::dvec3 p, size_t) {
      glm::dvec3 n;
      for (int k = 0; k < 3; ++k)
        n[k] = noise_fbm3(p, np.frequency, np.octaves, np.persistence, np.seed + uint64_t(k));
      return p + amp * axes * n;
    });
    return;
  }
  const std::vector<glm::vec3> normal = vertex_normals(mesh);
  deform_field(mesh, mask, [&](glm::dvec3 p, size_t v) {
    return p + amp * noise_fbm3(p, np.frequency, np.octaves, np.persistence, np.seed) *
                   glm::dvec3(normal[v]);
  });
}

namespace {

// The shortest rotation taking unit a to unit b (a half turn about some
// perpendicular when they are opposite).
glm::dmat3 rotation_between(glm::dvec3 a, glm::dvec3 b) {
  const double c = glm::dot(a, b);
  if (c < -1.0 + 1e-12) {
    glm::dvec3 axis = glm::cross(a, glm::dvec3(1, 0, 0));
    if (glm::length(axis) < 1e-6) axis = glm::cross(a, glm::dvec3(0, 1, 0));
    axis = glm::normalize(axis);
    return 2.0 * glm::outerProduct(axis, axis) - glm::dmat3(1.0);
  }
  const glm::dvec3 v = glm::cross(a, b);
  const glm::dmat3 k(0, v.z, -v.y, -v.z, 0, v.x, v.y, -v.x, 0);  // columns: k * x = v x x
  return glm::dmat3(1.0) + k + k * k * (1.0 / (1.0 + c));
}

glm::dvec3 unit_area(const Mesh& mesh, size_t f) {
  const glm::dvec3 a = face_area_vector(mesh, f);
  const double len = glm::length(a);
  return len > 0.0 ? a / len : glm::dvec3(0.0);
}

}  // namespace

void displace_vertices(Mesh& mesh, const std::vector<uint8_t>& mask,
                       const std::vector<float>& offsets) {
  const std::vector<glm::vec3> normal = vertex_normals(mesh);
  const bool frames = !mesh.corner_normal.empty() || !mesh.corner_tangent.empty();
  std::vector<glm::dvec3> before(frames ? mesh.face_count() : 0);
  parallel_over(before.size(), [&](size_t f) { before[f] = unit_area(mesh, f); });
  for (size_t v = 0; v < mesh.vertex_count(); ++v)
    if (mask[v]) mesh.positions[v] += offsets[v] * normal[v];
  if (!frames) return;
  parallel_over(mesh.face_count(), [&](size_t f) {
    bool moved = false;
    for (uint32_t c = mesh.face_begin[f]; c < mesh.face_begin[f + 1] && !moved; ++c)
      moved = mask[mesh.corner_vertex[c]] && offsets[mesh.corner_vertex[c]] != 0.0f;
    const glm::dvec3 after = unit_area(mesh, f);
    // A face that collapsed (or was degenerate) has no rotation to follow.
    if (!moved || before[f] == glm::dvec3(0.0) || after == glm::dvec3(0.0)) return;
    const glm::dmat3 r = rotation_between(before[f], after);
    for (uint32_t c = mesh.face_begin[f]; c < mesh.face_begin[f + 1]; ++c) {
      if (!mesh.corner_normal.empty())
        mesh.corner_normal[c] = normalized_or_zero(r * glm::dvec3(mesh.corner_normal[c]));
      if (!mesh.corner_tangent.empty()) {
        glm::vec4& t = mesh.corner_tangent[c];
        t = glm::vec4(normalized_or_zero(r * glm::dvec3(glm::vec3(t))), t.w);
      }
    }
  });
}

}  // namespace kiln
