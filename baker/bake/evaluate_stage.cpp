// The evaluate stage: the graph's ops run, and each export is built (the
// exports stage) as soon as the ops it needs have finished, beside the ops
// still running.
#include <unistd.h>

#include <atomic>
#include <map>
#include <memory>
#include <set>

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include "baker/bake/bake_run.h"
#include "baker/bake/export_stage.h"
#include "baker/cache/cache_store.h"
#include "baker/cache/op_manifest.h"

namespace kiln {

namespace {

// Limits::max_memory as the evaluator takes it: 0 means half of physical
// memory (no budget when the system cannot say how much there is).
uint64_t memory_budget(uint64_t max_memory) {
  if (max_memory) return max_memory;
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return 0;
  return uint64_t(pages) * uint64_t(page) / 2;
}

// Starts each wanted export once every root it reads (its mesh or texture and
// its materials) is ready. Each export writes only its own output, so the
// outputs do not depend on the order or the thread count.
class ExportStarter {
 public:
  explicit ExportStarter(BakeRun& run) : run_(run) {
    run.root_values.resize(run.graph.nodes.size());
    const std::vector<ResolvedExport>& exports = run.graph.exports;
    waiting_ = std::make_unique<std::atomic<int>[]>(exports.size());
    for (size_t i = 0; i < exports.size(); ++i) {
      if (!run.wanted[i]) continue;
      std::set<size_t> roots{exports[i].node};
      roots.insert(exports[i].materials.begin(), exports[i].materials.end());
      waiting_[i] = int(roots.size());
      for (size_t r : roots) exports_of_[r].push_back(i);
    }
  }

  // The evaluator's on_root_ready.
  void root_ready(size_t node, const Value& value) {
    run_.root_values[node] = value;  // before the counts, which publish it
    std::vector<size_t> ready;
    for (size_t i : exports_of_.at(node))
      if (waiting_[i].fetch_sub(1, std::memory_order_acq_rel) == 1) ready.push_back(i);
    // Side by side: one material finishing last may complete many exports.
    tbb::parallel_for(size_t(0), ready.size(), size_t(1), [&](size_t k) {
      const double begin = run_.now_ms();
      build_export(run_, ready[k]);
      run_.time_stage("exports", begin, run_.now_ms());
    });
  }

 private:
  BakeRun& run_;
  std::map<size_t, std::vector<size_t>> exports_of_;  // root -> the exports reading it
  std::unique_ptr<std::atomic<int>[]> waiting_;       // per export: roots not yet ready
};

// The op's pointer, or its parameter's when the report is about one.
std::string pointer_of_op(const GraphNode& n, const std::string& param) {
  return param.empty() ? n.pointer : json_pointer_append(n.pointer + "/params", param);
}

// The evaluation's ops into the report, their notes and errors into the
// diagnostics, and each op that ran its manifest for `kiln explain`.
bool report_ops(BakeRun& run, EvalResult& result) {
  const Graph& graph = run.graph;
  // Ops that succeeded keep their notes even when another op failed.
  for (OpRunStats& st : result.stats) {
    const GraphNode& n = graph.nodes[st.node];
    for (const OpLogLine& line : st.log)
      run.diags.warning(*run.project.docs[n.doc], pointer_of_op(n, line.param), n.id,
                        fmt::format("{}: {}", n.spec->name, line.message));
    run.report.ops.push_back({n.id, n.spec->name, n.hash.hex(), st.ms, st.output_bytes,
                              st.live_bytes, std::move(st.log), st.cached});
  }
  run.report.peak_bytes = result.peak_bytes;
  if (run.opts.store)
    for (const OpRunStats& st : result.stats)
      if (!st.cached) {
        const std::string text = op_manifest(graph, st.node).dump();
        run.opts.store->put(
            "manifest", op_manifest_key(run.path, graph.nodes[st.node].id),
            std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()));
      }
  for (const EvalError& e : result.errors) {
    const GraphNode& n = graph.nodes[e.node];
    run.diags.error(*run.project.docs[n.doc], pointer_of_op(n, e.param), n.id,
                    fmt::format("{} failed: {}", n.spec->name, e.message));
  }
  return result.errors.empty();
}

// Progress events for the front end, and the evaluate stage's span: from the
// first op's start to the last op's end.
void watch_ops(BakeRun& run, EvalOptions& eo, std::atomic<double>& first,
               std::atomic<double>& last) {
  const Graph& graph = run.graph;
  const BakeOptions& opts = run.opts;
  eo.on_op_start = [&run, &graph, &opts, &first](size_t n, size_t done, size_t total) {
    if (first.load() < 0) first = run.now_ms();  // serialised by the evaluator
    if (!opts.on_progress) return;
    BakeProgress p;
    p.done = done;
    p.total = total;
    p.op_id = graph.nodes[n].id;
    p.op_name = graph.nodes[n].spec->name;
    opts.on_progress(p);
  };
  eo.on_op_done = [&run, &graph, &opts, &last](const OpRunStats& st, size_t done, size_t total) {
    last = run.now_ms();
    if (!opts.on_progress) return;
    opts.on_progress(
        {done, total, graph.nodes[st.node].id, graph.nodes[st.node].spec->name, st.ms, true});
  };
}

}  // namespace

bool evaluate_and_build_exports(BakeRun& run) {
  ExportStarter starter(run);
  EvalOptions eo;
  eo.threads = run.report.threads;
  eo.cache = run.opts.cache;
  eo.cancel = run.opts.cancel;
  eo.max_memory = memory_budget(run.graph.limits.max_memory);
  std::atomic<double> first{-1.0}, last{-1.0};
  watch_ops(run, eo, first, last);
  eo.on_root_ready = [&](size_t node, const Value& value) { starter.root_ready(node, value); };
  const double begin = run.now_ms();
  EvalResult result = evaluate(run.graph, bake_roots(run.graph, &run.wanted), eo);
  run.time_stage("evaluate", first.load() < 0 ? begin : first.load(),
                 last.load() < 0 ? begin : last.load());
  if (run.stop_requested()) return false;  // result.cancelled follows the same flag
  if (!report_ops(run, result)) return false;
  return check_built_exports(run);
}

}  // namespace kiln
