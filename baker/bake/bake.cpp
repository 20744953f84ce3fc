#include "baker/bake/bake.h"

#include <optional>
#include <set>

#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/task_arena.h>

#include "baker/bake/bake_run.h"
#include "baker/ops/registry.h"

namespace kiln {

namespace fs = std::filesystem;

BakeRun::BakeRun(const fs::path& p, const BakeOptions& o, Diagnostics& d)
    : path(p),
      opts(o),
      diags(d),
      pngs(o.store),
      stored_chunks(o.store ? std::optional<StoredChunkEncodings>(std::in_place, *o.store)
                            : std::nullopt),
      chunk_encodings(stored_chunks ? &*stored_chunks : nullptr),
      t0_(std::chrono::steady_clock::now()) {
  report.file = p;
}

void BakeRun::add_early_encode_ms(double ms) {
  std::lock_guard lock(stages_mutex_);
  early_encode_ms += ms;
}

double BakeRun::now_ms() const {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0_).count();
}

void BakeRun::time_stage(const std::string& name, double begin, double end) {
  std::lock_guard lock(stages_mutex_);
  auto [it, added] = report.stages.try_emplace(name, StageSpan{begin, end});
  if (!added) {
    it->second.begin = std::min(it->second.begin, begin);
    it->second.end = std::max(it->second.end, end);
  }
}

bool BakeRun::stop_requested() {
  return report.cancelled = opts.cancel && opts.cancel->load();
}

std::string BakeRun::pointer_of(size_t owner) const {
  return owner < graph.exports.size() ? graph.exports[owner].decl.pointer : std::string("/name");
}

bool check_project(const fs::path& path, const LoadOptions& load, Diagnostics& diags,
                   Graph* graph) {
  Project project = load_project(path, diags, load);
  if (diags.has_errors()) return false;
  Graph g = build_graph(project, Registry::global(), diags);
  if (diags.has_errors()) return false;
  for (const ResolvedExport& x : g.exports) {
    ExportOptions unused;
    if (!x.decl.mesh.empty()) read_export_options(x.decl, *project.docs[x.decl.doc], diags, unused);
  }
  if (diags.has_errors()) return false;
  if (graph) *graph = std::move(g);
  return true;
}

std::vector<size_t> bake_roots(const Graph& graph, const std::vector<bool>* wanted) {
  std::vector<size_t> roots;
  std::set<size_t> seen;
  auto want = [&](size_t node) {
    if (seen.insert(node).second) roots.push_back(node);
  };
  for (size_t i = 0; i < graph.exports.size(); ++i) {
    if (wanted && !(*wanted)[i]) continue;
    want(graph.exports[i].node);
    for (size_t m : graph.exports[i].materials) want(m);
  }
  return roots;
}

namespace {

// -j N means N threads. TBB caps every arena at the core count unless the
// process allows more, which would make -j 4 on a two-core machine two
// threads, and a check that outputs do not depend on the thread count
// compare less than it says.
std::optional<tbb::global_control> allow_threads(int threads) {
  std::optional<tbb::global_control> allow;
  if (threads > tbb::info::default_concurrency())
    allow.emplace(tbb::global_control::max_allowed_parallelism, size_t(threads));
  return allow;
}

// The stages in order; true when the bake got to its end. A shard writes
// nothing: its pack chunks go to the cache, the pack is the whole bake's.
bool run_stages(BakeRun& run) {
  if (!load_and_check(run)) return false;
  if (!replay_cached_outputs(run))
    if (!evaluate_and_build_exports(run) || !encode_outputs(run)) return false;
  return run.sharded || write_outputs(run);
}

}  // namespace

BakeReport bake_project(const fs::path& path, const BakeOptions& opts, Diagnostics& diags) {
  BakeRun run(path, opts, diags);
  const std::optional<tbb::global_control> allow = allow_threads(opts.threads);
  run.report.threads = opts.threads > 0 ? opts.threads : tbb::this_task_arena::max_concurrency();
  run.report.ok = run_stages(run);
  run.report.preview_meshes_encoded = run.preview_meshes_encoded;
  run.report.ms = run.now_ms();
  return std::move(run.report);
}

}  // namespace kiln
