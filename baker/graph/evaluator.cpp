#include "baker/graph/evaluator.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <iterator>
#include <mutex>
#include <set>
#include <stdexcept>

#include <fmt/format.h>

#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include "baker/graph/cancel.h"
#include "baker/graph/derived_cache.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"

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
      // that consumer is made ready by its producer, not a second time here.
      {
        std::lock_guard lock(report_mutex_);
        for (size_t n = 0; n < g_.nodes.size(); ++n)
          if (needed_[n] && (g_.nodes[n].inputs.empty() || loaded_[n])) ready_.insert(n);
        start_ready();
      }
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
  size_t live_bytes_ = 0;  // guarded by report_mutex_, as is what follows
  size_t peak_bytes_ = 0;
  // Ops whose inputs are all there, not yet started: the lowest node first,
  // so that a tight budget admits them in an order independent of timing.
  std::set<size_t> ready_;
  size_t running_ = 0;
  uint64_t reserved_ = 0;           // estimates of the running ops
  std::vector<uint64_t> estimate_;  // of each started op, set when it starts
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
    estimate_.assign(n_nodes, 0);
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

  // "1536.0 MiB"; below 1 MiB the bytes too, which a figure like 0.002 hides.
  static std::string mib(uint64_t bytes) {
    const double m = double(bytes) / double(uint64_t(1) << 20);
    if (bytes >= (uint64_t(1) << 20)) return fmt::format("{:.1f} MiB", m);
    return fmt::format("{:.3f} MiB ({} bytes)", m, bytes);
  }

  // What starting op n adds to the live results. Taken before it runs, so
  // from what is known then: a cached result's own size, else the op's
  // OpSpec::estimate of its parameters and inputs (default: the largest
  // input, as most ops transform one; see largest_input_estimate). An op
  // that works in place is charged for its input and its result at once,
  // which is also how run_node counts it when it ends.
  uint64_t estimate(size_t n) const {
    if (loaded_[n]) return value_bytes(loaded_[n]->value);
    const GraphNode& node = g_.nodes[n];
    std::vector<uint64_t> in;
    in.reserve(node.inputs.size());
    // The producers have ended and published bytes under report_mutex_.
    for (size_t p : node.inputs) in.push_back(slots_[p].bytes);
    if (node.spec->estimate) {
      try {
        return node.spec->estimate(node.params, in);
      } catch (const std::exception&) {
        // A broken estimate is the op's bug, not the bake's: fall back.
      }
    }
    return largest_input_estimate(node.params, in);
  }

  // Starts the ready ops the budget admits. With nothing running and none
  // admitted, the first cannot fit even alone: it fails, or the evaluation
  // would wait forever. Called with report_mutex_ held.
  void start_ready() {
    if (failed_ || cancelled()) {
      ready_.clear();
      return;
    }
    const uint64_t budget = opts_.max_memory;
    for (auto it = ready_.begin(); it != ready_.end();) {
      const size_t n = *it;
      const uint64_t est = budget ? estimate(n) : 0;
      if (budget && live_bytes_ + reserved_ + est > budget) {
        if (running_ == 0 && it == ready_.begin()) {
          std::string msg = "needs about ";
          msg += mib(est);
          msg += " for its result beside the ";
          msg += mib(live_bytes_);
          msg += " of results held, over the --max-memory budget of ";
          msg += mib(budget);
          // Another ready op may still fit and free some: fail only when none do.
          bool another_fits = false;
          for (auto j = std::next(it); j != ready_.end() && !another_fits; ++j)
            another_fits = live_bytes_ + estimate(*j) <= budget;
          if (!another_fits) {
            fail_locked(EvalError{n, "", std::move(msg)});
            ready_.clear();
            return;
          }
        }
        ++it;
        continue;
      }
      it = ready_.erase(it);
      ++running_;
      reserved_ += est;
      estimate_[n] = est;
      tasks_.run([this, n] {
        const bool ok = run_node(n);
        std::lock_guard lock(report_mutex_);
        --running_;
        reserved_ -= estimate_[n];
        if (ok)
          for (size_t c : consumers_[n])
            if (--pending_[c] == 0) ready_.insert(c);
        start_ready();
      });
    }
  }

  // Runs op n and publishes its result; false when it did not (failed,
  // cancelled), so that its consumers are not made ready.
  bool run_node(size_t n) {
    if (failed_ || cancelled()) return false;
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
      if (cancelled()) return false;
      if (error) {
        fail(std::move(*error));
        return false;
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
      // The estimate fell short: stop here rather than grow past the budget.
      if (opts_.max_memory && live_bytes_ > opts_.max_memory) {
        std::string msg = "its result of ";
        msg += mib(bytes);
        msg += " took the results held to ";
        msg += mib(live_bytes_);
        msg += ", over the --max-memory budget of ";
        msg += mib(opts_.max_memory);
        fail_locked(EvalError{n, "", std::move(msg)});
      }
      live_bytes_ -= freed_bytes;
      stats_.push_back({n, ms, bytes, live_bytes_, std::move(log), cached});
      ++done_;
      if (opts_.on_op_done) opts_.on_op_done(stats_.back(), done_, total_);
    }
    if (failed_ || cancelled()) return false;
    // Copied before its consumers start, so none has taken the value over.
    if (opts_.on_root_ready && slots_[n].root)
      tasks_.run([this, n, value = slots_[n].value] { opts_.on_root_ready(n, value); });
    return !failed_;
  }

  void fail(EvalError error) {
    std::lock_guard lock(report_mutex_);
    fail_locked(std::move(error));
  }
  void fail_locked(EvalError error) {
    failed_ = true;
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
