// Runs the part of a graph that some roots need: ops in dependency order,
// independent ops in parallel (TBB), each result freed once its last consumer
// has run, inputs handed over for in-place modification when the consumer is
// the only one left.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "baker/graph/graph.h"
#include "baker/graph/value.h"
#include "baker/ops/op_context.h"

namespace kiln {

struct OpRunStats {
  size_t node = 0;
  double ms = 0.0;             // wall time of the op's run function
  size_t output_bytes = 0;     // memory held by its result
  size_t live_bytes = 0;       // memory held by all live results when it finished
  std::vector<OpLogLine> log;  // what the op logged (OpContext::log), in call order
  bool cached = false;         // loaded from the result cache instead of run (ms: the load)
};

// A result as a cache keeps it: the value and what its op logged.
struct CachedResult {
  Value value;
  std::vector<OpLogLine> log;
};

// Where evaluate() looks for an op's result, by the op's content hash, before
// running it, and stores what it ran. Called from many threads at once.
class ResultCache {
 public:
  virtual ~ResultCache() = default;
  // The result stored under `op_hash`, or nothing (absent, unreadable or
  // corrupt: the cache warns about those itself).
  virtual std::optional<CachedResult> load(const Hash128& op_hash) = 0;
  // Stores a result; failures are the cache's to report, never the bake's.
  virtual void store(const Hash128& op_hash, const CachedResult& result) = 0;
};

struct EvalOptions {
  int threads = 0;  // 0: all cores
  // Called after each op, from the thread that ran it (serialised by the
  // evaluator, so it may print). `done` counts finished ops of `total`.
  std::function<void(const OpRunStats&, size_t done, size_t total)> on_op_done;
  // Called before each op starts (serialised), with the counts so far.
  std::function<void(size_t node, size_t done, size_t total)> on_op_start;
  // Called once per root as soon as its value is final, as a task of its
  // own beside the ops (not serialised; on the evaluation's threads), so that
  // work needing only some roots starts while other ops still run; evaluate()
  // returns once these calls have too. Not called for roots that end after
  // the evaluation failed or was cancelled. It must not throw.
  std::function<void(size_t node, const Value& value)> on_root_ready;
  // Results are loaded from here when present (their inputs are then not
  // evaluated for their sake) and stored after each op runs. Null: none.
  ResultCache* cache = nullptr;
  // Once this reads true, no op starts, running ops whose cores check it
  // (baker/graph/cancel.h) stop early, and results of ops that end from then
  // on are discarded: neither stored nor used. Null: never.
  const std::atomic<bool>* cancel = nullptr;
  // Bytes the live results may hold at once (--max-memory); 0: no budget.
  // An op starts only when the live results, the estimates of the running
  // ops and its own estimate (OpSpec::estimate) fit, or when nothing else
  // runs; an op that cannot fit even alone fails, and so does one whose
  // result takes the live results over the budget. Results never depend on
  // it; whether a tight budget suffices may depend on the order ops ran in.
  uint64_t max_memory = 0;
};

struct EvalError {
  size_t node = 0;
  std::string param;  // offending parameter, or empty
  std::string message;
};

struct EvalResult {
  std::vector<Value> roots;       // one per requested root, empty on error
  std::vector<OpRunStats> stats;  // ops that ran, in node order
  std::vector<EvalError> errors;  // in node order
  size_t peak_bytes = 0;          // most result memory live at once (<= a met max_memory)
  size_t ops_needed = 0;
  // The cancel flag stopped the evaluation: roots is empty, and errors holds
  // only failures of ops that ended before it was seen.
  bool cancelled = false;
};

// Evaluates the nodes `roots` need and returns the roots' values in order.
// A root listed twice gets the same value twice. Errors stop scheduling new
// ops; ops already running finish. Once EvalOptions::cancel is set no op
// starts, the running ones that check it stop, and no result of an op that
// ends from then on is kept. Data derived from a result (OpContext::derived)
// is dropped once the result's consumers have all run, before the ops they
// start begin; a root's lives until the evaluation ends.
EvalResult evaluate(const Graph& graph, const std::vector<size_t>& roots, const EvalOptions& opts);

}  // namespace kiln
