#include "baker/graph/evaluator.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <stdexcept>

#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include "baker/graph/cancel.h"
#include "baker/graph/derived_cache.h"
#include "baker/ops/op_context.h"

namespace kiln {

namespace {

struct Slot {
  std::mutex mutex;
  Value value;
  size_t bytes = 0;
  int uses_left = 0;  // consumer links (and root references) not yet taken
  // Consumer links whose op has not finished: the derived data lives until
  // then, since the last consumer asks for it after taking its input.
  std::atomic<int> running_consumers{0};
  bool root = false;  // keeps its derived data until the evaluation ends
  DerivedCache derived;
};

class Run {
 public:
  Run(const Graph& g, const std::vector<size_t>& roots, const EvalOptions& o)
      : g_(g), roots_(roots), opts_(o), slots_(g.nodes.size()) {}

  EvalResult go() {
    plan();
    if (cancelled()) return finish();
    int threads = opts_.threads > 0 ? opts_.threads : tbb::this_task_arena::max_concurrency();
    tbb::task_arena arena(threads);
    arena.execute([&] {
      // The sources are decided from the graph, not from the live counters:
      // a task started here may already have made a consumer ready, and
      // that consumer is started by its producer, not a second time here.
      for (size_t n = 0; n < g_.nodes.size(); ++n)
        if (needed_[n] && (g_.nodes[n].inputs.empty() || loaded_[n]))
          tasks_.run([this, n] { run_node(n); });
      tasks_.wait();
    });
    return finish();
  }

 private:
  const Graph& g_;
  const std::vector<size_t>& roots_;
  const EvalOptions& opts_;
  std::vector<Slot> slots_;
  std::vector<char> needed_;
  std::vector<std::optional<CachedResult>> loaded_;  // found in the cache by plan()
  std::vector<double> load_ms_;
  std::vector<std::atomic<int>> pending_;       // inputs not yet produced
  std::vector<std::vector<size_t>> consumers_;  // one entry per link
  tbb::task_group tasks_;
  std::atomic<bool> failed_{false};
  std::mutex report_mutex_;
  std::vector<OpRunStats> stats_;
  std::vector<EvalError> errors_;
  size_t live_bytes_ = 0;  // guarded by report_mutex_
  size_t peak_bytes_ = 0;
  size_t done_ = 0;
  size_t total_ = 0;

  void plan() {
    size_t n_nodes = g_.nodes.size();
    needed_.assign(n_nodes, 0);
    loaded_.assign(n_nodes, std::nullopt);
    load_ms_.assign(n_nodes, 0.0);
    for (size_t r : roots_) needed_[r] = 1;
    // Nodes are in topological order, so one backward sweep finds all inputs:
    // every consumer of a node has been visited, and so has decided whether it
    // needs the node, before the node itself. A node found in the cache needs
    // nothing.
    for (size_t n = n_nodes; n-- > 0;) {
      if (cancelled()) return;
      if (!needed_[n]) continue;
      if (opts_.cache) {
        auto t0 = std::chrono::steady_clock::now();
        loaded_[n] = opts_.cache->load(g_.nodes[n].hash);
        if (loaded_[n] && value_type(loaded_[n]->value) != g_.nodes[n].spec->output)
          loaded_[n].reset();
        load_ms_[n] =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count();
        if (loaded_[n]) continue;
      }
      for (size_t in : g_.nodes[n].inputs) needed_[in] = 1;
    }
    pending_ = std::vector<std::atomic<int>>(n_nodes);
    consumers_.assign(n_nodes, {});
    for (size_t n = 0; n < n_nodes; ++n) {
      if (!needed_[n]) continue;
      ++total_;
      if (loaded_[n]) continue;
      pending_[n] = int(g_.nodes[n].inputs.size());
      for (size_t in : g_.nodes[n].inputs) {
        consumers_[in].push_back(n);
        ++slots_[in].uses_left;
        ++slots_[in].running_consumers;
      }
    }
    for (size_t r : roots_) {
      ++slots_[r].uses_left;
      slots_[r].root = true;
    }
  }

  // Hands one use of a producer's result to a consumer: the last use takes
  // the evaluator's reference away, so the consumer then owns it alone.
  // Returns the bytes the consumer frees when it is done (0 unless last).
  size_t acquire(size_t producer, std::vector<Value>& into) {
    Slot& s = slots_[producer];
    std::lock_guard lock(s.mutex);
    into.push_back(s.value);
    if (--s.uses_left > 0) return 0;
    s.value = Value{};
    return s.bytes;
  }

  class Inputs : public InputSource {
   public:
    Inputs(const Graph& g, std::vector<Slot>& slots, size_t node, std::vector<Value> values)
        : g_(g), slots_(slots), node_(node), values_(std::move(values)) {}
    size_t count() const override { return values_.size(); }
    const Value& peek(size_t i) const override { return values_.at(i); }
    Value take(size_t i) override {
      Value& v = values_.at(i);
      // use_count 1: no other consumer, root or sibling input holds it. The
      // fence orders our writes after the reads of consumers that let go.
      bool sole = std::visit([](const auto& p) { return p.use_count() == 1; }, v);
      if (!sole) return clone_value(v);
      std::atomic_thread_fence(std::memory_order_acquire);
      return std::move(v);
    }
    Hash128 hash(size_t i) const override { return g_.nodes[g_.nodes[node_].inputs.at(i)].hash; }
    const std::string& name(size_t i) const override { return g_.nodes[node_].input_names.at(i); }
    std::shared_ptr<const void> derived(
        size_t i, std::string_view key, const std::type_info& type,
        const std::function<std::shared_ptr<const void>()>& make) override {
      return slots_[g_.nodes[node_].inputs.at(i)].derived.get(key, type, make);
    }

   private:
    const Graph& g_;
    std::vector<Slot>& slots_;
    size_t node_;
    std::vector<Value> values_;
  };

  bool cancelled() const { return opts_.cancel && opts_.cancel->load(); }

  void run_node(size_t n) {
    if (failed_ || cancelled()) return;
    const GraphNode& node = g_.nodes[n];
    if (opts_.on_op_start) {
      std::lock_guard lock(report_mutex_);
      opts_.on_op_start(n, done_, total_);
    }
    Value out;
    std::vector<OpLogLine> log;
    double ms = 0.0;
    size_t freed_bytes = 0;  // inputs whose last use this is, gone after the run
    const bool cached = loaded_[n].has_value();
    if (cached) {
      out = std::move(loaded_[n]->value);
      log = std::move(loaded_[n]->log);
      loaded_[n].reset();
      ms = load_ms_[n];
    } else {
      std::vector<Value> in;
      in.reserve(node.inputs.size());
      for (size_t p : node.inputs) freed_bytes += acquire(p, in);

      auto t0 = std::chrono::steady_clock::now();
      std::optional<EvalError> error;
      try {
        // Long cores check it in their loops (baker/graph/cancel.h).
        ScopedCancelFlag current_cancel(opts_.cancel);
        Inputs inputs(g_, slots_, n, std::move(in));
        OpContext ctx(node.params, inputs, node.dir, node.id, g_.scope, g_.limits, node.files);
        out = node.spec->run(ctx);
        bool present = std::visit([](const auto& p) { return p != nullptr; }, out);
        if (!present || value_type(out) != node.spec->output)
          error =
              EvalError{n, "", "the op produced no result of its declared type (internal error)"};
        else
          log = ctx.take_log();
      } catch (const OpCancelled&) {
        // The flag is set: the check below drops the op.
      } catch (const OpError& e) {
        error = EvalError{n, e.param(), e.what()};
      } catch (const std::bad_alloc&) {
        error = EvalError{n, "", "out of memory"};
      } catch (const std::exception& e) {
        error = EvalError{n, "", e.what()};
      }
      ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      // Before the consumers are started, so that they see the memory gone.
      for (size_t p : node.inputs)
        if (--slots_[p].running_consumers == 0 && !slots_[p].root) slots_[p].derived.clear();
      // An op that ends once the flag is set may have been stopped by it:
      // neither what it made nor its error can be trusted.
      if (cancelled()) return;
      if (error) {
        fail(std::move(*error));
        return;
      }
      // Stored before any consumer can take the value and change it in place.
      if (opts_.cache) opts_.cache->store(node.hash, CachedResult{out, log});
    }

    size_t bytes = value_bytes(out);
    {
      Slot& s = slots_[n];
      std::lock_guard lock(s.mutex);
      s.value = std::move(out);
      s.bytes = bytes;
    }
    {
      std::lock_guard lock(report_mutex_);
      // Counted before the inputs are released: an op that worked in place
      // is charged twice for a moment, so the peak errs on the high side.
      live_bytes_ += bytes;
      peak_bytes_ = std::max(peak_bytes_, live_bytes_);
      live_bytes_ -= freed_bytes;
      stats_.push_back({n, ms, bytes, live_bytes_, std::move(log), cached});
      ++done_;
      if (opts_.on_op_done) opts_.on_op_done(stats_.back(), done_, total_);
    }
    for (size_t c : consumers_[n])
      if (--pending_[c] == 0) tasks_.run([this, c] { run_node(c); });
  }

  void fail(EvalError error) {
    failed_ = true;
    std::lock_guard lock(report_mutex_);
    errors_.push_back(std::move(error));
  }

  EvalResult finish() {
    EvalResult r;
    r.ops_needed = total_;
    r.peak_bytes = peak_bytes_;
    std::sort(stats_.begin(), stats_.end(), [](auto& a, auto& b) { return a.node < b.node; });
    std::sort(errors_.begin(), errors_.end(), [](auto& a, auto& b) { return a.node < b.node; });
    r.stats = std::move(stats_);
    r.errors = std::move(errors_);
    r.cancelled = cancelled();
    if (r.errors.empty() && !r.cancelled)
      for (size_t root : roots_) r.roots.push_back(slots_[root].value);
    return r;
  }
};

}  // namespace

EvalResult evaluate(const Graph& graph, const std::vector<size_t>& roots, const EvalOptions& opts) {
  for (size_t r : roots)
    if (r >= graph.nodes.size()) throw std::out_of_range("evaluate: root node out of range");
  return Run(graph, roots, opts).go();
}

}  // namespace kiln
