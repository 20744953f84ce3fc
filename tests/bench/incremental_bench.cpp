// Incremental bakes of every sample project under assets/, as ratios against
// the cold bake measured in the same run:
//
//   build/tests/kiln_bench --benchmark_filter=Incremental
//
// BM_Incremental_Noop: a re-bake with nothing changed (warm cache, outputs
// in place); counter `x_cold` = its time / the cold bake's (target <= 0.02).
// BM_Incremental_OneParameter: after changing the seed of one generator
// (the first op with a `seed` and no inputs) in each sample; counter
// `x_bound` = its time / (the cold bake's time of the ops that rerun + the
// time this bake spent encoding the pack chunks that changed + 5% of the
// whole cold bake) (target <= 1). The changed chunks (textures and
// GeoBuffers downstream of the change, at zstd level 19) are the change's
// dependents as much as the ops are; counter `encode_ms` shows their share.
// BM_Incremental_Threads: cold bakes without a cache on 2 threads against 1;
// counter `x_one_thread` = one thread's time / two threads' (target >= 1.7
// on a machine with 2 free cores).
// Times are bake_project's wall time (process start-up not included), best
// of the runs of each side.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>

#include "baker/bake/bake.h"
#include "baker/cache/local_cache.h"
#include "baker/cache/result_store.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;

// The sample projects, copied with their includes and imported files into a
// scratch directory so that one of their parameters can be changed.
struct Samples {
  kiln::test::TempDir dir;
  std::vector<fs::path> projects;
  Samples() {
    fs::copy(fs::path(KILN_SOURCE_DIR) / "assets", dir.path() / "assets",
             fs::copy_options::recursive);
    for (const auto& e : fs::recursive_directory_iterator(dir.path() / "assets"))
      if (e.path().string().ends_with(".kiln.json") && e.path().parent_path().filename() != "lib")
        projects.push_back(e.path());
    std::sort(projects.begin(), projects.end());
  }
};

Samples& samples() {
  static Samples s;
  return s;
}

double now_ms() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Bakes every sample into `out`, with the cache in `cache` (none when
// empty), on `threads`; returns the wall time and fills per-op times.
double bake_all(const fs::path& out, const fs::path& cache, int threads,
                std::map<std::string, double>* op_ms = nullptr,
                std::vector<std::string>* ran = nullptr, double* encode_ms = nullptr) {
  std::unique_ptr<kiln::LocalCache> store;
  std::unique_ptr<kiln::StoredResults> results;
  if (!cache.empty()) {
    store = std::make_unique<kiln::LocalCache>(cache);
    results = std::make_unique<kiln::StoredResults>(*store);
  }
  const double t0 = now_ms();
  for (const fs::path& p : samples().projects) {
    kiln::BakeOptions o;
    o.out_dir = out / p.stem();
    o.load.root = samples().dir.path() / "assets";  // the samples share assets/lib
    o.threads = threads;
    o.cache = results.get();
    o.store = store.get();
    kiln::Diagnostics d;
    const kiln::BakeReport r = kiln::bake_project(p, o, d);
    if (!r.ok) throw std::runtime_error("bake of " + p.string() + " failed");
    if (encode_ms) *encode_ms += r.pack_build.encode_ms;
    for (const kiln::OpReport& op : r.ops) {
      const std::string key = p.string() + "#" + op.id;
      if (op_ms) (*op_ms)[key] = op.ms;
      if (ran && !op.cached) ran->push_back(key);
    }
  }
  return now_ms() - t0;
}

// Sets the seed of the first generator with one, in every sample; `delta`
// makes each call a new value.
void change_one_seed(int delta) {
  for (const fs::path& p : samples().projects) {
    nlohmann::json doc = nlohmann::json::parse(std::ifstream(p));
    for (nlohmann::json& op : doc["ops"]) {
      auto params = op.find("params");
      if (op.contains("in") || params == op.end() || !params->contains("seed")) continue;
      (*params)["seed"] = (*params)["seed"].get<int>() + delta;
      break;
    }
    std::ofstream(p) << doc.dump(2);
  }
}

void BM_Incremental_Noop(benchmark::State& state) {
  kiln::test::TempDir run;
  double cold = 1e300, warm = 1e300;
  for (auto _ : state) {
    fs::remove_all(run.path());
    cold = std::min(cold, bake_all(run.path() / "out", run.path() / "cache", 0));
    warm = std::min(warm, bake_all(run.path() / "out", run.path() / "cache", 0));
  }
  state.counters["cold_ms"] = cold;
  state.counters["noop_ms"] = warm;
  state.counters["x_cold"] = warm / cold;
}
BENCHMARK(BM_Incremental_Noop)->Iterations(3)->Unit(benchmark::kMillisecond);

void BM_Incremental_OneParameter(benchmark::State& state) {
  kiln::test::TempDir run;
  double worst = 0.0, changed_ms = 0.0, changed_encode_ms = 0.0;
  int delta = 1;
  for (auto _ : state) {
    fs::remove_all(run.path());
    std::map<std::string, double> op_ms;
    const double cold = bake_all(run.path() / "out", run.path() / "cache", 0, &op_ms);
    change_one_seed(delta);
    std::vector<std::string> ran;
    double encode = 0.0;
    const double changed =
        bake_all(run.path() / "out", run.path() / "cache", 0, nullptr, &ran, &encode);
    change_one_seed(-delta);
    double rerun = 0.0;
    for (const std::string& key : ran) rerun += op_ms[key];
    worst = std::max(worst, changed / (rerun + encode + 0.05 * cold));
    changed_ms = changed;
    changed_encode_ms = encode;
    ++delta;
  }
  state.counters["changed_ms"] = changed_ms;
  state.counters["encode_ms"] = changed_encode_ms;
  state.counters["x_bound"] = worst;
}
BENCHMARK(BM_Incremental_OneParameter)->Iterations(3)->Unit(benchmark::kMillisecond);

void BM_Incremental_Threads(benchmark::State& state) {
  kiln::test::TempDir run;
  double one = 1e300, two = 1e300;
  for (auto _ : state) {
    one = std::min(one, bake_all(run.path() / "one", {}, 1));
    two = std::min(two, bake_all(run.path() / "two", {}, 2));
  }
  state.counters["one_thread_ms"] = one;
  state.counters["two_threads_ms"] = two;
  state.counters["x_one_thread"] = one / two;
}
BENCHMARK(BM_Incremental_Threads)->Iterations(2)->Unit(benchmark::kMillisecond);

}  // namespace
