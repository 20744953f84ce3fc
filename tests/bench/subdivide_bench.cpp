// Catmull-Clark benchmarks: kiln's subdivide_catmull_clark (OpenSubdiv
// refinement, primvars side by side) against OpenMesh's CatmullClarkT on the
// same 316 x 316 quad grid, two levels (about 100k faces to 1.6M). The
// counter `x_openmesh` is OpenMesh's time (best of 3 after a warm-up,
// measured in this run) divided by kiln's: above 1 kiln is faster.
// CatmullClarkT computes no normals, so the like-for-like figure is
// BM_SubdivideKilnGrid316 with normals off; BM_SubdivideKilnGrid316Normals
// adds kiln's default smooth corner normals (and the adjacency they need) on
// the refined mesh. Every side runs once untimed first.
//
//   build/tests/kiln_bench --benchmark_filter=Subdivide
#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/CatmullClarkT.hh>

#include "baker/mesh/subdivide.h"

namespace {

using OmMesh = OpenMesh::PolyMesh_ArrayKernelT<>;

constexpr int kGrid = 316;
constexpr int kLevels = 2;

// A kGrid x kGrid quad grid in XZ, gently waved so it is not flat.
kiln::Mesh kiln_grid() {
  kiln::Mesh m;
  for (int j = 0; j <= kGrid; ++j)
    for (int i = 0; i <= kGrid; ++i) {
      const float x = float(i) / kGrid, z = float(j) / kGrid;
      m.positions.push_back({x, 0.05f * std::sin(20.0f * x) * std::cos(17.0f * z), z});
    }
  auto v = [](int i, int j) { return uint32_t(j * (kGrid + 1) + i); };
  for (int j = 0; j < kGrid; ++j)
    for (int i = 0; i < kGrid; ++i)
      m.add_face({v(i, j), v(i, j + 1), v(i + 1, j + 1), v(i + 1, j)}, {}, {});
  return m;
}

OmMesh openmesh_grid(const kiln::Mesh& k) {
  OmMesh m;
  std::vector<OmMesh::VertexHandle> vh;
  vh.reserve(k.vertex_count());
  for (const glm::vec3& p : k.positions) vh.push_back(m.add_vertex(OmMesh::Point(p.x, p.y, p.z)));
  std::vector<OmMesh::VertexHandle> face;
  for (size_t f = 0; f < k.face_count(); ++f) {
    face.clear();
    for (uint32_t c = k.face_begin[f]; c < k.face_begin[f + 1]; ++c)
      face.push_back(vh[k.corner_vertex[c]]);
    m.add_face(face);
  }
  return m;
}

double openmesh_once(const OmMesh& base) {
  OmMesh m = base;
  const auto t0 = std::chrono::steady_clock::now();
  OpenMesh::Subdivider::Uniform::CatmullClarkT<OmMesh> cc;
  cc.attach(m);
  cc(kLevels);
  cc.detach();
  const auto t1 = std::chrono::steady_clock::now();
  benchmark::DoNotOptimize(m.n_faces());
  return std::chrono::duration<double>(t1 - t0).count();
}

double g_openmesh_seconds = 0.0;

double openmesh_baseline(const OmMesh& base) {
  if (g_openmesh_seconds == 0.0) {
    openmesh_once(base);  // warm-up
    double best = 1e30;
    for (int i = 0; i < 3; ++i) best = std::min(best, openmesh_once(base));
    g_openmesh_seconds = best;
  }
  return g_openmesh_seconds;
}

void subdivide_kiln(benchmark::State& state, bool normals) {
  const kiln::Mesh grid = kiln_grid();
  const double baseline = openmesh_baseline(openmesh_grid(grid));
  kiln::SubdivideOptions options;
  options.levels = kLevels;
  options.normals = normals;
  benchmark::DoNotOptimize(kiln::subdivide_catmull_clark(grid, options).positions.data());
  size_t faces = 0;
  for (auto _ : state) {
    kiln::Mesh out = kiln::subdivide_catmull_clark(grid, options);
    faces = out.face_count();
    benchmark::DoNotOptimize(out.positions.data());
  }
  state.counters["faces_out"] = double(faces);
  // kIsRate divides by the measured time: baseline seconds per kiln second.
  state.counters["x_openmesh"] =
      benchmark::Counter(baseline * double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_SubdivideKilnGrid316(benchmark::State& state) {
  subdivide_kiln(state, false);
}
BENCHMARK(BM_SubdivideKilnGrid316)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);

void BM_SubdivideKilnGrid316Normals(benchmark::State& state) {
  subdivide_kiln(state, true);
}
BENCHMARK(BM_SubdivideKilnGrid316Normals)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);

void BM_SubdivideOpenMeshGrid316(benchmark::State& state) {
  const OmMesh base = openmesh_grid(kiln_grid());
  openmesh_once(base);  // warm-up
  for (auto _ : state) {
    state.PauseTiming();
    OmMesh m = base;
    state.ResumeTiming();
    OpenMesh::Subdivider::Uniform::CatmullClarkT<OmMesh> cc;
    cc.attach(m);
    cc(kLevels);
    cc.detach();
    benchmark::DoNotOptimize(m.n_faces());
  }
}
BENCHMARK(BM_SubdivideOpenMeshGrid316)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);

}  // namespace
