#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "baker/bake/preview.h"
#include "baker/mesh/combine.h"
#include "baker/mesh/map_bake.h"
#include "baker/mesh/normals.h"
#include "baker/mesh/primitives.h"
#include "baker/mesh/ray_scene.h"
#include "baker/mesh/subdivide.h"
#include "baker/mesh/tangents.h"
#include "baker/mesh/transform.h"
#include "baker/mesh/triangulate.h"
#include "packer/programs.h"
#include "support/mikktspace_reference.h"
#include "support/threads.h"

namespace {

using kiln::BakeMap;
using kiln::MapBakeOptions;
using kiln::MapBakeStats;
using kiln::Mesh;
using kiln::Texture;

Mesh translated(Mesh m, glm::vec3 t) {
  kiln::transform_mesh(m, kiln::trs_matrix({1, 1, 1}, {0, 0, 0}, t));
  return m;
}

Texture bake(const Mesh& low, const Mesh& high, const MapBakeOptions& o,
             MapBakeStats* stats = nullptr, const Mesh* cage = nullptr) {
  const kiln::RayScene scene({&high});
  return kiln::bake_map(low, cage, {&high}, scene, o, stats);
}

MapBakeOptions options(BakeMap map, int size = 32) {
  MapBakeOptions o;
  o.map = map;
  o.width = o.height = size;
  o.samples = 1;
  o.rays = 64;
  o.ray_distance = 10.0f;
  return o;
}

float grey(const Texture& t, int x, int y) {
  return kiln::from_unorm16(t.pixel(x, y)[0]);
}

glm::vec3 vector_at(const Texture& t, int x, int y) {
  const uint16_t* p = t.pixel(x, y);
  return glm::vec3(kiln::from_unorm16(p[0]), kiln::from_unorm16(p[1]), kiln::from_unorm16(p[2])) *
             2.0f -
         1.0f;
}

double angle_degrees(glm::vec3 a, glm::vec3 b) {
  const double c = std::clamp(double(glm::dot(glm::normalize(a), glm::normalize(b))), -1.0, 1.0);
  return std::acos(c) * 180.0 / 3.14159265358979323846;
}

TEST(MapBake, AoOfALonePlaneIsUnoccluded) {
  const Mesh plane = kiln::make_grid({2, 2}, {4, 4});
  MapBakeStats st;
  const Texture t = bake(plane, plane, options(BakeMap::ao), &st);
  EXPECT_EQ(st.covered_texels, 32u * 32u);
  EXPECT_EQ(st.unreached_texels, 0u);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) ASSERT_EQ(t.pixel(x, y)[0], 65535) << x << "," << y;
}

TEST(MapBake, AoInsideAClosedBoxIsFullyOccluded) {
  const Mesh plane = kiln::make_grid({1, 1}, {2, 2});
  const Mesh box = kiln::make_cube({3, 3, 3}, {1, 1, 1});
  const Mesh high = kiln::merge_meshes({&plane, &box});
  const Texture t = bake(plane, high, options(BakeMap::ao));
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) ASSERT_EQ(t.pixel(x, y)[0], 0) << x << "," << y;
}

TEST(MapBake, AoDarkensUnderARoofAndNotBeyondIt) {
  const Mesh floor = kiln::make_grid({2, 2}, {4, 4});
  // A roof over the x > 0 half, low enough to block most of the hemisphere.
  const Mesh roof = translated(kiln::make_grid({1, 2}, {1, 1}), {0.5f, 0.1f, 0.0f});
  const Mesh high = kiln::merge_meshes({&floor, &roof});
  MapBakeOptions o = options(BakeMap::ao);
  o.ray_distance = 0.5f;
  o.frontal_distance = 0.05f;  // the roof is above the ray start
  const Texture t = bake(floor, high, o);
  // u runs along +X: the left quarter is far from the roof, the right one under it.
  EXPECT_GT(grey(t, 2, 16), 0.99f);
  EXPECT_LT(grey(t, 28, 16), 0.3f);
}

TEST(MapBake, HeightIsTheSignedDistanceOverTheRange) {
  const Mesh low = kiln::make_grid({2, 2}, {2, 2});
  MapBakeOptions o = options(BakeMap::height);
  o.frontal_distance = o.rear_distance = 0.1f;
  for (float d : {0.05f, -0.05f, 0.0f}) {
    const Texture t = bake(low, translated(low, {0, d, 0}), o);
    const float expected = 0.5f + 0.5f * d / 0.1f;
    for (int y = 0; y < 32; y += 5)
      for (int x = 0; x < 32; x += 5) ASSERT_NEAR(grey(t, x, y), expected, 1e-4f) << d;
  }
  o.height_range = 0.2f;
  const Texture t = bake(low, translated(low, {0, 0.05f, 0}), o);
  EXPECT_NEAR(grey(t, 10, 10), 0.5f + 0.5f * 0.05f / 0.2f, 1e-4f);
}

TEST(MapBake, ThicknessGrowsWithTheSlab) {
  // The low surface is the slab's top face; rays go down into it.
  float previous = 0.0f;
  for (float depth : {0.05f, 0.2f, 0.8f}) {
    const Mesh slab = translated(kiln::make_cube({4, depth, 4}, {1, 1, 1}), {0, -depth / 2, 0});
    const Mesh low = kiln::make_grid({1, 1}, {1, 1});
    MapBakeOptions o = options(BakeMap::thickness, 8);
    o.ray_distance = 1.0f;
    o.frontal_distance = 0.01f;
    o.rear_distance = 0.01f;
    const Texture t = bake(low, slab, o);
    const float v = grey(t, 4, 4);
    // Cosine-weighted rays straight down travel `depth` / cos(theta): more
    // than the depth, never more than the reach.
    EXPECT_GE(v, depth * 0.99f) << depth;
    EXPECT_LE(v, 1.0f);
    EXPECT_GT(v, previous) << depth;
    previous = v;
  }
}

TEST(MapBake, BentNormalsLeanAwayFromAWall) {
  const Mesh floor = kiln::make_grid({2, 2}, {4, 4});
  MapBakeOptions o = options(BakeMap::bent_normal);
  o.ray_distance = 5.0f;
  // Alone, the open hemisphere's mean direction is the normal (0, 0, 1).
  const Texture open = bake(floor, floor, o);
  EXPECT_LT(angle_degrees(vector_at(open, 16, 16), {0, 0, 1}), 3.0);
  // A wall along +X (at x = 1.05) blocks that side: the bent normal leans
  // towards -X, which is -u: the tangent (+u) component turns negative.
  Mesh wall = kiln::make_grid({4, 4}, {1, 1});
  kiln::transform_mesh(wall, kiln::trs_matrix({1, 1, 1}, {0, 0, 90}, {1.05f, 0, 0}));
  const Mesh high = kiln::merge_meshes({&floor, &wall});
  const Texture t = bake(floor, high, o);
  const glm::vec3 near_wall = vector_at(t, 30, 16);
  EXPECT_LT(near_wall.x, -0.2f);
  EXPECT_NEAR(near_wall.y, 0.0f, 0.1f);
}

// glTF's normal texture convention, read off the texels with no tangent
// frame in between: on a grid (u along +X, v along +Z, so the image's top
// lies towards -Z), a high surface whose normal leans towards the image's top
// stores green above 0.5, and one leaning towards the image's right stores
// red above 0.5.
TEST(MapBake, NormalMapFollowsGltfsConventionPlusXRightPlusYUp) {
  const Mesh low = kiln::make_grid({2.0f, 2.0f}, {1, 1});
  MapBakeOptions o = options(BakeMap::normal, 16);
  o.frontal_distance = 1.0f;
  o.rear_distance = 1.0f;
  auto baked_at_centre = [&](glm::vec3 rotate_degrees) {
    Mesh high = low;
    kiln::transform_mesh(high, kiln::trs_matrix({1, 1, 1}, rotate_degrees, {0, 0, 0}));
    high.corner_normal = kiln::flat_corner_normals(high);
    return vector_at(bake(low, high, o), 8, 8);
  };
  // About X by -20 degrees: +Y turns towards -Z, the image's top.
  const glm::vec3 towards_top = baked_at_centre({-20.0f, 0.0f, 0.0f});
  EXPECT_NEAR(towards_top.y, std::sin(glm::radians(20.0f)), 0.01f);
  EXPECT_NEAR(towards_top.x, 0.0f, 0.01f);
  // About Z by -20 degrees: +Y turns towards +X, the image's right.
  const glm::vec3 towards_right = baked_at_centre({0.0f, 0.0f, -20.0f});
  EXPECT_NEAR(towards_right.x, std::sin(glm::radians(20.0f)), 0.01f);
  EXPECT_NEAR(towards_right.y, 0.0f, 0.01f);
}

// How well a normal map of a subdivided sphere, baked onto its coarse cage
// (smooth or faceted normals), decodes to the fine surface's normals when read
// the way glTF viewers read it: glTF's normal texture convention (+Y towards
// the image's top) in the frame T, B = w * cross(N, T), N interpolated per
// vertex, from tangents the reference MikkTSpace makes for glTF UVs (as a
// viewer makes them; not kiln's). In degrees, at texel centres inside the
// cage's triangles; `worst_y_down` reads the same map with +Y down.
struct SphereDecoding {
  double worst = 0.0, mean = 0.0, worst_y_down = 0.0;
  size_t checked = 0;
};

SphereDecoding decode_sphere_bake(bool faceted_cage) {
  Mesh cage = kiln::make_sphere(1.0f, 12, 6);
  if (faceted_cage) cage.corner_normal = kiln::flat_corner_normals(cage);
  kiln::SubdivideOptions so;
  so.levels = 3;
  Mesh fine = kiln::subdivide_catmull_clark(kiln::make_sphere(1.0f, 12, 6), so);
  // Pushed out onto the unit sphere, whose normal at x is x itself.
  for (glm::vec3& p : fine.positions) p = glm::normalize(p);
  for (size_t c = 0; c < fine.corner_count(); ++c)
    fine.corner_normal[c] = fine.positions[fine.corner_vertex[c]];

  const int size = 256;
  MapBakeOptions o = options(BakeMap::normal, size);
  o.frontal_distance = 0.2f;
  o.rear_distance = 0.2f;
  MapBakeStats st;
  const Texture t = bake(cage, fine, o, &st);
  EXPECT_EQ(st.unreached_texels, 0u);
  // The pole fans leave half of their bands' UV rows empty.
  EXPECT_GT(st.covered_texels, size_t(size * size) * 8 / 10);

  Mesh tri = cage;
  kiln::triangulate_mesh(tri);
  const std::vector<glm::vec4> tangents = kiln::test::reference_tangents(tri, "cage");
  EXPECT_EQ(tangents.size(), tri.corner_count());
  if (tangents.size() != tri.corner_count()) return {};
  SphereDecoding r;
  double sum = 0.0;
  for (int y = 0; y < size; y += 3)
    for (int x = 0; x < size; x += 3) {
      const glm::dvec2 uv((x + 0.5) / size, (y + 0.5) / size);
      for (size_t f = 0; f < tri.face_count(); ++f) {
        const uint32_t c = tri.face_begin[f];
        const glm::dvec2 a(tri.corner_uv0[c]), b(tri.corner_uv0[c + 1]), d(tri.corner_uv0[c + 2]);
        const double den = (b - a).x * (d - a).y - (b - a).y * (d - a).x;
        if (std::abs(den) < 1e-12) continue;
        const double w1 = ((uv - a).x * (d - a).y - (uv - a).y * (d - a).x) / den;
        const double w2 = ((b - a).x * (uv - a).y - (b - a).y * (uv - a).x) / den;
        const double w0 = 1 - w1 - w2;
        // Away from the UV edges, where the baker may pick the neighbour.
        if (w0 < 1e-3 || w1 < 1e-3 || w2 < 1e-3) continue;
        const float w[3] = {float(w0), float(w1), float(w2)};
        glm::vec3 p(0), n(0), tg(0), bt(0);
        for (int i = 0; i < 3; ++i) {
          const glm::vec3 cn = tri.corner_normal[c + i];
          const glm::vec4 ct = tangents[c + i];
          p += w[i] * tri.positions[tri.corner_vertex[c + i]];
          n += w[i] * cn;
          tg += w[i] * glm::vec3(ct);
          bt += w[i] * ct.w * glm::cross(cn, glm::vec3(ct));
        }
        const glm::mat3 tbn(glm::normalize(tg), glm::normalize(bt), glm::normalize(n));
        const glm::vec3 stored = vector_at(t, x, y);
        // Where the cage's normal line meets the unit sphere.
        const glm::dvec3 pd(p), nd(glm::normalize(n));
        const double pn = glm::dot(pd, nd);
        const double s = -pn + std::sqrt(pn * pn - (glm::dot(pd, pd) - 1.0));
        const glm::vec3 expected(glm::normalize(pd + s * nd));
        const double err = angle_degrees(glm::normalize(tbn * stored), expected);
        const glm::vec3 y_down(stored.x, -stored.y, stored.z);
        r.worst_y_down =
            std::max(r.worst_y_down, angle_degrees(glm::normalize(tbn * y_down), expected));
        r.worst = std::max(r.worst, err);
        sum += err;
        ++r.checked;
        break;
      }
    }
  r.mean = r.checked ? sum / double(r.checked) : 0.0;
  return r;
}

// Within 0.25 degrees (16-bit texels and the fine mesh's own faceting; 0.03
// is typical) on a smooth cage, whose map is nearly flat.
TEST(MapBake, NormalMapOfASubdividedSphereDecodedInGltfsFrameMatchesTheFineNormals) {
  const SphereDecoding r = decode_sphere_bake(false);
  ASSERT_GT(r.checked, 4000u);
  EXPECT_LT(r.worst, 0.25) << "mean " << r.mean;
  EXPECT_LT(r.mean, 0.05);
}

// On a faceted cage the map bends normals by up to the facets' angle, so a
// map in another frame (+Y down, as before glTF's frame was kiln's) is off
// by degrees while glTF's frame still decodes within 0.25 degrees.
TEST(MapBake, NormalMapOnAFacetedCageDecodesInGltfsFrameAndNotWithYDown) {
  const SphereDecoding r = decode_sphere_bake(true);
  ASSERT_GT(r.checked, 4000u);
  EXPECT_LT(r.worst, 0.25) << "mean " << r.mean;
  EXPECT_GT(r.worst_y_down, 5.0);
}

// bake_map's frame is MikkTSpace over the low mesh's triangulation; the glTF
// preview of the same mesh (static program, a normal-mapped material) must
// export those very tangents, or the baked map would decode wrongly there.
// With float32 storage they are the same to 0.01 degree; with the default
// compact storage the preview's MikkTSpace runs on the quantised vertices,
// which turns the frame by a fraction of a degree, never flips it.
TEST(MapBake, TheTangentFrameIsTheOneThePreviewExports) {
  auto map = std::make_shared<Texture>(4, 4);
  kiln::Material material;
  material.normal = {map, kiln::Hash128{1, 2}};
  struct Storage {
    bool float32;
    float match;           // how far a preview vertex may lie from its corner
    double worst_degrees;  // between the bake's and the preview's tangents
  };
  for (const Storage& storage : {Storage{true, 1e-6f, 0.01}, Storage{false, 2e-4f, 0.5}})
    for (const Mesh& low :
         {kiln::make_sphere(1.0f, 12, 6), kiln::make_torus(1.0f, 0.3f, 8, 12, 0, 360),
          kiln::make_cube({1, 2, 3}, {2, 1, 1})}) {
      SCOPED_TRACE(storage.float32 ? "float32" : "compact");
      Mesh tri = low;
      kiln::triangulate_mesh(tri);
      const std::vector<glm::vec4> tangents = kiln::mikktspace_tangents(tri);
      kiln::ProgramOptions po;
      po.program = "static";
      if (storage.float32) kiln::use_float32_storage(po);
      const std::vector<kiln::GeoBuffer> gbs = kiln::build_program(low, po);
      const kiln::GltfMesh mesh =
          kiln::preview_gltf_mesh({"x", "static", "op", "hash", &gbs, {&material}, false});
      const kiln::GltfPrimitive& p = mesh.primitives.at(0);
      ASSERT_EQ(p.tangents.size(), p.positions.size());
      size_t matched = 0;
      for (size_t v = 0; v < p.positions.size(); ++v)
        for (size_t c = 0; c < tri.corner_count(); ++c) {
          if (glm::length(tri.positions[tri.corner_vertex[c]] - p.positions[v]) > storage.match ||
              glm::length(tri.corner_normal[c] - p.normals[v]) > storage.match ||
              glm::length(tri.corner_uv0[c] - p.uv0[v]) > 2.0f * storage.match)
            continue;
          EXPECT_LT(angle_degrees(glm::vec3(tangents[c]), glm::vec3(p.tangents[v])),
                    storage.worst_degrees)
              << v;
          EXPECT_EQ(tangents[c].w, p.tangents[v].w) << v;
          ++matched;
          break;
        }
      EXPECT_EQ(matched, p.positions.size());
    }
}

TEST(MapBake, SameBytesForAnyThreadCount) {
  const Mesh cage = kiln::make_sphere(1.0f, 10, 5);
  kiln::SubdivideOptions so;
  so.levels = 2;
  const Mesh fine = kiln::subdivide_catmull_clark(cage, so);
  // More threads than the machine may have cores, so the split is real.
  for (BakeMap map : {BakeMap::ao, BakeMap::normal, BakeMap::thickness}) {
    MapBakeOptions o = options(map, 64);
    o.samples = 4;
    o.rays = 16;
    o.ray_distance = 0.5f;
    Texture one, four;
    kiln::test::on_threads(1, [&] { one = bake(cage, fine, o); });
    kiln::test::on_threads(kiln::test::kManyThreads, [&] { four = bake(cage, fine, o); });
    EXPECT_EQ(one.rgba, four.rgba) << int(map);
  }
}

TEST(MapBake, UnreachedTexelsAreCountedAndNeutral) {
  const Mesh low = kiln::make_grid({2, 2}, {2, 2});
  const Mesh far_away = translated(low, {0, 5, 0});
  MapBakeStats st;
  const Texture t = bake(low, far_away, options(BakeMap::normal, 16), &st);
  EXPECT_EQ(st.covered_texels, 256u);
  EXPECT_EQ(st.unreached_texels, 256u);
  EXPECT_EQ(st.first_unreached_x, 0);
  EXPECT_EQ(st.first_unreached_y, 0);
  EXPECT_LT(angle_degrees(vector_at(t, 7, 7), {0, 0, 1}), 0.01);
}

// A grid whose UVs fill only the left half, baked onto a raised copy.
TEST(MapBake, DilationFillsTheGutterFromTheIsland) {
  Mesh low = kiln::make_grid({2, 2}, {2, 2});
  for (glm::vec2& uv : low.corner_uv0) uv.x *= 0.5f;
  MapBakeOptions o = options(BakeMap::height, 32);
  o.dilation = 4;
  MapBakeStats st;
  const Texture t = bake(low, translated(low, {0, 0.05f, 0}), o, &st);
  EXPECT_EQ(st.covered_texels, 16u * 32u);
  EXPECT_EQ(st.dilated_texels, 4u * 32u);
  for (int x = 16; x < 20; ++x) EXPECT_NEAR(grey(t, x, 10), 0.75f, 1e-4f) << x;
  for (int x = 20; x < 32; ++x) EXPECT_NEAR(grey(t, x, 10), 0.5f, 1e-4f) << x;
  o.dilation = 0;
  const Texture bare = bake(low, translated(low, {0, 0.05f, 0}), o);
  EXPECT_NEAR(grey(bare, 16, 10), 0.5f, 1e-4f);
}

TEST(MapBake, ACageReplacesTheFrontalDistance) {
  const Mesh low = kiln::make_grid({2, 2}, {2, 2});
  const Mesh high = translated(low, {0, 0.3f, 0});
  MapBakeOptions o = options(BakeMap::height, 16);
  o.frontal_distance = 0.01f;
  o.rear_distance = 0.01f;
  MapBakeStats st;
  bake(low, high, o, &st);
  EXPECT_EQ(st.unreached_texels, st.covered_texels);  // out of reach without a cage
  const Mesh cage = translated(low, {0, 0.4f, 0});
  const Texture t = bake(low, high, o, &st, &cage);
  EXPECT_EQ(st.unreached_texels, 0u);
  // The range is the cage's offset, 0.4: 0.3 above maps to 0.5 + 0.5 * 0.75.
  EXPECT_NEAR(grey(t, 8, 8), 0.875f, 1e-4f);
}

TEST(MapBake, RejectsMeshesItCannotBake) {
  Mesh low = kiln::make_grid({2, 2}, {2, 2});
  const Mesh high = low;
  const MapBakeOptions o = options(BakeMap::normal, 8);
  Mesh no_uv = low;
  no_uv.corner_uv0.clear();
  EXPECT_THROW(bake(no_uv, high, o), std::invalid_argument);
  const Mesh other = kiln::make_grid({2, 2}, {3, 3});
  EXPECT_THROW(bake(low, high, o, nullptr, &other), std::invalid_argument);
  MapBakeOptions zero = o;
  zero.frontal_distance = zero.rear_distance = 0.0f;
  EXPECT_THROW(bake(low, high, zero), std::invalid_argument);
}

}  // namespace
