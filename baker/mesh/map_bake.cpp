#include "baker/mesh/map_bake.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include "baker/graph/cancel.h"
#include "baker/mesh/ambient_occlusion.h"
#include "baker/mesh/normals.h"
#include "baker/mesh/tangents.h"
#include "baker/mesh/triangulate.h"
#include "formats/io/limits.h"

namespace kiln {
namespace {

// Texels per side of the tiles that run in parallel and bin the low mesh's
// triangles: small enough that a tile's triangle list stays short, large
// enough that the per-tile overhead vanishes.
constexpr int kTile = 16;

// The low mesh ready for lookups: triangulated as the packer does, with the
// normals and tangents its previews shade with, and its triangles binned by
// the tiles their UV bounds touch.
struct LowSurface {
  Mesh tri;
  std::vector<glm::vec3> normals;   // per corner of tri
  std::vector<glm::vec4> tangents;  // per corner of tri
  const Mesh* cage = nullptr;
  int tiles_x = 0;
  int tiles_y = 0;
  std::vector<std::vector<uint32_t>> bins;  // per tile, triangle (= face of tri) indices
};

// A point of the low surface and its shading frame there.
struct SurfacePoint {
  glm::vec3 position;
  glm::vec3 normal;     // unit
  glm::vec3 tangent;    // unit
  glm::vec3 bitangent;  // unit
  glm::vec3 ray_origin;
  glm::vec3 ray_dir;  // unit
  float ray_tfar = 0.0f;
  float surface_t = 0.0f;  // where along the ray the low surface is
};

glm::vec3 safe_normalize(glm::vec3 v, glm::vec3 fallback) {
  const float len = glm::length(v);
  return len > 1e-20f ? v / len : fallback;
}

LowSurface prepare_low(const Mesh& low, const Mesh* cage, const MapBakeOptions& o) {
  if (low.corner_uv0.empty())
    throw std::invalid_argument("the low mesh has no UV0 to bake into (add mesh.uvproject)");
  if (cage && (cage->vertex_count() != low.vertex_count() || cage->face_begin != low.face_begin ||
               cage->corner_vertex != low.corner_vertex))
    throw std::invalid_argument(
        "the cage must have the low mesh's vertices and faces: it has " +
        std::to_string(cage->vertex_count()) + " vertices and " +
        std::to_string(cage->face_count()) + " faces, the low mesh " +
        std::to_string(low.vertex_count()) + " and " + std::to_string(low.face_count()) +
        (cage->vertex_count() == low.vertex_count() && cage->face_count() == low.face_count()
             ? " but in another order"
             : ""));
  LowSurface s;
  s.cage = cage;
  s.tri = low;
  triangulate_mesh(s.tri);
  s.normals = s.tri.corner_normal.empty() ? flat_corner_normals(s.tri) : s.tri.corner_normal;
  if (!s.tri.corner_tangent.empty()) {
    s.tangents = s.tri.corner_tangent;
  } else {
    Mesh m = s.tri;
    m.corner_normal = s.normals;
    s.tangents = mikktspace_tangents(m);
  }

  s.tiles_x = (o.width + kTile - 1) / kTile;
  s.tiles_y = (o.height + kTile - 1) / kTile;
  s.bins.resize(size_t(s.tiles_x) * size_t(s.tiles_y));
  for (size_t f = 0; f < s.tri.face_count(); ++f) {
    const uint32_t c = s.tri.face_begin[f];
    const glm::vec2 a = s.tri.corner_uv0[c], b = s.tri.corner_uv0[c + 1],
                    d = s.tri.corner_uv0[c + 2];
    const glm::vec2 lo = glm::min(a, glm::min(b, d)), hi = glm::max(a, glm::max(b, d));
    if (!(hi.x >= 0.0f && hi.y >= 0.0f && lo.x <= 1.0f && lo.y <= 1.0f)) continue;  // also NaN
    const int x0 = std::clamp(int(std::floor(lo.x * float(o.width))), 0, o.width - 1);
    const int x1 = std::clamp(int(std::floor(hi.x * float(o.width))), 0, o.width - 1);
    const int y0 = std::clamp(int(std::floor(lo.y * float(o.height))), 0, o.height - 1);
    const int y1 = std::clamp(int(std::floor(hi.y * float(o.height))), 0, o.height - 1);
    for (int ty = y0 / kTile; ty <= y1 / kTile; ++ty)
      for (int tx = x0 / kTile; tx <= x1 / kTile; ++tx)
        s.bins[size_t(ty) * size_t(s.tiles_x) + size_t(tx)].push_back(uint32_t(f));
  }
  return s;
}

// The first triangle of the bin whose UVs contain uv, with its barycentric
// weights; false when none does. Points on a shared edge belong to the
// lower-numbered triangle, so seams inside an island leave no cracks.
bool find_triangle(const LowSurface& s, const std::vector<uint32_t>& bin, glm::dvec2 uv,
                   uint32_t& tri, glm::vec3& w) {
  for (uint32_t f : bin) {
    const uint32_t c = s.tri.face_begin[f];
    const glm::dvec2 a(s.tri.corner_uv0[c]), b(s.tri.corner_uv0[c + 1]), d(s.tri.corner_uv0[c + 2]);
    const glm::dvec2 e1 = b - a, e2 = d - a, q = uv - a;
    const double den = e1.x * e2.y - e1.y * e2.x;
    if (!(std::abs(den) > 1e-30)) continue;
    const double w1 = (q.x * e2.y - q.y * e2.x) / den;
    const double w2 = (e1.x * q.y - e1.y * q.x) / den;
    const double w0 = 1.0 - w1 - w2;
    constexpr double eps = -1e-9;
    if (w0 >= eps && w1 >= eps && w2 >= eps) {
      tri = f;
      w = glm::vec3(float(w0), float(w1), float(w2));
      return true;
    }
  }
  return false;
}

SurfacePoint low_point(const LowSurface& s, uint32_t f, glm::vec3 w, const MapBakeOptions& o) {
  const uint32_t c = s.tri.face_begin[f];
  SurfacePoint p{};
  glm::vec3 n(0.0f), t(0.0f), b(0.0f);
  p.position = glm::vec3(0.0f);
  for (int i = 0; i < 3; ++i) {
    const glm::vec3 pos = s.tri.positions[s.tri.corner_vertex[c + i]];
    const glm::vec3 cn = s.normals[c + i];
    const glm::vec4 ct = s.tangents[c + i];
    p.position += w[i] * pos;
    n += w[i] * cn;
    t += w[i] * glm::vec3(ct);
    b += w[i] * (ct.w * glm::cross(cn, glm::vec3(ct)));
  }
  const glm::vec3 c0 = s.tri.positions[s.tri.corner_vertex[c]];
  const glm::vec3 face_n =
      safe_normalize(glm::cross(s.tri.positions[s.tri.corner_vertex[c + 1]] - c0,
                                s.tri.positions[s.tri.corner_vertex[c + 2]] - c0),
                     glm::vec3(0.0f, 0.0f, 1.0f));
  p.normal = safe_normalize(n, face_n);
  p.tangent = safe_normalize(t, glm::vec3(1.0f, 0.0f, 0.0f));
  p.bitangent = safe_normalize(b, glm::cross(p.normal, p.tangent));

  if (s.cage) {
    glm::vec3 cage_p(0.0f);
    for (int i = 0; i < 3; ++i) cage_p += w[i] * s.cage->positions[s.tri.corner_vertex[c + i]];
    const glm::vec3 to_low = p.position - cage_p;
    const float len = glm::length(to_low);
    if (len > 1e-12f) {
      p.ray_origin = cage_p;
      p.ray_dir = to_low / len;
      p.surface_t = len;
      p.ray_tfar = len + o.rear_distance;
      return p;
    }
  }
  p.ray_origin = p.position + o.frontal_distance * p.normal;
  p.ray_dir = -p.normal;
  p.surface_t = o.frontal_distance;
  p.ray_tfar = o.frontal_distance + o.rear_distance;
  return p;
}

// The tangent-space vector whose decoding at p (normalize(TBN * v)) is the
// world vector n: the inverse of the frame, not its transpose, because the
// interpolated T, B and N need not be orthogonal.
glm::vec3 to_tangent_space(const SurfacePoint& p, glm::vec3 n) {
  const glm::mat3 tbn(p.tangent, p.bitangent, p.normal);
  const float det = glm::determinant(tbn);
  const glm::vec3 v = std::abs(det) > 1e-6f ? glm::inverse(tbn) * n : glm::transpose(tbn) * n;
  return safe_normalize(v, glm::vec3(0.0f, 0.0f, 1.0f));
}

struct HighPoint {
  glm::vec3 position;
  glm::vec3 normal;       // interpolated shading normal, unit
  glm::vec3 offset_axis;  // geometric normal on the shading normal's side
};

HighPoint high_point(const std::vector<const Mesh*>& high, const RayHit& hit, glm::vec3 origin,
                     glm::vec3 dir) {
  const Mesh& m = *high[hit.mesh];
  HighPoint h;
  h.position = origin + hit.t * dir;
  const glm::vec3 p0 = m.positions[m.corner_vertex[hit.corners[0]]];
  const glm::vec3 p1 = m.positions[m.corner_vertex[hit.corners[1]]];
  const glm::vec3 p2 = m.positions[m.corner_vertex[hit.corners[2]]];
  const glm::vec3 g = safe_normalize(glm::cross(p1 - p0, p2 - p0), -dir);
  glm::vec3 n = g;
  if (!m.corner_normal.empty()) {
    n = hit.weights[0] * m.corner_normal[hit.corners[0]] +
        hit.weights[1] * m.corner_normal[hit.corners[1]] +
        hit.weights[2] * m.corner_normal[hit.corners[2]];
    n = safe_normalize(n, g);
  }
  h.normal = n;
  h.offset_axis = glm::dot(g, n) < 0.0f ? -g : g;
  return h;
}

bool is_vector_map(BakeMap m) {
  return m == BakeMap::normal || m == BakeMap::bent_normal;
}

glm::vec4 neutral_value(BakeMap m) {
  switch (m) {
    case BakeMap::normal:
    case BakeMap::bent_normal:
      return glm::vec4(0.0f, 0.0f, 1.0f, 0.0f);
    case BakeMap::height:
      return glm::vec4(0.5f);
    case BakeMap::ao:
    case BakeMap::thickness:
      return glm::vec4(1.0f);
  }
  return glm::vec4(0.0f);
}

// Per-tile scratch: ray streams reused across the tile's samples.
struct Scratch {
  std::vector<RTCRay> occlusion;
  std::vector<RTCRayHit> hits;
  uint64_t rays = 0;
};

// The value one sample contributes (see BakeMap), or false when its ray met
// nothing. `seed` picks the rotation of the secondary rays' point set.
bool bake_sample(const std::vector<const Mesh*>& high, const RayScene& scene, const SurfacePoint& p,
                 const MapBakeOptions& o, float height_range, uint32_t seed, Scratch& scratch,
                 glm::vec4& out) {
  RayHit hit;
  ++scratch.rays;
  if (!scene.intersect(p.ray_origin, p.ray_dir, 0.0f, p.ray_tfar, hit)) return false;
  const HighPoint h = high_point(high, hit, p.ray_origin, p.ray_dir);
  const uint32_t n = uint32_t(o.rays);
  switch (o.map) {
    case BakeMap::normal:
      out = glm::vec4(to_tangent_space(p, h.normal), 0.0f);
      return true;
    case BakeMap::height: {
      const float d = p.surface_t - hit.t;
      out = glm::vec4(std::clamp(0.5f + 0.5f * d / height_range, 0.0f, 1.0f));
      return true;
    }
    case BakeMap::ao:
    case BakeMap::bent_normal: {
      const glm::vec3 origin = h.position + o.offset * h.offset_axis;
      for (uint32_t k = 0; k < n; ++k)
        scratch.occlusion[k] =
            occlusion_ray(origin, ao_ray_direction(h.normal, seed, k, n), 0.0f, o.ray_distance, k);
      scene.occluded(scratch.occlusion.data(), n, true);
      scratch.rays += n;
      uint32_t open = 0;
      glm::vec3 sum(0.0f);
      for (uint32_t k = 0; k < n; ++k) {
        const RTCRay& r = scratch.occlusion[k];
        if (r.tfar < 0.0f) continue;
        ++open;
        sum += glm::vec3(r.dir_x, r.dir_y, r.dir_z);
      }
      if (o.map == BakeMap::ao)
        out = glm::vec4(float(open) / float(n));
      else
        out = glm::vec4(to_tangent_space(p, safe_normalize(sum, h.normal)), 0.0f);
      return true;
    }
    case BakeMap::thickness: {
      const glm::vec3 origin = h.position - o.offset * h.offset_axis;
      for (uint32_t k = 0; k < n; ++k)
        scratch.hits[k] = intersection_ray(origin, ao_ray_direction(-h.normal, seed, k, n), 0.0f,
                                           o.ray_distance, k);
      scene.intersect(scratch.hits.data(), n, true);
      scratch.rays += n;
      double depth = 0.0;
      for (uint32_t k = 0; k < n; ++k) {
        const RTCRayHit& r = scratch.hits[k];
        depth += r.hit.geomID == RTC_INVALID_GEOMETRY_ID ? o.ray_distance : r.ray.tfar;
      }
      out = glm::vec4(float(depth / (double(n) * double(o.ray_distance))));
      return true;
    }
  }
  return false;
}

// One pass of gutter dilation: every empty texel with a filled 8-neighbour
// takes their mean. All texels of a pass read the state before it (the new
// values are gathered per row, then written), so the result does not depend
// on the order rows run in; only the gutter's border is held twice.
size_t dilate_once(int w, int h, bool vectors, std::vector<uint8_t>& filled,
                   std::vector<glm::vec4>& values) {
  std::vector<std::vector<std::pair<size_t, glm::vec4>>> rows(static_cast<size_t>(h));
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y != r.end(); ++y)
      for (int x = 0; x < w; ++x) {
        const size_t i = size_t(y) * size_t(w) + size_t(x);
        if (filled[i]) continue;
        glm::vec4 sum(0.0f);
        int count = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int nx = x + dx, ny = y + dy;
            if ((dx == 0 && dy == 0) || nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
            const size_t j = size_t(ny) * size_t(w) + size_t(nx);
            if (!filled[j]) continue;
            sum += values[j];
            ++count;
          }
        if (count == 0) continue;
        glm::vec4 v = sum / float(count);
        if (vectors) v = glm::vec4(safe_normalize(glm::vec3(v), glm::vec3(0.0f, 0.0f, 1.0f)), 0.0f);
        rows[size_t(y)].push_back({i, v});
      }
  });
  size_t total = 0;
  for (const auto& row : rows) {
    for (const auto& [i, v] : row) {
      values[i] = v;
      filled[i] = 1;
    }
    total += row.size();
  }
  return total;
}

}  // namespace

bool parse_bake_map(const std::string& name, BakeMap& out) {
  static const std::pair<const char*, BakeMap> names[] = {{"ao", BakeMap::ao},
                                                          {"normal", BakeMap::normal},
                                                          {"height", BakeMap::height},
                                                          {"thickness", BakeMap::thickness},
                                                          {"bent_normal", BakeMap::bent_normal}};
  for (const auto& [n, m] : names)
    if (name == n) {
      out = m;
      return true;
    }
  return false;
}

uint64_t map_bake_ray_budget(const MapBakeOptions& o) {
  const bool secondary =
      o.map == BakeMap::ao || o.map == BakeMap::bent_normal || o.map == BakeMap::thickness;
  return uint64_t(std::max(o.width, 0)) * uint64_t(std::max(o.height, 0)) *
         uint64_t(std::max(o.samples, 0)) * (1 + (secondary ? uint64_t(std::max(o.rays, 0)) : 0));
}

Texture bake_map(const Mesh& low, const Mesh* cage, const std::vector<const Mesh*>& high,
                 const RayScene& scene, const MapBakeOptions& o, MapBakeStats* stats) {
  // The bake's own --max-texture-side is the op's to check; this is the
  // ceiling no override passes.
  if (o.width < 1 || o.height < 1 || o.width > kTextureSideCeiling ||
      o.height > kTextureSideCeiling)
    throw std::invalid_argument("bake resolution must be 1 to " +
                                std::to_string(kTextureSideCeiling) + " texels per side");
  if (o.samples < 1) throw std::invalid_argument("a bake needs at least one sample per texel");
  if (o.rays < 1) throw std::invalid_argument("a bake needs at least one ray per sample");
  if (!(o.frontal_distance >= 0.0f) || !(o.rear_distance >= 0.0f) ||
      !(o.frontal_distance + o.rear_distance > 0.0f))
    throw std::invalid_argument("the frontal and rear distances must be >= 0 and not both 0");
  if (!(o.ray_distance > 0.0f)) throw std::invalid_argument("the ray distance must be > 0");
  if (o.dilation < 0) throw std::invalid_argument("dilation must be >= 0");

  const LowSurface s = prepare_low(low, cage, o);
  float height_range = o.height_range;
  if (!(height_range > 0.0f)) {
    height_range = std::max(o.frontal_distance, o.rear_distance);
    if (cage) {
      height_range = o.rear_distance;
      for (size_t v = 0; v < low.vertex_count(); ++v)
        height_range = std::max(height_range, glm::length(cage->positions[v] - low.positions[v]));
    }
    if (!(height_range > 0.0f)) height_range = 1.0f;
  }

  const int w = o.width, h = o.height;
  const size_t texels = size_t(w) * size_t(h);
  const glm::vec4 neutral = neutral_value(o.map);
  const bool vectors = is_vector_map(o.map);
  std::vector<glm::vec4> values(texels, neutral);
  // 0: no low triangle under any sample; 1: covered and reached; 2: covered,
  // no ray reached the high mesh (neutral value, kept by dilation).
  std::vector<uint8_t> state(texels, 0);

  // Sample points inside a texel: a stratified Hammersley set centred so
  // that one sample sits at the texel's centre.
  std::vector<glm::dvec2> offsets(size_t(o.samples));
  for (int k = 0; k < o.samples; ++k) {
    double sy = double(radical_inverse(uint32_t(k))) + 0.5 / double(o.samples);
    if (sy >= 1.0) sy -= 1.0;
    offsets[size_t(k)] = glm::dvec2((double(k) + 0.5) / double(o.samples), sy);
  }

  const size_t tiles = s.bins.size();
  std::vector<uint64_t> tile_rays(tiles, 0);
  // A bake can take minutes: a cancelled one stops within a tile.
  const CancelCheck check_cancel;
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, tiles, 1),
      [&](const tbb::blocked_range<size_t>& range) {
        Scratch scratch;
        scratch.occlusion.resize(size_t(o.rays));
        scratch.hits.resize(size_t(o.rays));
        for (size_t t = range.begin(); t != range.end(); ++t) {
          check_cancel();
          const std::vector<uint32_t>& bin = s.bins[t];
          if (bin.empty()) continue;
          scratch.rays = 0;
          const int tx = int(t % size_t(s.tiles_x)), ty = int(t / size_t(s.tiles_x));
          for (int y = ty * kTile; y < std::min(h, (ty + 1) * kTile); ++y)
            for (int x = tx * kTile; x < std::min(w, (tx + 1) * kTile); ++x) {
              const size_t i = size_t(y) * size_t(w) + size_t(x);
              glm::vec4 sum(0.0f);
              int covered = 0, reached = 0;
              for (int k = 0; k < o.samples; ++k) {
                const glm::dvec2 uv((double(x) + offsets[size_t(k)].x) / double(w),
                                    (double(y) + offsets[size_t(k)].y) / double(h));
                uint32_t f;
                glm::vec3 bw;
                if (!find_triangle(s, bin, uv, f, bw)) continue;
                ++covered;
                const SurfacePoint p = low_point(s, f, bw, o);
                const uint32_t seed = uint32_t(i * size_t(o.samples) + size_t(k));
                glm::vec4 v;
                if (!bake_sample(high, scene, p, o, height_range, seed, scratch, v)) continue;
                sum += v;
                ++reached;
              }
              if (covered == 0) continue;
              if (reached == 0) {
                state[i] = 2;
                continue;
              }
              state[i] = 1;
              values[i] = vectors
                              ? glm::vec4(safe_normalize(glm::vec3(sum), glm::vec3(0, 0, 1)), 0.0f)
                              : sum / float(reached);
            }
          tile_rays[t] = scratch.rays;
        }
      },
      tbb::simple_partitioner());
  check_ray_device("baking a map");

  MapBakeStats st;
  for (uint64_t r : tile_rays) st.rays += r;
  for (size_t i = 0; i < texels; ++i) {
    if (state[i] == 0) continue;
    ++st.covered_texels;
    if (state[i] == 2) {
      if (st.unreached_texels == 0) {
        st.first_unreached_x = int(i % size_t(w));
        st.first_unreached_y = int(i / size_t(w));
      }
      ++st.unreached_texels;
    }
  }

  std::vector<uint8_t>& filled = state;  // any non-zero state is filled from here on
  for (int pass = 0; pass < o.dilation; ++pass) {
    check_cancel();
    const size_t n = dilate_once(w, h, vectors, filled, values);
    if (n == 0) break;
    st.dilated_texels += n;
  }

  Texture out(w, h);
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y != r.end(); ++y)
      for (int x = 0; x < w; ++x) {
        const size_t i = size_t(y) * size_t(w) + size_t(x);
        const glm::vec4 v = filled[i] ? values[i] : neutral;
        uint16_t* px = out.pixel(x, y);
        if (vectors) {
          for (int c = 0; c < 3; ++c) px[c] = to_unorm16(0.5f + 0.5f * v[c]);
        } else {
          px[0] = px[1] = px[2] = to_unorm16(v.x);
        }
        px[3] = 65535;
      }
  });
  if (stats) *stats = st;
  return out;
}

}  // namespace kiln
