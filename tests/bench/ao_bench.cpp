// mesh.ao's core against a plain loop of rtcOccluded1 calls casting the same
// rays on all cores (tbb::parallel_for over vertices), on a bumpy 316 x 316
// quad grid (about 200k triangles) at 64 rays per vertex:
//
//   build/tests/kiln_bench --benchmark_filter=Ao
//
// Both sides build their Embree scene and vertex normals in the timed region.
// Counters: rays_per_s, and `x_plain_loop`: the plain loop's time (best of
// two, in this run) divided by the core's. Target >= 0.8. BM_Ao_Scalar is
// the core with one rtcOccluded1 per ray instead of a stream per vertex.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "baker/mesh/ambient_occlusion.h"
#include "baker/mesh/primitives.h"
#include "baker/mesh/ray_scene.h"

namespace {

using kiln::Mesh;

constexpr int kGrid = 316;
constexpr int kRays = 64;
constexpr float kDistance = 8.0f;

const Mesh& bumpy_grid() {
  static const Mesh mesh = [] {
    Mesh m = kiln::make_grid({float(kGrid), float(kGrid)}, {kGrid, kGrid});
    for (glm::vec3& p : m.positions)
      p.y = 3.0f * std::sin(p.x * 0.25f) * std::cos(p.z * 0.35f) + 0.5f * std::sin(p.x * 1.3f);
    return m;
  }();
  return mesh;
}

kiln::AoOptions options(bool streams) {
  kiln::AoOptions o;
  o.rays = kRays;
  o.distance = kDistance;
  o.ray_streams = streams;
  return o;
}

// The same rays as vertex_ambient_occlusion, one rtcOccluded1 call each.
std::vector<float> plain_loop(const Mesh& m, const kiln::AoOptions& o) {
  const kiln::RayScene scene({&m});
  const std::vector<glm::vec3> normals = kiln::ao_vertex_normals(m);
  std::vector<float> ao(m.vertex_count(), 1.0f);
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, m.vertex_count()), [&](const tbb::blocked_range<size_t>& r) {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        for (size_t v = r.begin(); v != r.end(); ++v) {
          const glm::vec3 n = normals[v];
          const glm::vec3 org = m.positions[v] + o.offset * n;
          uint32_t escaped = 0;
          for (uint32_t k = 0; k < uint32_t(o.rays); ++k) {
            const glm::vec3 d = kiln::ao_ray_direction(n, uint32_t(v), k, uint32_t(o.rays));
            RTCRay ray = kiln::occlusion_ray(org, d, 0.0f, o.distance, k);
            rtcOccluded1(scene.handle(), &ctx, &ray);
            escaped += ray.tfar >= 0.0f;
          }
          ao[v] = float(escaped) / float(o.rays);
        }
      });
  return ao;
}

double plain_loop_seconds() {
  static const double s = [] {
    benchmark::DoNotOptimize(plain_loop(bumpy_grid(), options(true)).data());  // warm-up
    double best = 1e30;
    for (int i = 0; i < 2; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(plain_loop(bumpy_grid(), options(true)).data());
      best = std::min(best,
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    return best;
  }();
  return s;
}

void set_counters(benchmark::State& state, double baseline_seconds) {
  const double rays = double(bumpy_grid().vertex_count()) * kRays * double(state.iterations());
  state.counters["rays_per_s"] = benchmark::Counter(rays, benchmark::Counter::kIsRate);
  state.counters["x_plain_loop"] = benchmark::Counter(baseline_seconds * double(state.iterations()),
                                                      benchmark::Counter::kIsRate);
}

void run_core(benchmark::State& state, bool streams) {
  const Mesh& m = bumpy_grid();
  const double baseline = plain_loop_seconds();
  benchmark::DoNotOptimize(kiln::vertex_ambient_occlusion(m, {}, options(streams)).data());
  for (auto _ : state)
    benchmark::DoNotOptimize(kiln::vertex_ambient_occlusion(m, {}, options(streams)).data());
  set_counters(state, baseline);
}

void BM_Ao_Streams(benchmark::State& state) {
  run_core(state, true);
}
BENCHMARK(BM_Ao_Streams)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

void BM_Ao_Scalar(benchmark::State& state) {
  run_core(state, false);
}
BENCHMARK(BM_Ao_Scalar)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

void BM_Ao_PlainLoop(benchmark::State& state) {
  const Mesh& m = bumpy_grid();
  const double baseline = plain_loop_seconds();
  for (auto _ : state) benchmark::DoNotOptimize(plain_loop(m, options(true)).data());
  set_counters(state, baseline);
}
BENCHMARK(BM_Ao_PlainLoop)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// The scene alone: the part of a bake that does not grow with the ray count.
void BM_Ao_SceneBuild(benchmark::State& state) {
  for (auto _ : state) {
    const kiln::RayScene scene({&bumpy_grid()});
    benchmark::DoNotOptimize(scene.handle());
  }
}
BENCHMARK(BM_Ao_SceneBuild)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace
