// Mesh core benchmarks against OpenMesh on the same 1000 x 1000 quad grid (a
// height field, so that normals vary). Machines are shared and noisy, so the
// figure that matters is a ratio against OpenMesh measured in the same run:
//
//   build/tests/kiln_bench --benchmark_filter=Mesh
//
// Counter `x_openmesh`: OpenMesh's time for the same job (best of three, in
// this run) divided by kiln's. Targets: adjacency >= 10, normals >= 3.
// Adjacency, fresh: kiln's build_adjacency into a new Adjacency vs building a
// new OpenMesh PolyMesh (add_vertex + add_face, storage reserved up front);
// both allocate (and page-fault) all their memory in the timed region, both
// free it outside. Adjacency, reuse: the steady state of rebuilding after an
// edit, both sides keeping their storage: build_adjacency into the previous
// Adjacency vs OpenMesh clean_keep_reservation() + the same adds.
// Normals: kiln's smooth corner normals (30 degrees) vs OpenMesh's
// update_normals (face and vertex normals); both on connectivity already built
// and writing into output storage kept from the previous call.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/mesh.h"
#include "baker/mesh/normals.h"

namespace {

using kiln::Mesh;
using OMesh = OpenMesh::PolyMesh_ArrayKernelT<>;

constexpr int kGrid = 1000;

const Mesh& grid_mesh() {
  static const Mesh mesh = [] {
    Mesh m;
    const int n = kGrid;
    m.positions.reserve(size_t(n + 1) * size_t(n + 1));
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
        m.positions.push_back(glm::vec3(
            float(i), float(j), 3.0f * std::sin(float(i) * 0.05f) * std::cos(float(j) * 0.07f)));
    m.corner_vertex.reserve(size_t(n) * size_t(n) * 4);
    m.face_begin.reserve(size_t(n) * size_t(n) + 1);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const uint32_t a = uint32_t(j * (n + 1) + i);
        for (uint32_t v : {a, a + 1, a + uint32_t(n) + 2, a + uint32_t(n) + 1})
          m.corner_vertex.push_back(v);
        m.face_begin.push_back(uint32_t(m.corner_vertex.size()));
      }
    m.face_material.assign(m.face_count(), 0);
    return m;
  }();
  return mesh;
}

// Adds the positions and faces of `m` to an empty OpenMesh PolyMesh.
void fill_openmesh(const Mesh& m, OMesh* om) {
  std::vector<OMesh::VertexHandle> vh(m.vertex_count());
  for (size_t v = 0; v < m.vertex_count(); ++v) {
    const glm::vec3 p = m.positions[v];
    vh[v] = om->add_vertex(OMesh::Point(p.x, p.y, p.z));
  }
  std::vector<OMesh::VertexHandle> face;
  for (size_t f = 0; f < m.face_count(); ++f) {
    face.clear();
    for (uint32_t c = m.face_begin[f]; c < m.face_begin[f + 1]; ++c)
      face.push_back(vh[m.corner_vertex[c]]);
    om->add_face(face);
  }
}

// OpenMesh's PolyMesh of the same positions and faces.
std::unique_ptr<OMesh> build_openmesh(const Mesh& m) {
  auto om = std::make_unique<OMesh>();
  om->reserve(m.vertex_count(), m.corner_count() / 2 + m.vertex_count(), m.face_count());
  fill_openmesh(m, om.get());
  return om;
}

// Best of `runs` timed calls of f, after one untimed warm-up call.
template <class F>
double best_seconds(int runs, F&& f) {
  f();
  double best = 1e30;
  for (int i = 0; i < runs; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best,
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

double openmesh_build_seconds() {
  static const double s = best_seconds(3, [] {
    auto om = build_openmesh(grid_mesh());
    benchmark::DoNotOptimize(om.get());
  });
  return s;
}

double openmesh_rebuild_seconds() {
  static const double s = [] {
    auto om = build_openmesh(grid_mesh());
    return best_seconds(3, [&] {
      om->clean_keep_reservation();
      fill_openmesh(grid_mesh(), om.get());
      benchmark::ClobberMemory();
    });
  }();
  return s;
}

double openmesh_normals_seconds() {
  static const double s = [] {
    auto om = build_openmesh(grid_mesh());
    om->request_face_normals();
    om->request_vertex_normals();
    return best_seconds(3, [&] {
      om->update_normals();
      benchmark::ClobberMemory();
    });
  }();
  return s;
}

void set_ratio(benchmark::State& state, double baseline_seconds) {
  state.counters["x_openmesh"] = benchmark::Counter(baseline_seconds * double(state.iterations()),
                                                    benchmark::Counter::kIsRate);
}

void BM_MeshAdjacency_Kiln(benchmark::State& state) {
  const Mesh& m = grid_mesh();
  const double baseline = openmesh_build_seconds();
  benchmark::DoNotOptimize(kiln::build_adjacency(m).opposite.data());  // warm-up
  for (auto _ : state) {
    kiln::Adjacency adj = kiln::build_adjacency(m);
    benchmark::DoNotOptimize(adj.opposite.data());
    state.PauseTiming();
    adj = {};
    state.ResumeTiming();
  }
  set_ratio(state, baseline);
}
BENCHMARK(BM_MeshAdjacency_Kiln)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MeshAdjacency_OpenMesh(benchmark::State& state) {
  const Mesh& m = grid_mesh();
  benchmark::DoNotOptimize(build_openmesh(m).get());  // warm-up
  for (auto _ : state) {
    auto om = build_openmesh(m);
    benchmark::DoNotOptimize(om.get());
    state.PauseTiming();
    om.reset();
    state.ResumeTiming();
  }
}
BENCHMARK(BM_MeshAdjacency_OpenMesh)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MeshAdjacencyReuse_Kiln(benchmark::State& state) {
  const Mesh& m = grid_mesh();
  const double baseline = openmesh_rebuild_seconds();
  kiln::Adjacency adj = kiln::build_adjacency(m);
  for (auto _ : state) {
    kiln::build_adjacency(m, adj);
    benchmark::DoNotOptimize(adj.opposite.data());
  }
  set_ratio(state, baseline);
}
BENCHMARK(BM_MeshAdjacencyReuse_Kiln)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MeshAdjacencyReuse_OpenMesh(benchmark::State& state) {
  auto om = build_openmesh(grid_mesh());
  for (auto _ : state) {
    om->clean_keep_reservation();
    fill_openmesh(grid_mesh(), om.get());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_MeshAdjacencyReuse_OpenMesh)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MeshNormals_Kiln(benchmark::State& state) {
  const Mesh& m = grid_mesh();
  const kiln::Adjacency adj = kiln::build_adjacency(m);
  const double baseline = openmesh_normals_seconds();
  // Into a kept buffer, as OpenMesh writes into its requested properties.
  std::vector<glm::vec3> n = kiln::smooth_corner_normals(m, adj, kiln::NormalOptions{});
  for (auto _ : state) {
    kiln::smooth_corner_normals(m, adj, kiln::NormalOptions{}, n);
    benchmark::DoNotOptimize(n.data());
  }
  set_ratio(state, baseline);
}
BENCHMARK(BM_MeshNormals_Kiln)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MeshNormals_OpenMesh(benchmark::State& state) {
  auto om = build_openmesh(grid_mesh());
  om->request_face_normals();
  om->request_vertex_normals();
  for (auto _ : state) {
    om->update_normals();
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_MeshNormals_OpenMesh)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
