#include "baker/mesh/primitives.h"

#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <string>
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

// The segment count along the axis that direction `d` (a unit axis) lies on.
int axis_count(glm::ivec3 d, glm::ivec3 n) {
  return d.x != 0 ? n.x : d.y != 0 ? n.y : n.z;
}

// Cube vertices by integer lattice position in [0, n]. Only points on the
// cube's edges belong to more than one side, so only those go through the map.
class CubeLattice {
 public:
  CubeLattice(Mesh& mesh, glm::vec3 size, glm::ivec3 n) : mesh_(mesh), size_(size), n_(n) {}

  uint32_t vertex(glm::ivec3 p) {
    const int on_border =
        (p.x == 0 || p.x == n_.x) + (p.y == 0 || p.y == n_.y) + (p.z == 0 || p.z == n_.z);
    if (on_border < 2) return add(p);
    const uint64_t key = (uint64_t(p.x) << 42) | (uint64_t(p.y) << 21) | uint64_t(p.z);
    auto [it, inserted] = shared_.try_emplace(key, 0);
    if (inserted) it->second = add(p);
    return it->second;
  }

 private:
  uint32_t add(glm::ivec3 p) {
    mesh_.positions.push_back((glm::vec3(p) / glm::vec3(n_) - 0.5f) * size_);
    return uint32_t(mesh_.positions.size() - 1);
  }

  Mesh& mesh_;
  glm::vec3 size_;
  glm::ivec3 n_;
  std::unordered_map<uint64_t, uint32_t> shared_;
};

void add_cube_side(Mesh& mesh, CubeLattice& lattice, const Side& s, glm::ivec3 n) {
  const glm::ivec3 r = s.right();
  const int na = axis_count(r, n), nb = axis_count(s.up, n);
  // The vertex of every grid point (a, b) of the side, row-major in b.
  std::vector<uint32_t> grid;
  grid.reserve(size_t(na + 1) * size_t(nb + 1));
  for (int b = 0; b <= nb; ++b)
    for (int a = 0; a <= na; ++a) {
      glm::ivec3 p;
      for (int k = 0; k < 3; ++k) p[k] = lattice_axis(s.normal[k], r[k], s.up[k], a, b, n[k]);
      grid.push_back(lattice.vertex(p));
    }
  auto vert = [&](int a, int b) { return grid[size_t(b) * size_t(na + 1) + size_t(a)]; };
  const glm::vec3 normal(s.normal);
  // glTF's v runs down the image, so v = 1 at the bottom of the side.
  auto uv = [&](int a, int b) {
    return glm::vec2(float(a) / float(na), 1.0f - float(b) / float(nb));
  };
  for (int b = 0; b < nb; ++b) {
    for (int a = 0; a < na; ++a) {
      mesh.add_face({vert(a, b), vert(a + 1, b), vert(a + 1, b + 1), vert(a, b + 1)},
                    {normal, normal, normal, normal},
                    {uv(a, b), uv(a + 1, b), uv(a + 1, b + 1), uv(a, b + 1)});
    }
  }
}

void check_face_cap(uint64_t faces) {
  if (faces > kMaxPrimitiveFaces)
    throw std::length_error(std::to_string(faces) + " faces is more than the limit of " +
                            std::to_string(kMaxPrimitiveFaces));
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

Mesh make_cube(glm::vec3 size, glm::ivec3 segments) {
  const uint64_t nx = uint64_t(segments.x), ny = uint64_t(segments.y), nz = uint64_t(segments.z);
  const uint64_t faces = 2 * (nx * ny + ny * nz + nz * nx);
  check_face_cap(faces);
  Mesh mesh;
  reserve_faces(mesh, faces + 2, faces, 4 * faces);
  CubeLattice lattice(mesh, size, segments);
  for (const Side& s : kSides) add_cube_side(mesh, lattice, s, segments);
  return mesh;
}

Mesh make_sphere(float radius, int segments, int rings) {
  const size_t segs = size_t(segments);
  check_face_cap(uint64_t(segments) * uint64_t(rings));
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

namespace {

constexpr double kPi = std::numbers::pi;

// Unit vector at azimuth phi in the XZ plane (phi = 0 at +Z, towards +X), and
// its derivative: the direction of growing azimuth.
glm::dvec3 azimuth_dir(double phi) {
  return {std::sin(phi), 0.0, std::cos(phi)};
}
glm::dvec3 azimuth_tangent(double phi) {
  return {std::cos(phi), 0.0, -std::sin(phi)};
}

// One corner of a face under construction.
struct Corner {
  uint32_t vertex;
  glm::vec3 normal;
  glm::vec2 uv;
};

// Appends a face after dropping corners that repeat the previous vertex, so
// that quads touching an apex or a centre collapse into triangles; a face left
// with fewer than 3 corners has no area and is dropped.
void add_collapsed(Mesh& mesh, std::initializer_list<Corner> corners) {
  Corner kept[4];
  size_t n = 0;
  for (const Corner& c : corners)
    if (n == 0 || kept[n - 1].vertex != c.vertex) kept[n++] = c;
  while (n > 1 && kept[n - 1].vertex == kept[0].vertex) --n;
  if (n < 3) return;
  for (size_t i = 0; i < n; ++i) {
    mesh.corner_vertex.push_back(kept[i].vertex);
    mesh.corner_normal.push_back(kept[i].normal);
    mesh.corner_uv0.push_back(kept[i].uv);
  }
  mesh.face_begin.push_back(uint32_t(mesh.corner_vertex.size()));
  mesh.face_material.push_back(0);
}

// Vertices by an exact integer key; indices follow first use, so they are
// deterministic whatever the hash order.
class KeyedVertices {
 public:
  explicit KeyedVertices(Mesh& mesh) : mesh_(mesh) {}

  template <class Position>
  uint32_t get(uint64_t key, Position&& position) {
    auto [it, inserted] = index_.try_emplace(key, 0);
    if (inserted) {
      it->second = uint32_t(mesh_.positions.size());
      mesh_.positions.push_back(glm::vec3(position()));
    }
    return it->second;
  }

 private:
  Mesh& mesh_;
  std::unordered_map<uint64_t, uint32_t> index_;
};

uint64_t key3(uint64_t a, uint64_t b, uint64_t c) {
  return (a << 42) | (b << 21) | c;
}

}  // namespace

Mesh make_grid(glm::vec2 size, glm::ivec2 segments) {
  const int nx = segments.x, nz = segments.y;
  const uint64_t faces = uint64_t(nx) * uint64_t(nz);
  check_face_cap(faces);
  Mesh mesh;
  reserve_faces(mesh, size_t(nx + 1) * size_t(nz + 1), faces, 4 * faces);
  for (int z = 0; z <= nz; ++z)
    for (int x = 0; x <= nx; ++x)
      mesh.positions.push_back(
          {(float(x) / float(nx) - 0.5f) * size.x, 0.0f, (float(z) / float(nz) - 0.5f) * size.y});
  auto vert = [&](int x, int z) { return uint32_t(z * (nx + 1) + x); };
  auto uv = [&](int x, int z) { return glm::vec2(float(x) / float(nx), float(z) / float(nz)); };
  const glm::vec3 up(0.0f, 1.0f, 0.0f);
  for (int z = 0; z < nz; ++z)
    for (int x = 0; x < nx; ++x)
      // Counter-clockwise seen from +Y: towards +Z first, then +X.
      mesh.add_face({vert(x, z), vert(x, z + 1), vert(x + 1, z + 1), vert(x + 1, z)},
                    {up, up, up, up}, {uv(x, z), uv(x, z + 1), uv(x + 1, z + 1), uv(x + 1, z)});
  return mesh;
}

Mesh make_icosphere(float radius, int level) {
  if (level > 10) check_face_cap(UINT64_MAX);
  const int k = 1 << level;  // segments along each icosahedron edge
  const uint64_t faces = 20 * uint64_t(k) * uint64_t(k);
  check_face_cap(faces);
  Mesh mesh;
  reserve_faces(mesh, faces / 2 + 2, faces, 3 * faces);

  // Icosahedron: north pole 0, upper ring 1..5, lower ring 6..10 (half a
  // step round), south pole 11.
  glm::dvec3 base[12];
  const double lat = std::atan(0.5);
  base[0] = {0.0, 1.0, 0.0};
  base[11] = {0.0, -1.0, 0.0};
  for (int i = 0; i < 5; ++i) {
    const double phi = 2.0 * kPi * i / 5.0;
    base[1 + i] = azimuth_dir(phi) * std::cos(lat) + glm::dvec3(0.0, std::sin(lat), 0.0);
    base[6 + i] =
        azimuth_dir(phi + kPi / 5.0) * std::cos(lat) - glm::dvec3(0.0, std::sin(lat), 0.0);
  }
  // The 20 faces, counter-clockwise from outside, each with its place in the
  // net (edge length 1, y down like v): per column i a top, two middle and a
  // bottom triangle.
  struct NetFace {
    int v[3];
    glm::dvec2 t[3];
  };
  std::vector<NetFace> net;
  const double h = std::sqrt(3.0) / 2.0;
  for (int i = 0; i < 5; ++i) {
    const int u0 = 1 + i, u1 = 1 + (i + 1) % 5, l0 = 6 + i, l1 = 6 + (i + 1) % 5;
    const double x = i;
    net.push_back({{0, u0, u1}, {{x + 0.5, 0}, {x, h}, {x + 1, h}}});
    net.push_back({{u0, l0, u1}, {{x, h}, {x + 0.5, 2 * h}, {x + 1, h}}});
    net.push_back({{u1, l0, l1}, {{x + 1, h}, {x + 0.5, 2 * h}, {x + 1.5, 2 * h}}});
    net.push_back({{l0, 11, l1}, {{x + 0.5, 2 * h}, {x + 1, 3 * h}, {x + 1.5, 2 * h}}});
  }
  const double uv_scale = 1.0 / 5.5;

  // A point of face f's triangular lattice is keyed by its barycentric weights
  // on the base vertices: a base vertex or a point on a base edge is shared by
  // the faces that meet there, and keyed so that they all find it.
  KeyedVertices verts(mesh);
  std::vector<glm::vec3> dirs;  // per vertex, for the normals
  for (size_t f = 0; f < net.size(); ++f) {
    const NetFace& nf = net[f];
    auto vertex = [&](int a, int b) {
      const int w[3] = {k - a - b, a, b};
      int ids[3], ws[3], n = 0;
      for (int c = 0; c < 3; ++c)
        if (w[c] > 0) ids[n] = nf.v[c], ws[n++] = w[c];
      uint64_t key;
      if (n == 1) {
        key = uint64_t(ids[0]);
      } else if (n == 2) {
        const int lo = ids[0] < ids[1] ? 0 : 1;
        key =
            (uint64_t(1) << 60) | key3(uint64_t(ids[lo]), uint64_t(ids[1 - lo]), uint64_t(ws[lo]));
      } else {
        key = (uint64_t(2) << 60) | key3(f, uint64_t(a), uint64_t(b));
      }
      const uint32_t v = verts.get(key, [&] {
        const glm::dvec3 p = base[nf.v[0]] * double(w[0]) + base[nf.v[1]] * double(w[1]) +
                             base[nf.v[2]] * double(w[2]);
        return glm::normalize(p) * double(radius);
      });
      if (v == dirs.size()) dirs.push_back(glm::normalize(mesh.positions[v]));
      return v;
    };
    auto corner = [&](int a, int b) {
      const glm::dvec2 t =
          nf.t[0] + (nf.t[1] - nf.t[0]) * (double(a) / k) + (nf.t[2] - nf.t[0]) * (double(b) / k);
      const uint32_t v = vertex(a, b);
      return Corner{v, dirs[v], glm::vec2(t * uv_scale)};
    };
    for (int b = 0; b < k; ++b)
      for (int a = 0; a + b < k; ++a) {
        add_collapsed(mesh, {corner(a, b), corner(a + 1, b), corner(a, b + 1)});
        if (a + b + 1 < k)
          add_collapsed(mesh, {corner(a + 1, b), corner(a + 1, b + 1), corner(a, b + 1)});
      }
  }
  return mesh;
}

Mesh make_cylinder(float bottom_radius, float top_radius, float height, int facets, int slices,
                   int rings, bool caps, float arc_degrees) {
  const bool full = arc_degrees >= 360.0f;
  const double arc = (full ? 360.0 : double(arc_degrees)) * kPi / 180.0;
  const bool bottom_cap = caps && bottom_radius > 0.0f, top_cap = caps && top_radius > 0.0f;
  const bool cut_faces = caps && !full;
  const uint64_t nf = uint64_t(facets), ns = uint64_t(slices), nr = uint64_t(rings);
  check_face_cap(nf * ns + (uint64_t(bottom_cap) + uint64_t(top_cap)) * nf * nr +
                 (cut_faces ? 2 * ns * nr : 0));
  Mesh mesh;

  auto radius_at = [&](int s) {
    if (s == slices) return double(top_radius);
    return double(bottom_radius) + (double(top_radius) - double(bottom_radius)) * s / slices;
  };
  auto y_at = [&](int s) { return double(height) * (double(s) / slices - 0.5); };
  auto phi_at = [&](double j) { return arc * j / facets; };
  // Lattice point (s, q, j): height row s, ring q from the axis (rings on the
  // rim), azimuth column j. Axis points and the closing column of a full
  // circle have one canonical key.
  KeyedVertices verts(mesh);
  auto vertex = [&](int s, int q, int j) {
    if (q == 0 || radius_at(s) == 0.0) q = 0, j = 0;
    if (full && j == facets) j = 0;
    return verts.get(key3(uint64_t(s), uint64_t(q), uint64_t(j)), [&] {
      return azimuth_dir(phi_at(j)) * (radius_at(s) * q / rings) + glm::dvec3(0.0, y_at(s), 0.0);
    });
  };
  // The side's normal leans by the slope; an apex corner takes its face's
  // middle azimuth, as it has no azimuth of its own.
  auto side_normal = [&](double j) {
    return glm::vec3(
        glm::normalize(azimuth_dir(phi_at(j)) * double(height) +
                       glm::dvec3(0.0, double(bottom_radius) - double(top_radius), 0.0)));
  };
  auto side = [&](int s, int j, int face_j) {
    const bool apex = radius_at(s) == 0.0;
    const double jj = apex ? face_j + 0.5 : double(j);
    return Corner{vertex(s, rings, j), side_normal(jj),
                  glm::vec2(float(jj / facets), float(1.0 - double(s) / slices))};
  };
  for (int s = 0; s < slices; ++s)
    for (int j = 0; j < facets; ++j)
      add_collapsed(mesh,
                    {side(s, j, j), side(s, j + 1, j), side(s + 1, j + 1, j), side(s + 1, j, j)});

  // Caps are seen from outside: the top from above with -Z up, the bottom
  // from below with +Z up (as the cube's), both with +X to the right.
  auto cap = [&](int s, int q, int j, float flip) {
    const uint32_t v = vertex(s, q, j);
    const glm::vec3 p = mesh.positions[v];
    const float r = float(radius_at(s));
    return Corner{v, {0.0f, flip, 0.0f}, {0.5f + 0.5f * p.x / r, 0.5f + 0.5f * flip * p.z / r}};
  };
  if (bottom_cap)
    for (int q = 0; q < rings; ++q)
      for (int j = 0; j < facets; ++j)
        add_collapsed(mesh, {cap(0, q + 1, j + 1, -1), cap(0, q + 1, j, -1), cap(0, q, j, -1),
                             cap(0, q, j + 1, -1)});
  if (top_cap)
    for (int q = 0; q < rings; ++q)
      for (int j = 0; j < facets; ++j)
        add_collapsed(mesh, {cap(slices, q + 1, j, 1), cap(slices, q + 1, j + 1, 1),
                             cap(slices, q, j + 1, 1), cap(slices, q, j, 1)});

  if (cut_faces) {
    // Outward normals of the cut planes: against the growing azimuth at the
    // start, along it at the end. u runs from the start edge seen from outside.
    const glm::vec3 start_n(-azimuth_tangent(0.0)), end_n(azimuth_tangent(arc));
    auto cut = [&](int s, int q, int j, glm::vec3 n, bool end) {
      const float u = float(q) / float(rings);
      return Corner{vertex(s, q, j), n, {end ? 1.0f - u : u, float(1.0 - double(s) / slices)}};
    };
    for (int s = 0; s < slices; ++s)
      for (int q = 0; q < rings; ++q) {
        add_collapsed(mesh,
                      {cut(s, q, 0, start_n, false), cut(s, q + 1, 0, start_n, false),
                       cut(s + 1, q + 1, 0, start_n, false), cut(s + 1, q, 0, start_n, false)});
        add_collapsed(mesh,
                      {cut(s, q + 1, facets, end_n, true), cut(s, q, facets, end_n, true),
                       cut(s + 1, q, facets, end_n, true), cut(s + 1, q + 1, facets, end_n, true)});
      }
  }
  return mesh;
}

Mesh make_torus(float major_radius, float minor_radius, int facets, int slices, float phase_degrees,
                float arc_degrees) {
  const bool full = arc_degrees >= 360.0f;
  const double arc = (full ? 360.0 : double(arc_degrees)) * kPi / 180.0;
  const double phase = double(phase_degrees) * kPi / 180.0;
  const uint64_t faces = uint64_t(facets) * uint64_t(slices);
  check_face_cap(faces);
  const int columns = full ? slices : slices + 1;
  Mesh mesh;
  reserve_faces(mesh, size_t(columns) * size_t(facets), faces, 4 * faces);
  // Vertex (i, k): ring step i, tube step k; both wrap when closed.
  std::vector<glm::vec3> normals;
  normals.reserve(size_t(columns) * size_t(facets));
  for (int i = 0; i < columns; ++i) {
    const double theta = arc * i / slices;
    const glm::dvec3 d = azimuth_dir(theta);
    for (int k = 0; k < facets; ++k) {
      const double alpha = phase + 2.0 * kPi * k / facets;
      const glm::dvec3 n = d * std::cos(alpha) + glm::dvec3(0.0, std::sin(alpha), 0.0);
      normals.push_back(glm::vec3(n));
      mesh.positions.push_back(glm::vec3(d * double(major_radius) + n * double(minor_radius)));
    }
  }
  auto corner = [&](int i, int k) {
    const uint32_t v = uint32_t((i % columns) * facets + k % facets);
    return Corner{v, normals[v], {float(i) / float(slices), float(k) / float(facets)}};
  };
  // (ring, tube) is right-handed with the outward normal, so this runs
  // counter-clockwise seen from outside.
  for (int i = 0; i < slices; ++i)
    for (int k = 0; k < facets; ++k)
      add_collapsed(mesh, {corner(i, k), corner(i + 1, k), corner(i + 1, k + 1), corner(i, k + 1)});
  return mesh;
}

Mesh make_disc(float radius, float inner_radius, int facets, int rings) {
  const uint64_t faces = uint64_t(facets) * uint64_t(rings);
  check_face_cap(faces);
  Mesh mesh;
  reserve_faces(mesh, size_t(facets) * size_t(rings + 1) + 1, faces, 4 * faces);
  KeyedVertices verts(mesh);
  auto vertex = [&](int q, int j) {
    const double r = double(inner_radius) + (double(radius) - double(inner_radius)) * q / rings;
    if (r == 0.0) j = 0;
    if (j == facets) j = 0;
    return verts.get(key3(0, uint64_t(q), uint64_t(j)),
                     [&] { return azimuth_dir(2.0 * kPi * j / facets) * r; });
  };
  auto corner = [&](int q, int j) {
    const uint32_t v = vertex(q, j);
    const glm::vec3 p = mesh.positions[v];
    return Corner{v, {0.0f, 1.0f, 0.0f}, {0.5f + 0.5f * p.x / radius, 0.5f + 0.5f * p.z / radius}};
  };
  for (int q = 0; q < rings; ++q)
    for (int j = 0; j < facets; ++j)
      add_collapsed(mesh, {corner(q + 1, j), corner(q + 1, j + 1), corner(q, j + 1), corner(q, j)});
  return mesh;
}

}  // namespace kiln
