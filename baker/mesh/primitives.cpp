#include "baker/mesh/primitives.h"

#include <cmath>
#include <cstdint>
#include <numbers>
#include <unordered_map>
#include <vector>

namespace kiln {
namespace {

// One side of the cube: outward normal and the in-plane axes, with
// right x up = normal so that right-then-up runs counter-clockwise from outside.
struct Side {
  glm::ivec3 normal;
  glm::ivec3 up;
  glm::ivec3 right() const { return glm::ivec3(glm::cross(glm::vec3(up), glm::vec3(normal))); }
};

constexpr Side kSides[6] = {
    {{1, 0, 0}, {0, 1, 0}},  {{-1, 0, 0}, {0, 1, 0}}, {{0, 1, 0}, {0, 0, -1}},
    {{0, -1, 0}, {0, 0, 1}}, {{0, 0, 1}, {0, 1, 0}},  {{0, 0, -1}, {0, 1, 0}},
};

// Lattice coordinate along one axis of grid point (a, b) on a side, in [0, n].
int lattice_axis(int normal, int right, int up, int a, int b, int n) {
  if (normal != 0) return normal > 0 ? n : 0;
  if (right != 0) return right > 0 ? a : n - a;
  return up > 0 ? b : n - b;
}

// Cube vertices by integer lattice position in [0, n]^3. Only points on the
// cube's edges belong to more than one side, so only those go through the map.
class CubeLattice {
 public:
  CubeLattice(Mesh& mesh, glm::vec3 size, int n) : mesh_(mesh), size_(size), n_(n) {}

  uint32_t vertex(glm::ivec3 p) {
    const int on_border =
        (p.x == 0 || p.x == n_) + (p.y == 0 || p.y == n_) + (p.z == 0 || p.z == n_);
    if (on_border < 2) return add(p);
    const uint64_t key = (uint64_t(p.x) << 42) | (uint64_t(p.y) << 21) | uint64_t(p.z);
    auto [it, inserted] = shared_.try_emplace(key, 0);
    if (inserted) it->second = add(p);
    return it->second;
  }

 private:
  uint32_t add(glm::ivec3 p) {
    mesh_.positions.push_back((glm::vec3(p) / float(n_) - 0.5f) * size_);
    return uint32_t(mesh_.positions.size() - 1);
  }

  Mesh& mesh_;
  glm::vec3 size_;
  int n_;
  std::unordered_map<uint64_t, uint32_t> shared_;
};

// The vertex of every grid point (a, b) of one side, row-major in b.
std::vector<uint32_t> side_vertices(CubeLattice& lattice, const Side& s, int n) {
  const glm::ivec3 r = s.right();
  std::vector<uint32_t> grid;
  grid.reserve(size_t(n + 1) * size_t(n + 1));
  for (int b = 0; b <= n; ++b)
    for (int a = 0; a <= n; ++a) {
      glm::ivec3 p;
      for (int k = 0; k < 3; ++k) p[k] = lattice_axis(s.normal[k], r[k], s.up[k], a, b, n);
      grid.push_back(lattice.vertex(p));
    }
  return grid;
}

void add_cube_side(Mesh& mesh, CubeLattice& lattice, const Side& s, int n) {
  const std::vector<uint32_t> grid = side_vertices(lattice, s, n);
  auto vert = [&](int a, int b) { return grid[size_t(b) * size_t(n + 1) + size_t(a)]; };
  const glm::vec3 normal(s.normal);
  const float inv = 1.0f / float(n);
  // glTF's v runs down the image, so v = 1 at the bottom of the side.
  auto uv = [&](int a, int b) { return glm::vec2(float(a) * inv, 1.0f - float(b) * inv); };
  for (int b = 0; b < n; ++b) {
    for (int a = 0; a < n; ++a) {
      mesh.add_face({vert(a, b), vert(a + 1, b), vert(a + 1, b + 1), vert(a, b + 1)},
                    {normal, normal, normal, normal},
                    {uv(a, b), uv(a + 1, b), uv(a + 1, b + 1), uv(a, b + 1)});
    }
  }
}

void reserve_faces(Mesh& mesh, size_t vertices, size_t faces, size_t corners) {
  mesh.positions.reserve(vertices);
  mesh.face_begin.reserve(faces + 1);
  mesh.face_material.reserve(faces);
  mesh.corner_vertex.reserve(corners);
  mesh.corner_normal.reserve(corners);
  mesh.corner_uv0.reserve(corners);
}

// The unit direction at polar angle theta from +Y and azimuth phi, phi = 0 at
// +Z and increasing towards +X, so u grows to the right seen from outside.
glm::vec3 sphere_direction(double theta, double phi) {
  return glm::vec3(glm::dvec3(std::sin(theta) * std::sin(phi), std::cos(theta),
                              std::sin(theta) * std::cos(phi)));
}

}  // namespace

Mesh make_cube(glm::vec3 size, int segments) {
  const size_t n = size_t(segments);
  Mesh mesh;
  reserve_faces(mesh, 6 * n * n + 2, 6 * n * n, 24 * n * n);
  CubeLattice lattice(mesh, size, segments);
  for (const Side& s : kSides) add_cube_side(mesh, lattice, s, segments);
  return mesh;
}

Mesh make_sphere(float radius, int segments, int rings) {
  const size_t segs = size_t(segments);
  Mesh mesh;
  reserve_faces(mesh, 2 + (size_t(rings) - 1) * segs, size_t(rings) * segs,
                4 * size_t(rings) * segs);
  // Vertex 0 is the north pole, then rings 1..rings-1 of `segments` vertices,
  // then the south pole.
  std::vector<glm::vec3> dirs;
  dirs.reserve(mesh.positions.capacity());
  dirs.push_back({0.0f, 1.0f, 0.0f});
  for (int i = 1; i < rings; ++i) {
    const double theta = std::numbers::pi * double(i) / double(rings);
    for (int j = 0; j < segments; ++j)
      dirs.push_back(
          sphere_direction(theta, 2.0 * std::numbers::pi * double(j) / double(segments)));
  }
  dirs.push_back({0.0f, -1.0f, 0.0f});
  for (const glm::vec3& d : dirs) mesh.positions.push_back(d * radius);

  const uint32_t south = uint32_t(dirs.size() - 1);
  auto vert = [&](int i, int j) { return uint32_t(1 + (i - 1) * segments + j % segments); };
  auto uv = [&](int i, double j) {
    return glm::vec2(float(j / double(segments)), float(double(i) / double(rings)));
  };
  auto n = [&](uint32_t v) { return dirs[v]; };
  for (int j = 0; j < segments; ++j) {
    const uint32_t a = vert(1, j), b = vert(1, j + 1);
    mesh.add_face({a, b, 0}, {n(a), n(b), n(0)}, {uv(1, j), uv(1, j + 1), uv(0, j + 0.5)});
  }
  for (int i = 1; i + 1 < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      // Counter-clockwise seen from outside: bottom-left, bottom-right, top-right, top-left.
      const uint32_t bl = vert(i + 1, j), br = vert(i + 1, j + 1);
      const uint32_t tr = vert(i, j + 1), tl = vert(i, j);
      mesh.add_face({bl, br, tr, tl}, {n(bl), n(br), n(tr), n(tl)},
                    {uv(i + 1, j), uv(i + 1, j + 1), uv(i, j + 1), uv(i, j)});
    }
  }
  for (int j = 0; j < segments; ++j) {
    const uint32_t tr = vert(rings - 1, j + 1), tl = vert(rings - 1, j);
    mesh.add_face({south, tr, tl}, {n(south), n(tr), n(tl)},
                  {uv(rings, j + 0.5), uv(rings - 1, j + 1), uv(rings - 1, j)});
  }
  return mesh;
}

}  // namespace kiln
