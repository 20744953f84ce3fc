// The evaluator's contract on real graphs built from project text: dependency
// order, running only what the roots need, in-place hand-over of inputs,
// freeing of intermediates, parallelism, determinism, errors, memory reports,
// op logs, data derived from inputs, and the node hashes the graph builder
// computes.
//
// The ops used here are registered by this file (names "test.*"); they record
// what they saw in a mutex-protected tracker that each test resets.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>

#include "baker/graph/cancel.h"
#include "baker/graph/derived_cache.h"
#include "baker/graph/evaluator.h"
#include "baker/graph/graph.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "formats/project/project_file.h"

namespace kiln {
namespace {

// ---------------------------------------------------------------------------
// What the test ops saw.

struct OpRecord {
  const Texture* result = nullptr;  // the object the op returned
  std::weak_ptr<Texture> alive;     // the same object, without keeping it alive
  // test.inplace only:
  const Texture* producer = nullptr;  // the input object the evaluator bound
  const Texture* taken = nullptr;     // what take_as handed over
  bool took_producer_object = false;  // taken == producer: modified in place
  uint16_t seen = 0;                  // first channel of the input before the change
};

struct Tracker {
  std::mutex mutex;
  std::map<std::string, OpRecord> ops;  // by op id
  std::vector<std::string> ran;         // op ids in the order they returned
  std::atomic<int> running{0};          // test.slow ops inside their run function
  std::atomic<int> max_running{0};
  std::atomic<bool> failed{false};  // a test.fail op has thrown
  // test.derived and test.observe:
  std::map<std::string, int> made;                                 // make calls, by key
  std::map<std::string, const void*> derived;                      // object each op got, by op id
  std::map<std::string, std::weak_ptr<const void>> derived_alive;  // by key, last made
  std::atomic<int> destroyed{0};                                   // derived objects destroyed
  std::atomic<int> arrived{0};                // test.derived ops that asked for "wait"
  int arrived_seen_by_make = 0;               // `arrived` when make stopped waiting
  std::map<std::string, int> destroyed_seen;  // `destroyed` when each test.observe ran
  // test.cancel and test.spin:
  std::atomic<bool> cancel{false};  // the evaluation's cancel flag
  std::atomic<int> iterations{0};   // loop iterations test.spin ran

  void reset() {
    std::lock_guard lock(mutex);
    ops.clear();
    ran.clear();
    running = 0;
    max_running = 0;
    failed = false;
    made.clear();
    derived.clear();
    derived_alive.clear();
    destroyed = 0;
    arrived = 0;
    arrived_seen_by_make = 0;
    destroyed_seen.clear();
    cancel = false;
    iterations = 0;
  }
};

Tracker& tracker() {
  static Tracker t;
  return t;
}

void record_result(const std::string& id, const std::shared_ptr<Texture>& tex, OpRecord rec = {}) {
  rec.result = tex.get();
  rec.alive = tex;
  std::lock_guard lock(tracker().mutex);
  tracker().ops[id] = rec;
  tracker().ran.push_back(id);
}

// ---------------------------------------------------------------------------
// Test ops.

// A texture op of this file's test registry.
OpSpec test_op(std::string name, std::string doc, std::vector<InputSpec> inputs,
               std::vector<ParamSpec> params, OpRun run) {
  OpSpec s;
  s.name = std::move(name);
  s.doc = std::move(doc);
  s.inputs = std::move(inputs);
  s.output = ValueType::texture;
  s.params = std::move(params);
  s.run = std::move(run);
  return s;
}

// Pixel k holds value + k in every channel (mod 65536).
Value run_source(OpContext& ctx) {
  const int side = ctx.param_int("side");
  auto tex = std::make_shared<Texture>(side, side);
  const int value = ctx.param_int("value");
  for (size_t i = 0; i < tex->rgba.size(); ++i) tex->rgba[i] = uint16_t(value + int(i / 4));
  record_result(ctx.op_id(), tex);
  return tex;
}

// Channel-wise sum of every input plus `bias`, mod 65536; reads inputs only.
Value run_add(OpContext& ctx) {
  const Texture& first = ctx.input_as<Texture>(0);
  auto out = std::make_shared<Texture>(first.width, first.height);
  const int bias = ctx.param_int("bias");
  for (uint16_t& v : out->rgba) v = uint16_t(bias);
  for (size_t i = 0; i < ctx.input_count(); ++i) {
    const Texture& t = ctx.input_as<Texture>(i);
    if (t.width != out->width || t.height != out->height)
      throw OpError("", "inputs differ in size");
    for (size_t k = 0; k < out->rgba.size(); ++k) out->rgba[k] = uint16_t(out->rgba[k] + t.rgba[k]);
  }
  record_result(ctx.op_id(), out);
  return out;
}

// Two optional named inputs, summed: only used to see input names in hashes.

// Takes its input for modification and adds `delta` to every channel.
Value run_inplace(OpContext& ctx) {
  OpRecord rec;
  rec.producer = &ctx.input_as<Texture>(0);
  rec.seen = rec.producer->rgba.at(0);
  std::shared_ptr<Texture> tex = ctx.take_as<Texture>(0);
  rec.taken = tex.get();
  rec.took_producer_object = rec.taken == rec.producer;
  const int delta = ctx.param_int("delta");
  for (uint16_t& v : tex->rgba) v = uint16_t(v + delta);
  record_result(ctx.op_id(), tex, rec);
  return tex;
}

Value run_fail(OpContext&) {
  tracker().failed = true;
  throw OpError("value", "boom");
}

// A source that stays in its run function until another test.slow op has
// been seen running at the same time, or `wait_ms` have passed.
Value run_slow(OpContext& ctx) {
  Tracker& t = tracker();
  const int now = ++t.running;
  int seen = t.max_running.load();
  while (now > seen && !t.max_running.compare_exchange_weak(seen, now)) {
  }
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(ctx.param_int("wait_ms"));
  while (t.max_running.load() < 2 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  auto tex = std::make_shared<Texture>(1, 1);
  for (uint16_t& v : tex->rgba) v = uint16_t(ctx.param_int("value"));
  --t.running;
  record_result(ctx.op_id(), tex);
  return tex;
}

// A 1x1 texture; logs two lines (the second about `value`), then fails when `fail`.
Value run_log(OpContext& ctx) {
  ctx.log("first note");
  ctx.log("second note", "value");
  if (ctx.param_bool("fail")) throw OpError("", "failed after logging");
  auto tex = std::make_shared<Texture>(1, 1);
  record_result(ctx.op_id(), tex);
  return tex;
}

// What test.derived shares: counts its destruction.
struct Probe {
  int sum = 0;
  ~Probe() { ++tracker().destroyed; }
};

// Asks for the object derived from its input under `key`; make counts its
// calls and runs TBB work. With key "wait", make first waits (up to 10 s)
// until `expect` test.derived ops have asked, so that they all wait on it.
Value run_derived(OpContext& ctx) {
  const std::string key = ctx.param_string("key");
  const int expect = ctx.param_int("expect");
  Tracker& t = tracker();
  if (key == "wait") ++t.arrived;
  std::shared_ptr<const Probe> probe = ctx.derived<Probe>(0, key, [&] {
    if (key == "wait") {
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (t.arrived.load() < expect && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    auto p = std::make_shared<Probe>();
    std::atomic<int> sum{0};
    tbb::parallel_for(0, 256, [&](int i) {
      std::this_thread::sleep_for(std::chrono::microseconds(50));
      sum += i;
    });
    p->sum = sum;
    std::lock_guard lock(t.mutex);
    if (key == "wait") t.arrived_seen_by_make = t.arrived.load();
    ++t.made[key];
    t.derived_alive[key] = p;
    return p;
  });
  {
    std::lock_guard lock(t.mutex);
    t.derived[ctx.op_id()] = probe.get();
  }
  if (probe->sum != 255 * 256 / 2) throw OpError("", "make's parallel work went wrong");
  auto tex = std::make_shared<Texture>(1, 1);
  record_result(ctx.op_id(), tex);
  return tex;
}

// Records how many derived objects had been destroyed when it ran.
Value run_observe(OpContext& ctx) {
  {
    std::lock_guard lock(tracker().mutex);
    tracker().destroyed_seen[ctx.op_id()] = tracker().destroyed.load();
  }
  auto tex = std::make_shared<Texture>(1, 1);
  record_result(ctx.op_id(), tex);
  return tex;
}

// Sets the cancel flag, then returns a 1x1 texture as if nothing happened.
Value run_cancel(OpContext& ctx) {
  tracker().cancel = true;
  auto tex = std::make_shared<Texture>(1, 1);
  record_result(ctx.op_id(), tex);
  return tex;
}

// A parallel loop of `iterations` steps of 5 ms each that checks for
// cancellation, as long cores do; the first step sets the cancel flag.
// Returns a 1x1 texture holding how many steps ran.
Value run_spin(OpContext& ctx) {
  const int n = ctx.param_int("iterations");
  const CancelCheck check_cancel;
  tbb::parallel_for(0, n, [&](int i) {
    check_cancel();
    if (i == 0) tracker().cancel = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ++tracker().iterations;
  });
  auto tex = std::make_shared<Texture>(1, 1);
  for (uint16_t& v : tex->rgba) v = uint16_t(tracker().iterations.load());
  record_result(ctx.op_id(), tex);
  return tex;
}

const OpRegistration source_reg{
    test_op("test.source", "A side x side texture holding `value` (plus the pixel index).", {},
            {ParamSpec::Integer("value", 0, 0, 65535, "First pixel's channels."),
             ParamSpec::Integer("side", 1, 1, 64, "Width and height.")},
            run_source)};
const OpRegistration add_reg{
    test_op("test.add", "Sum of its inputs.", {{"in", ValueType::texture, true, false}},
            {ParamSpec::Integer("bias", 0, 0, 65535, "Added to every channel.")}, run_add)};
const OpRegistration named_reg{
    test_op("test.named", "Sum of its named inputs.",
            {{"x", ValueType::texture, false, true}, {"y", ValueType::texture, false, true}},
            {ParamSpec::Integer("bias", 0, 0, 65535, "Added to every channel.")}, run_add)};
const OpRegistration inplace_reg{
    test_op("test.inplace", "Its input plus `delta`, changed in place when possible.",
            {{"in", ValueType::texture, false, false}},
            {ParamSpec::Integer("delta", 1, 0, 65535, "Added to every channel.")}, run_inplace)};
const OpRegistration fail_reg{
    test_op("test.fail", "Always fails, blaming `value`.", {{"in", ValueType::texture, true, true}},
            {ParamSpec::Integer("value", 0, 0, 65535, "Blamed.")}, run_fail)};
const OpRegistration slow_reg{
    test_op("test.slow", "A 1x1 `value` texture made slowly.", {},
            {ParamSpec::Integer("value", 0, 0, 65535, "Every channel."),
             ParamSpec::Integer("wait_ms", 5, 0, 60000, "Longest wait for a concurrent peer.")},
            run_slow)};
const OpRegistration log_reg{
    test_op("test.log", "Logs two lines.", {},
            {ParamSpec::Integer("value", 0, 0, 65535, "Named by the second line."),
             ParamSpec::Boolean("fail", false, "Throw after logging.")},
            run_log)};
const OpRegistration derived_reg{
    test_op("test.derived", "Shares an object derived from its input.",
            {{"in", ValueType::texture, false, false}},
            {ParamSpec::Text("key", "scene", "Key of the derived object."),
             ParamSpec::Integer("expect", 1, 1, 64, "Callers make waits for (key \"wait\").")},
            run_derived)};
const OpRegistration observe_reg{test_op("test.observe", "Notes how many derived objects are gone.",
                                         {{"in", ValueType::texture, true, false}}, {},
                                         run_observe)};
const OpRegistration cancel_reg{test_op("test.cancel", "Sets the cancel flag.",
                                        {{"in", ValueType::texture, true, true}}, {}, run_cancel)};
// A side x side texture of `value` plus the first channel of each input; it
// declares its result size (OpSpec::estimate) and counts concurrent runs.
Value run_sized(OpContext& ctx) {
  Tracker& t = tracker();
  const int now = ++t.running;
  int seen = t.max_running.load();
  while (now > seen && !t.max_running.compare_exchange_weak(seen, now)) {
  }
  // A chance for a peer to overlap, were the budget to allow it.
  std::this_thread::sleep_for(std::chrono::milliseconds(2));
  const int side = ctx.param_int("side");
  auto tex = std::make_shared<Texture>(side, side);
  int value = ctx.param_int("value");
  for (size_t i = 0; i < ctx.input_count(); ++i) value += ctx.input_as<Texture>(i).rgba.at(0);
  for (uint16_t& v : tex->rgba) v = uint16_t(value);
  --t.running;
  record_result(ctx.op_id(), tex);
  return tex;
}

OpSpec sized_spec() {
  OpSpec s =
      test_op("test.sized", "A side x side texture of `value` plus its inputs' first texels.",
              {{"in", ValueType::texture, true, true}},
              {ParamSpec::Integer("value", 0, 0, 65535, "Every channel, before the inputs."),
               ParamSpec::Integer("side", 1, 1, 64, "Width and height.")},
              run_sized);
  s.estimate = [](const nlohmann::json& params, std::span<const uint64_t>) {
    const uint64_t side = params.at("side").get<uint64_t>();
    return side * side * 4 * sizeof(uint16_t);
  };
  return s;
}
const OpRegistration sized_reg{sized_spec()};
const OpRegistration spin_reg{
    test_op("test.spin", "A long parallel loop that sets the cancel flag as it starts.", {},
            {ParamSpec::Integer("iterations", 1, 1, 100000, "Steps of 5 ms.")}, run_spin)};

// ---------------------------------------------------------------------------
// Helpers.

struct Built {
  Diagnostics diags;
  Project project;
  Graph graph;

  size_t node(const std::string& id) const {
    for (size_t n = 0; n < graph.nodes.size(); ++n)
      if (graph.nodes[n].id == id) return n;
    ADD_FAILURE() << "no node '" << id << "'";
    return 0;
  }
  std::vector<size_t> nodes(const std::vector<std::string>& ids) const {
    std::vector<size_t> out;
    for (const std::string& id : ids) out.push_back(node(id));
    return out;
  }
  const Hash128& hash(const std::string& id) const { return graph.nodes[node(id)].hash; }
};

// Builds the graph of a project whose "ops" array is `ops` (JSON text).
std::unique_ptr<Built> build(const std::string& ops, const std::string& exports = "[]") {
  auto b = std::make_unique<Built>();
  const std::string text =
      "{\"kiln\": 1, \"name\": \"t\", \"ops\": " + ops + ", \"exports\": " + exports + "}";
  b->project = load_project_text(text, "p.kiln.json", b->diags);
  if (!b->diags.has_errors()) b->graph = build_graph(b->project, Registry::global(), b->diags);
  for (const Diagnostic& d : b->diags.all())
    if (d.severity == Severity::Error) ADD_FAILURE() << d.format();
  return b;
}

// An evaluation with everything its callbacks reported.
struct Event {
  bool started = false;  // on_op_start, else on_op_done
  size_t node = 0;
};

struct Traced {
  EvalResult result;
  std::vector<Event> events;         // both callbacks, in call order
  std::vector<size_t> started;       // nodes, in start order
  std::vector<size_t> finished;      // nodes, in finish order
  std::vector<OpRunStats> reported;  // as on_op_done saw them, in finish order
  std::vector<size_t> done_counts;   // `done` of each on_op_done call
  std::vector<size_t> total_counts;  // `total` of each on_op_done call
};

Traced run(const Graph& g, const std::vector<size_t>& roots, int threads) {
  Traced t;
  EvalOptions opts;
  opts.threads = threads;
  opts.on_op_start = [&](size_t node, size_t, size_t) {
    t.events.push_back({true, node});
    t.started.push_back(node);
  };
  opts.on_op_done = [&](const OpRunStats& st, size_t done, size_t total) {
    t.events.push_back({false, st.node});
    t.finished.push_back(st.node);
    t.reported.push_back(st);
    t.done_counts.push_back(done);
    t.total_counts.push_back(total);
  };
  t.result = evaluate(g, roots, opts);
  return t;
}

const Texture& tex(const Value& v) {
  return *std::get<std::shared_ptr<Texture>>(v);
}

uint16_t first_channel(const Value& v) {
  return tex(v).rgba.at(0);
}

// Errors as text, for failure messages.
std::string describe(const EvalResult& r) {
  std::string s;
  for (const EvalError& e : r.errors)
    s += "node " + std::to_string(e.node) + " '" + e.param + "': " + e.message + "\n";
  return s;
}

OpRecord record_of(const std::string& id) {
  std::lock_guard lock(tracker().mutex);
  auto it = tracker().ops.find(id);
  if (it == tracker().ops.end()) {
    ADD_FAILURE() << "op '" << id << "' did not run";
    return {};
  }
  return it->second;
}

std::set<std::string> ran_ids() {
  std::lock_guard lock(tracker().mutex);
  return {tracker().ran.begin(), tracker().ran.end()};
}

class Evaluator : public ::testing::Test {
 protected:
  void SetUp() override { tracker().reset(); }
};

// ---------------------------------------------------------------------------
// Scheduling.

TEST_F(Evaluator, RunsEachOpAfterItsInputsAndComputesTheirValues) {
  auto b = build(R"([
    {"id": "a", "op": "test.source", "params": {"value": 1}},
    {"id": "b", "op": "test.source", "params": {"value": 2}},
    {"id": "c", "op": "test.add", "in": ["a", "b"]},
    {"id": "d", "op": "test.source", "params": {"value": 5}},
    {"id": "e", "op": "test.add", "in": ["c", "d", "a"]},
    {"id": "f", "op": "test.add", "in": ["e", "e"]},
    {"id": "g", "op": "test.add", "in": ["f", "b"]},
    {"id": "x", "op": "test.source", "params": {"value": 65535}},
    {"id": "y", "op": "test.source", "params": {"value": 2}},
    {"id": "w", "op": "test.add", "in": ["x", "y"]}
  ])",
                 R"([{"name": "g", "texture": "g"}, {"name": "w", "texture": "w"}])");
  ASSERT_EQ(b->graph.exports.size(), 2u);
  const std::vector<size_t> roots = {b->graph.exports[0].node, b->graph.exports[1].node};
  EXPECT_EQ(roots, b->nodes({"g", "w"}));
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    tracker().reset();
    Traced t = run(b->graph, roots, threads);
    ASSERT_TRUE(t.result.errors.empty()) << describe(t.result);
    ASSERT_EQ(t.result.roots.size(), 2u);
    EXPECT_EQ(first_channel(t.result.roots[0]), 20);  // ((1+2)+5+1)*2 + 2
    EXPECT_EQ(first_channel(t.result.roots[1]), 1);   // 65535 + 2 wraps
    // Every op started once and finished once, after each of its inputs had
    // finished (the callbacks are serialised, so their order is a timeline).
    ASSERT_EQ(t.started.size(), b->graph.nodes.size());
    ASSERT_EQ(t.finished.size(), b->graph.nodes.size());
    std::map<size_t, size_t> start_at, finish_at;
    for (size_t k = 0; k < t.events.size(); ++k)
      (t.events[k].started ? start_at : finish_at)[t.events[k].node] = k;
    ASSERT_EQ(start_at.size(), b->graph.nodes.size());
    ASSERT_EQ(finish_at.size(), b->graph.nodes.size());
    for (size_t n = 0; n < b->graph.nodes.size(); ++n) {
      EXPECT_LT(start_at[n], finish_at[n]) << b->graph.nodes[n].id;
      for (size_t in : b->graph.nodes[n].inputs)
        EXPECT_LT(finish_at[in], start_at[n])
            << b->graph.nodes[n].id << " started before its input " << b->graph.nodes[in].id
            << " finished";
    }
    // Seen from inside the ops: each returned after its inputs had returned.
    std::map<std::string, size_t> returned_at;
    {
      std::lock_guard lock(tracker().mutex);
      for (size_t k = 0; k < tracker().ran.size(); ++k) returned_at[tracker().ran[k]] = k;
      ASSERT_EQ(tracker().ran.size(), b->graph.nodes.size());
    }
    for (const GraphNode& node : b->graph.nodes)
      for (size_t in : node.inputs)
        EXPECT_LT(returned_at.at(b->graph.nodes[in].id), returned_at.at(node.id)) << node.id;
    // Progress counts up to the total.
    for (size_t k = 0; k < t.done_counts.size(); ++k) {
      EXPECT_EQ(t.done_counts[k], k + 1);
      EXPECT_EQ(t.total_counts[k], b->graph.nodes.size());
    }
  }
}

TEST_F(Evaluator, RunsOnlyWhatTheRootsNeed) {
  auto b = build(R"([
    {"id": "a", "op": "test.source", "params": {"value": 1}},
    {"id": "b", "op": "test.source", "params": {"value": 2}},
    {"id": "c", "op": "test.add", "in": ["a"], "params": {"bias": 10}},
    {"id": "u", "op": "test.source", "params": {"value": 7}},
    {"id": "v", "op": "test.add", "in": ["u", "b"]},
    {"id": "z", "op": "test.fail", "in": ["c"]}
  ])");
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    tracker().reset();
    Traced t = run(b->graph, {b->node("c")}, threads);
    ASSERT_TRUE(t.result.errors.empty()) << describe(t.result);
    ASSERT_EQ(t.result.roots.size(), 1u);
    EXPECT_EQ(first_channel(t.result.roots[0]), 11);
    EXPECT_EQ(ran_ids(), (std::set<std::string>{"a", "c"}));
    EXPECT_EQ(std::set<size_t>(t.started.begin(), t.started.end()),
              (std::set<size_t>{b->node("a"), b->node("c")}));
    EXPECT_EQ(t.result.ops_needed, 2u);
    ASSERT_EQ(t.result.stats.size(), t.result.ops_needed);
    // Stats are in node order.
    std::vector<size_t> expected = b->nodes({"a", "c"});
    std::sort(expected.begin(), expected.end());
    EXPECT_EQ(t.result.stats[0].node, expected[0]);
    EXPECT_EQ(t.result.stats[1].node, expected[1]);
  }
  // No roots: nothing runs.
  tracker().reset();
  Traced none = run(b->graph, {}, 2);
  EXPECT_TRUE(none.result.errors.empty());
  EXPECT_TRUE(none.result.roots.empty());
  EXPECT_TRUE(none.result.stats.empty());
  EXPECT_EQ(none.result.ops_needed, 0u);
  EXPECT_TRUE(none.started.empty());
  EXPECT_TRUE(ran_ids().empty());
}

// ---------------------------------------------------------------------------
// In-place hand-over.

TEST_F(Evaluator, SoleConsumerGetsTheProducersObject) {
  auto b = build(R"([
    {"id": "s", "op": "test.source", "params": {"value": 10}},
    {"id": "i", "op": "test.inplace", "in": ["s"], "params": {"delta": 1}},
    {"id": "j", "op": "test.inplace", "in": ["i"], "params": {"delta": 2}}
  ])");
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    tracker().reset();
    Traced t = run(b->graph, {b->node("j")}, threads);
    ASSERT_TRUE(t.result.errors.empty()) << describe(t.result);
    ASSERT_EQ(t.result.roots.size(), 1u);
    EXPECT_EQ(first_channel(t.result.roots[0]), 13);
    const OpRecord s = record_of("s"), i = record_of("i"), j = record_of("j");
    // The evaluator binds the producer's result itself (no copy to peek)...
    EXPECT_EQ(i.producer, s.result);
    EXPECT_EQ(j.producer, i.result);
    // ...and take hands that very object over to its only consumer.
    EXPECT_TRUE(i.took_producer_object);
    EXPECT_TRUE(j.took_producer_object);
    EXPECT_EQ(i.taken, s.result);
    EXPECT_EQ(j.taken, s.result);
    // One object went all the way through the chain to the root.
    EXPECT_EQ(&tex(t.result.roots[0]), s.result);
    EXPECT_EQ(i.seen, 10);
    EXPECT_EQ(j.seen, 11);
  }
}

TEST_F(Evaluator, InputWithTwoConsumersIsCopiedForTheFirstTaker) {
  auto b = build(R"([
    {"id": "s", "op": "test.source", "params": {"value": 10}},
    {"id": "i1", "op": "test.inplace", "in": ["s"], "params": {"delta": 1}},
    {"id": "i2", "op": "test.inplace", "in": ["s"], "params": {"delta": 2}}
  ])");
  const std::vector<size_t> roots = b->nodes({"i1", "i2"});
  for (int threads : {1, 2}) {
    // Several rounds, so that both consumers get to run concurrently.
    for (int round = 0; round < 20; ++round) {
      SCOPED_TRACE("threads " + std::to_string(threads) + " round " + std::to_string(round));
      tracker().reset();
      Traced t = run(b->graph, roots, threads);
      ASSERT_TRUE(t.result.errors.empty()) << describe(t.result);
      ASSERT_EQ(t.result.roots.size(), 2u);
      EXPECT_EQ(first_channel(t.result.roots[0]), 11);
      EXPECT_EQ(first_channel(t.result.roots[1]), 12);
      EXPECT_NE(&tex(t.result.roots[0]), &tex(t.result.roots[1]));
      const OpRecord s = record_of("s"), i1 = record_of("i1"), i2 = record_of("i2");
      // Both saw the producer's value unchanged before taking it.
      EXPECT_EQ(i1.seen, 10);
      EXPECT_EQ(i2.seen, 10);
      EXPECT_EQ(i1.producer, s.result);
      EXPECT_EQ(i2.producer, s.result);
      const int in_place = int(i1.took_producer_object) + int(i2.took_producer_object);
      EXPECT_LE(in_place, 1);
      // On one thread the second taker is the only one left, so it gets the
      // object itself.
      if (threads == 1) {
        EXPECT_EQ(in_place, 1);
      }
    }
  }
}

TEST_F(Evaluator, RootIsNeverModifiedInPlace) {
  auto b = build(R"([
    {"id": "s", "op": "test.source", "params": {"value": 10}},
    {"id": "i", "op": "test.inplace", "in": ["s"], "params": {"delta": 1}}
  ])");
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    tracker().reset();
    Traced t = run(b->graph, b->nodes({"i", "s", "s"}), threads);
    ASSERT_TRUE(t.result.errors.empty()) << describe(t.result);
    ASSERT_EQ(t.result.roots.size(), 3u);
    EXPECT_EQ(first_channel(t.result.roots[0]), 11);
    EXPECT_EQ(first_channel(t.result.roots[1]), 10);
    // A root listed twice gets the same value twice.
    EXPECT_EQ(&tex(t.result.roots[1]), &tex(t.result.roots[2]));
    const OpRecord s = record_of("s"), i = record_of("i");
    EXPECT_FALSE(i.took_producer_object);
    EXPECT_EQ(&tex(t.result.roots[1]), s.result);
    EXPECT_NE(&tex(t.result.roots[0]), s.result);
  }
}

// ---------------------------------------------------------------------------
// Freeing.

TEST_F(Evaluator, OnlyTheRootsOutliveTheEvaluation) {
  auto b = build(R"([
    {"id": "s1", "op": "test.source", "params": {"value": 1}},
    {"id": "s2", "op": "test.source", "params": {"value": 2}},
    {"id": "s3", "op": "test.source", "params": {"value": 3}},
    {"id": "a", "op": "test.add", "in": ["s1", "s2"]},
    {"id": "b", "op": "test.add", "in": ["a", "s3"]},
    {"id": "t", "op": "test.source", "params": {"value": 4}},
    {"id": "k", "op": "test.inplace", "in": ["t"]},
    {"id": "m", "op": "test.add", "in": ["k", "b"]}
  ])");
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    tracker().reset();
    {
      Traced t = run(b->graph, b->nodes({"b", "s2", "m"}), threads);
      ASSERT_TRUE(t.result.errors.empty()) << describe(t.result);
      ASSERT_EQ(t.result.roots.size(), 3u);
      EXPECT_EQ(first_channel(t.result.roots[0]), 6);
      EXPECT_EQ(first_channel(t.result.roots[1]), 2);
      EXPECT_EQ(first_channel(t.result.roots[2]), 11);
      for (const char* id : {"s1", "s3", "a", "t", "k"})
        EXPECT_TRUE(record_of(id).alive.expired()) << id << " is still alive";
      // The roots are alive, held by the result alone.
      const char* root_ids[] = {"b", "s2", "m"};
      for (size_t r = 0; r < 3; ++r) {
        std::shared_ptr<Texture> held = record_of(root_ids[r]).alive.lock();
        EXPECT_EQ(held.get(), &tex(t.result.roots[r])) << root_ids[r];
        EXPECT_EQ(held.use_count(), 2) << root_ids[r];  // `held` and the result
      }
    }
    // Nothing leaks once the result is gone.
    for (const char* id : {"s1", "s2", "s3", "a", "b", "t", "k", "m"})
      EXPECT_TRUE(record_of(id).alive.expired()) << id;
  }
}

TEST_F(Evaluator, FreesEachResultOnceItsLastConsumerHasRun) {
  auto b = build(R"([
    {"id": "s1", "op": "test.source", "params": {"value": 1}},
    {"id": "s2", "op": "test.source", "params": {"value": 2}},
    {"id": "a", "op": "test.add", "in": ["s1", "s2"]},
    {"id": "b", "op": "test.add", "in": ["a"]},
    {"id": "c", "op": "test.add", "in": ["b", "s2"]},
    {"id": "d", "op": "test.add", "in": ["c", "a"]},
    {"id": "e", "op": "test.add", "in": ["d"]}
  ])");
  const size_t root = b->node("e");
  // Needed consumers per node, one entry per link.
  std::vector<std::vector<size_t>> consumers(b->graph.nodes.size());
  for (size_t n = 0; n < b->graph.nodes.size(); ++n)
    for (size_t in : b->graph.nodes[n].inputs) consumers[in].push_back(n);
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    tracker().reset();
    std::set<size_t> finished;
    size_t checks = 0;
    EvalOptions opts;
    opts.threads = threads;
    opts.on_op_done = [&](const OpRunStats& st, size_t, size_t) {
      finished.insert(st.node);
      for (size_t p : finished) {
        if (p == root) continue;
        bool consumed = std::all_of(consumers[p].begin(), consumers[p].end(),
                                    [&](size_t c) { return finished.count(c) > 0; });
        // expired() only looks: it must not add a reference of its own.
        bool expired = record_of(b->graph.nodes[p].id).alive.expired();
        if (consumed) {
          EXPECT_TRUE(expired) << b->graph.nodes[p].id << " outlived its consumers";
          ++checks;
        } else if (threads == 1) {
          // Concurrently, a consumer may have run without having reported yet.
          EXPECT_FALSE(expired) << b->graph.nodes[p].id << " was freed before its consumers ran";
        }
      }
    };
    EvalResult r = evaluate(b->graph, {root}, opts);
    ASSERT_TRUE(r.errors.empty()) << describe(r);
    ASSERT_EQ(r.roots.size(), 1u);
    EXPECT_EQ(first_channel(r.roots[0]), 8);  // a = b = 3, c = 5, d = e = 8
    EXPECT_GT(checks, 0u);
  }
}

// ---------------------------------------------------------------------------
// Parallelism and determinism.

TEST_F(Evaluator, IndependentBranchesRunConcurrentlyOnTwoThreads) {
  // Each slow op waits (up to 10 s) until it has seen the other one running.
  // Two threads must be available even on a one-core machine.
  tbb::global_control allow(tbb::global_control::max_allowed_parallelism,
                            size_t(std::max(2, tbb::info::default_concurrency())));
  auto b = build(R"([
    {"id": "p1", "op": "test.slow", "params": {"value": 1, "wait_ms": 10000}},
    {"id": "p2", "op": "test.slow", "params": {"value": 2, "wait_ms": 10000}},
    {"id": "j", "op": "test.add", "in": ["p1", "p2"]}
  ])");
  Traced t = run(b->graph, {b->node("j")}, 2);
  ASSERT_TRUE(t.result.errors.empty()) << describe(t.result);
  ASSERT_EQ(t.result.roots.size(), 1u);
  EXPECT_EQ(first_channel(t.result.roots[0]), 3);
  EXPECT_EQ(tracker().max_running.load(), 2);
}

TEST_F(Evaluator, OneThreadRunsOneOpAtATime) {
  auto b = build(R"([
    {"id": "p1", "op": "test.slow", "params": {"value": 1, "wait_ms": 20}},
    {"id": "p2", "op": "test.slow", "params": {"value": 2, "wait_ms": 20}},
    {"id": "p3", "op": "test.slow", "params": {"value": 3, "wait_ms": 20}},
    {"id": "p4", "op": "test.slow", "params": {"value": 4, "wait_ms": 20}},
    {"id": "j", "op": "test.add", "in": ["p1", "p2", "p3", "p4"]}
  ])");
  Traced t = run(b->graph, {b->node("j")}, 1);
  ASSERT_TRUE(t.result.errors.empty()) << describe(t.result);
  ASSERT_EQ(t.result.roots.size(), 1u);
  EXPECT_EQ(first_channel(t.result.roots[0]), 10);
  EXPECT_EQ(tracker().max_running.load(), 1);
}

TEST_F(Evaluator, SameValuesOnOneAndTwoThreads) {
  auto b = build(R"([
    {"id": "a", "op": "test.source", "params": {"value": 100, "side": 4}},
    {"id": "b", "op": "test.source", "params": {"value": 65000, "side": 4}},
    {"id": "c", "op": "test.source", "params": {"value": 7, "side": 4}},
    {"id": "ab", "op": "test.add", "in": ["a", "b"], "params": {"bias": 3}},
    {"id": "ia", "op": "test.inplace", "in": ["a"], "params": {"delta": 1000}},
    {"id": "ib", "op": "test.inplace", "in": ["b"], "params": {"delta": 2000}},
    {"id": "iab", "op": "test.inplace", "in": ["ab"], "params": {"delta": 5}},
    {"id": "m", "op": "test.add", "in": ["ia", "ib", "c", "iab"]},
    {"id": "n", "op": "test.add", "in": ["m", "m", "c"], "params": {"bias": 9}},
    {"id": "ic", "op": "test.inplace", "in": ["c"], "params": {"delta": 1}}
  ])");
  const std::vector<size_t> roots = b->nodes({"n", "ab", "ic", "ia"});
  auto values = [&](int threads) {
    tracker().reset();
    Traced t = run(b->graph, roots, threads);
    EXPECT_TRUE(t.result.errors.empty()) << describe(t.result);
    EXPECT_EQ(t.result.ops_needed, b->graph.nodes.size());
    std::vector<std::vector<uint16_t>> out;
    for (const Value& v : t.result.roots) out.push_back(tex(v).rgba);
    return out;
  };
  const std::vector<std::vector<uint16_t>> one = values(1);
  ASSERT_EQ(one.size(), roots.size());
  // Spot check against a hand computation: pixel 0 of ab = 100 + 65000 + 3.
  EXPECT_EQ(one[1].at(0), 65103);
  EXPECT_EQ(one[2].at(0), 8);
  EXPECT_EQ(one[3].at(0), 1100);
  for (int round = 0; round < 10; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    EXPECT_EQ(values(2), one);
  }
  EXPECT_EQ(values(1), one);
}

TEST_F(Evaluator, EachRootIsHandedOverOnceAsSoonAsItIsReadyWhileOtherOpsRun) {
  tbb::global_control allow(tbb::global_control::max_allowed_parallelism,
                            size_t(std::max(2, tbb::info::default_concurrency())));
  auto b = build(R"([
    {"id": "a", "op": "test.source", "params": {"value": 5}},
    {"id": "p", "op": "test.slow", "params": {"value": 1, "wait_ms": 2000}},
    {"id": "j", "op": "test.add", "in": ["p", "a"]}
  ])");
  std::mutex m;
  std::map<size_t, std::vector<uint16_t>> handed;  // node -> first channel, per call
  bool slow_op_had_returned = true;
  EvalOptions opts;
  opts.threads = 2;
  opts.on_root_ready = [&](size_t node, const Value& v) {
    if (node == b->node("a")) {
      // Up to 5 s for the slow op to be running, then whether it has returned.
      for (int i = 0; i < 500 && tracker().running.load() == 0; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      std::lock_guard lock(tracker().mutex);
      const std::vector<std::string>& ran = tracker().ran;
      slow_op_had_returned = std::find(ran.begin(), ran.end(), "p") != ran.end();
    }
    std::lock_guard lock(m);
    handed[node].push_back(first_channel(v));
  };
  const EvalResult r = evaluate(b->graph, b->nodes({"a", "j", "a"}), opts);
  ASSERT_TRUE(r.errors.empty()) << describe(r);
  EXPECT_FALSE(slow_op_had_returned);
  // Once each, with the value the evaluation returns.
  EXPECT_EQ(handed.size(), 2u);
  EXPECT_EQ(handed[b->node("a")], std::vector<uint16_t>{5});
  EXPECT_EQ(handed[b->node("j")], std::vector<uint16_t>{first_channel(r.roots.at(1))});
}

TEST_F(Evaluator, NoRootIsHandedOverAfterAFailure) {
  auto b = build(R"([
    {"id": "s", "op": "test.source", "params": {"value": 1}},
    {"id": "f", "op": "test.fail", "in": ["s"]},
    {"id": "d", "op": "test.add", "in": ["f"]}
  ])");
  std::atomic<int> calls{0};
  EvalOptions opts;
  opts.threads = 1;
  opts.on_root_ready = [&](size_t, const Value&) { ++calls; };
  const EvalResult r = evaluate(b->graph, b->nodes({"d"}), opts);
  EXPECT_EQ(r.errors.size(), 1u);
  EXPECT_EQ(calls.load(), 0);
}

// ---------------------------------------------------------------------------
// Errors.

TEST_F(Evaluator, FailingOpIsReportedAndStopsItsDownstream) {
  auto b = build(R"([
    {"id": "s", "op": "test.source", "params": {"value": 1}},
    {"id": "f", "op": "test.fail", "in": ["s"]},
    {"id": "d", "op": "test.add", "in": ["f"]},
    {"id": "e", "op": "test.add", "in": ["d", "s"]}
  ])");
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    tracker().reset();
    Traced t = run(b->graph, {b->node("e")}, threads);
    ASSERT_EQ(t.result.errors.size(), 1u) << describe(t.result);
    EXPECT_EQ(t.result.errors[0].node, b->node("f"));
    EXPECT_EQ(t.result.errors[0].param, "value");
    EXPECT_EQ(t.result.errors[0].message, "boom");
    EXPECT_TRUE(t.result.roots.empty());
    EXPECT_EQ(t.result.ops_needed, 4u);
    EXPECT_EQ(ran_ids(), std::set<std::string>{"s"});
    for (size_t n : t.started) {
      EXPECT_NE(n, b->node("d"));
      EXPECT_NE(n, b->node("e"));
    }
    // Only ops that succeeded have stats.
    ASSERT_EQ(t.result.stats.size(), 1u);
    EXPECT_EQ(t.result.stats[0].node, b->node("s"));
  }
}

TEST_F(Evaluator, NoOpStartsAfterAnErrorOnOneThread) {
  // Independent chains on both sides of the failing op, so that whichever
  // order the scheduler picks, some ops are still waiting when it fails.
  auto b = build(R"([
    {"id": "x1", "op": "test.source", "params": {"value": 1}},
    {"id": "x2", "op": "test.add", "in": ["x1"]},
    {"id": "x3", "op": "test.add", "in": ["x2"]},
    {"id": "s", "op": "test.source", "params": {"value": 1}},
    {"id": "f", "op": "test.fail", "in": ["s"]},
    {"id": "y1", "op": "test.source", "params": {"value": 1}},
    {"id": "y2", "op": "test.add", "in": ["y1"]},
    {"id": "y3", "op": "test.add", "in": ["y2"]}
  ])");
  size_t started_after_failure = 0;
  EvalOptions opts;
  opts.threads = 1;
  opts.on_op_start = [&](size_t, size_t, size_t) {
    started_after_failure += tracker().failed ? 1 : 0;
  };
  EvalResult r = evaluate(b->graph, b->nodes({"x3", "f", "y3"}), opts);
  ASSERT_EQ(r.errors.size(), 1u) << describe(r);
  EXPECT_EQ(r.errors[0].node, b->node("f"));
  EXPECT_TRUE(r.roots.empty());
  EXPECT_TRUE(tracker().failed);
  EXPECT_EQ(started_after_failure, 0u);
  EXPECT_EQ(r.ops_needed, b->graph.nodes.size());
  EXPECT_LT(r.stats.size(), r.ops_needed);
}

// ---------------------------------------------------------------------------
// Op logs.

TEST_F(Evaluator, OpLogLinesComeOutInOrderWithTheirParameter) {
  auto b = build(R"([
    {"id": "s", "op": "test.source", "params": {"value": 1}},
    {"id": "l", "op": "test.log"},
    {"id": "j", "op": "test.add", "in": ["s", "l"]}
  ])");
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    tracker().reset();
    Traced t = run(b->graph, {b->node("j")}, threads);
    ASSERT_TRUE(t.result.errors.empty()) << describe(t.result);
    ASSERT_EQ(t.result.stats.size(), 3u);
    for (const OpRunStats& st : t.result.stats) {
      if (st.node != b->node("l")) {
        EXPECT_TRUE(st.log.empty()) << b->graph.nodes[st.node].id;
        continue;
      }
      ASSERT_EQ(st.log.size(), 2u);
      EXPECT_EQ(st.log[0].param, "");
      EXPECT_EQ(st.log[0].message, "first note");
      EXPECT_EQ(st.log[1].param, "value");
      EXPECT_EQ(st.log[1].message, "second note");
    }
    // on_op_done sees the lines too.
    auto it = std::find_if(t.reported.begin(), t.reported.end(),
                           [&](const OpRunStats& st) { return st.node == b->node("l"); });
    ASSERT_NE(it, t.reported.end());
    EXPECT_EQ(it->log.size(), 2u);
  }
}

TEST_F(Evaluator, LogOfAFailingOpIsNotReportedAsASuccess) {
  auto b = build(R"([
    {"id": "l", "op": "test.log", "params": {"fail": true}}
  ])");
  Traced t = run(b->graph, {b->node("l")}, 1);
  ASSERT_EQ(t.result.errors.size(), 1u) << describe(t.result);
  EXPECT_EQ(t.result.errors[0].message, "failed after logging");
  EXPECT_TRUE(t.result.stats.empty());
  EXPECT_TRUE(t.reported.empty());
}

// ---------------------------------------------------------------------------
// Derived data.

TEST_F(Evaluator, ConsumersOfOneProducerShareOneDerivedObject) {
  // Four threads even on a smaller machine, so that the consumers overlap.
  tbb::global_control allow(tbb::global_control::max_allowed_parallelism,
                            size_t(std::max(4, tbb::info::default_concurrency())));
  // Four consumers ask for one object ("wait", whose make waits until all of
  // them have asked when there are threads for that), two share another key;
  // the observer runs after all of them, once `s` is no longer needed.
  auto graph_for = [](int expect) {
    std::string ops = R"([
      {"id": "s", "op": "test.source", "params": {"value": 1}},
      {"id": "d1", "op": "test.derived", "in": ["s"], "params": {"key": "wait", "expect": %E%}},
      {"id": "d2", "op": "test.derived", "in": ["s"], "params": {"key": "wait", "expect": %E%}},
      {"id": "d3", "op": "test.derived", "in": ["s"], "params": {"key": "wait", "expect": %E%}},
      {"id": "d4", "op": "test.derived", "in": ["s"], "params": {"key": "wait", "expect": %E%}},
      {"id": "o1", "op": "test.derived", "in": ["s"], "params": {"key": "other"}},
      {"id": "o2", "op": "test.derived", "in": ["s"], "params": {"key": "other"}},
      {"id": "j", "op": "test.observe", "in": ["d1", "d2", "d3", "d4", "o1", "o2"]}
    ])";
    for (size_t at; (at = ops.find("%E%")) != std::string::npos;)
      ops.replace(at, 3, std::to_string(expect));
    return build(ops);
  };
  for (int threads : {1, 4}) {
    auto b = graph_for(threads);
    const int rounds = threads == 1 ? 1 : 20;
    for (int round = 0; round < rounds; ++round) {
      SCOPED_TRACE("threads " + std::to_string(threads) + " round " + std::to_string(round));
      tracker().reset();
      Traced t = run(b->graph, {b->node("j")}, threads);
      ASSERT_TRUE(t.result.errors.empty()) << describe(t.result);
      Tracker& tr = tracker();
      std::lock_guard lock(tr.mutex);
      EXPECT_EQ(tr.made, (std::map<std::string, int>{{"wait", 1}, {"other", 1}}));
      ASSERT_EQ(tr.derived.size(), 6u);
      for (const char* id : {"d2", "d3", "d4"}) EXPECT_EQ(tr.derived[id], tr.derived["d1"]) << id;
      EXPECT_EQ(tr.derived["o2"], tr.derived["o1"]);
      EXPECT_NE(tr.derived["o1"], tr.derived["d1"]);
      // Every "wait" consumer asked while make ran.
      EXPECT_EQ(tr.arrived_seen_by_make, threads);
      // Both objects were gone before the op after the consumers started...
      EXPECT_EQ(tr.destroyed_seen.at("j"), 2);
      // ...and nothing else was made or destroyed.
      EXPECT_EQ(tr.destroyed.load(), 2);
      for (const auto& [key, alive] : tr.derived_alive) EXPECT_TRUE(alive.expired()) << key;
    }
  }
}

TEST_F(Evaluator, DerivedDataOfARootLivesUntilTheEvaluationEnds) {
  auto b = build(R"([
    {"id": "s", "op": "test.source", "params": {"value": 1}},
    {"id": "d", "op": "test.derived", "in": ["s"]},
    {"id": "j", "op": "test.observe", "in": ["d"]}
  ])");
  Traced t = run(b->graph, b->nodes({"s", "j"}), 2);
  ASSERT_TRUE(t.result.errors.empty()) << describe(t.result);
  std::lock_guard lock(tracker().mutex);
  EXPECT_EQ(tracker().made["scene"], 1);
  EXPECT_EQ(tracker().destroyed_seen.at("j"), 0);  // `s` is a root: kept while running
  EXPECT_EQ(tracker().destroyed.load(), 1);        // but not past the end
  EXPECT_EQ(t.result.roots.size(), 2u);
}

TEST(DerivedCache, FailedMakeIsRetriedAndKeysHaveOneType) {
  DerivedCache cache;
  int calls = 0;
  auto failing = [&]() -> std::shared_ptr<const void> {
    ++calls;
    throw std::runtime_error("no scene");
  };
  EXPECT_THROW(cache.get("k", typeid(int), failing), std::runtime_error);
  auto good = [&]() -> std::shared_ptr<const void> {
    ++calls;
    return std::make_shared<int>(7);
  };
  std::shared_ptr<const void> a = cache.get("k", typeid(int), good);
  std::shared_ptr<const void> b = cache.get("k", typeid(int), good);
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(a, b);
  EXPECT_EQ(*std::static_pointer_cast<const int>(a), 7);
  EXPECT_THROW(cache.get("k", typeid(float), good), std::logic_error);
  EXPECT_THROW(cache.get("null", typeid(int), [] { return std::shared_ptr<const void>(); }),
               std::runtime_error);
  // clear() drops the cache's reference only; the next get makes anew.
  std::weak_ptr<const void> weak = a;
  cache.clear();
  EXPECT_FALSE(weak.expired());
  a.reset();
  b.reset();
  EXPECT_TRUE(weak.expired());
  cache.get("k", typeid(int), good);
  EXPECT_EQ(calls, 3);
}

// ---------------------------------------------------------------------------
// Memory reports.

// ---------------------------------------------------------------------------
// Result cache.

// A ResultCache in memory that counts its calls; values are stored as deep
// copies, as a cache on disk would give them back.
class MemoryCache : public ResultCache {
 public:
  std::optional<CachedResult> load(const Hash128& h) override {
    std::lock_guard lock(mutex);
    ++loads;
    auto it = entries.find(h);
    if (it == entries.end()) return std::nullopt;
    return CachedResult{clone_value(it->second.value), it->second.log};
  }
  void store(const Hash128& h, const CachedResult& r) override {
    std::lock_guard lock(mutex);
    ++stores;
    entries[h] = CachedResult{clone_value(r.value), r.log};
  }
  std::mutex mutex;
  std::map<Hash128, CachedResult> entries;
  int loads = 0;
  int stores = 0;
};

EvalResult run_cached(const Graph& g, const std::vector<size_t>& roots, int threads,
                      ResultCache& cache) {
  EvalOptions opts;
  opts.threads = threads;
  opts.cache = &cache;
  return evaluate(g, roots, opts);
}

TEST_F(Evaluator, ASecondEvaluationLoadsTheRootsAndRunsNothing) {
  const char* ops = R"([
    {"id": "a", "op": "test.source", "params": {"value": 1}},
    {"id": "b", "op": "test.source", "params": {"value": 2}},
    {"id": "c", "op": "test.add", "in": ["a", "b"], "params": {"bias": 10}},
    {"id": "d", "op": "test.add", "in": ["c"], "params": {"bias": 100}}
  ])";
  auto b = build(ops);
  for (int threads : {1, 3}) {
    SCOPED_TRACE(threads);
    MemoryCache cache;
    tracker().reset();
    EvalResult cold = run_cached(b->graph, {b->node("d")}, threads, cache);
    ASSERT_TRUE(cold.errors.empty()) << describe(cold);
    EXPECT_EQ(ran_ids(), (std::set<std::string>{"a", "b", "c", "d"}));
    EXPECT_EQ(cache.stores, 4);
    for (const OpRunStats& st : cold.stats) EXPECT_FALSE(st.cached);

    tracker().reset();
    EvalResult warm = run_cached(b->graph, {b->node("d")}, threads, cache);
    ASSERT_TRUE(warm.errors.empty()) << describe(warm);
    EXPECT_TRUE(ran_ids().empty());
    // Only the root was looked up: its inputs are not needed.
    ASSERT_EQ(warm.stats.size(), 1u);
    EXPECT_TRUE(warm.stats[0].cached);
    EXPECT_EQ(warm.ops_needed, 1u);
    EXPECT_EQ(tex(warm.roots[0]).rgba, tex(cold.roots[0]).rgba);
    EXPECT_EQ(cache.stores, 4);
  }
}

TEST_F(Evaluator, AChangedParameterRerunsOnlyThatOpAndItsDownstream) {
  MemoryCache cache;
  auto before = build(R"([
    {"id": "a", "op": "test.source", "params": {"value": 1}},
    {"id": "b", "op": "test.source", "params": {"value": 2}},
    {"id": "c", "op": "test.add", "in": ["a"], "params": {"bias": 10}},
    {"id": "d", "op": "test.add", "in": ["c", "b"], "params": {"bias": 100}}
  ])");
  ASSERT_TRUE(run_cached(before->graph, {before->node("d")}, 2, cache).errors.empty());
  auto after = build(R"([
    {"id": "a", "op": "test.source", "params": {"value": 1}},
    {"id": "b", "op": "test.source", "params": {"value": 5}},
    {"id": "c", "op": "test.add", "in": ["a"], "params": {"bias": 10}},
    {"id": "d", "op": "test.add", "in": ["c", "b"], "params": {"bias": 100}}
  ])");
  tracker().reset();
  EvalResult r = run_cached(after->graph, {after->node("d")}, 2, cache);
  ASSERT_TRUE(r.errors.empty()) << describe(r);
  EXPECT_EQ(ran_ids(), (std::set<std::string>{"b", "d"}));
  std::map<std::string, bool> cached;
  for (const OpRunStats& st : r.stats) cached[after->graph.nodes[st.node].id] = st.cached;
  EXPECT_EQ(cached, (std::map<std::string, bool>{{"b", false}, {"c", true}, {"d", false}}));
  EXPECT_EQ(first_channel(r.roots[0]), 1 + 10 + 5 + 100);
}

TEST_F(Evaluator, CachedResultsKeepTheirLogAndAWrongTypeIsAMiss) {
  MemoryCache cache;
  auto b = build(R"([
    {"id": "l", "op": "test.log"}
  ])");
  EvalResult cold = run_cached(b->graph, {b->node("l")}, 1, cache);
  ASSERT_TRUE(cold.errors.empty()) << describe(cold);
  ASSERT_EQ(cold.stats.back().log.size(), 2u);
  EvalResult warm = run_cached(b->graph, {b->node("l")}, 1, cache);
  ASSERT_EQ(warm.stats.size(), 1u);
  EXPECT_TRUE(warm.stats[0].cached);
  ASSERT_EQ(warm.stats[0].log.size(), cold.stats.back().log.size());
  EXPECT_EQ(warm.stats[0].log[0].message, cold.stats.back().log[0].message);
  // An entry of another type under the op's hash is ignored and replaced.
  cache.entries[b->hash("l")].value = std::make_shared<Mesh>();
  tracker().reset();
  EvalResult again = run_cached(b->graph, {b->node("l")}, 1, cache);
  ASSERT_TRUE(again.errors.empty()) << describe(again);
  EXPECT_EQ(ran_ids(), (std::set<std::string>{"l"}));
  EXPECT_EQ(value_type(cache.entries[b->hash("l")].value), ValueType::texture);
}

// ---------------------------------------------------------------------------
// Cancellation.

TEST_F(Evaluator, CancelFlagSetByAnOpStartsNoLaterOpAndItsResultIsNeitherStoredNorUsed) {
  auto b = build(R"([
    {"id": "s", "op": "test.source", "params": {"value": 1}},
    {"id": "c", "op": "test.cancel", "in": ["s"]},
    {"id": "d", "op": "test.add", "in": ["c"]},
    {"id": "e", "op": "test.add", "in": ["d", "s"]}
  ])");
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    tracker().reset();
    MemoryCache cache;
    std::vector<size_t> started;
    EvalOptions opts;
    opts.threads = threads;
    opts.cache = &cache;
    opts.cancel = &tracker().cancel;
    opts.on_op_start = [&](size_t node, size_t, size_t) { started.push_back(node); };
    EvalResult r = evaluate(b->graph, {b->node("e")}, opts);
    EXPECT_TRUE(r.cancelled);
    EXPECT_TRUE(r.errors.empty()) << describe(r);
    EXPECT_TRUE(r.roots.empty());
    EXPECT_EQ(ran_ids(), (std::set<std::string>{"s", "c"}));
    EXPECT_EQ(started, b->nodes({"s", "c"}));
    // Only the op that ended before the flag was set counts and is stored.
    ASSERT_EQ(r.stats.size(), 1u);
    EXPECT_EQ(r.stats[0].node, b->node("s"));
    EXPECT_EQ(cache.stores, 1);
    EXPECT_EQ(cache.entries.count(b->hash("s")), 1u);
  }
}

TEST_F(Evaluator, CancelStopsAnOpThatChecksItInItsParallelLoopAndDiscardsIt) {
  // 2000 steps of 5 ms: 5 s on two threads unless the loop stops.
  auto b = build(R"([
    {"id": "spin", "op": "test.spin", "params": {"iterations": 2000}},
    {"id": "after", "op": "test.add", "in": ["spin"]}
  ])");
  MemoryCache cache;
  EvalOptions opts;
  opts.threads = 2;
  opts.cache = &cache;
  opts.cancel = &tracker().cancel;
  EvalResult r = evaluate(b->graph, {b->node("after")}, opts);
  EXPECT_TRUE(r.cancelled);
  EXPECT_TRUE(r.errors.empty()) << describe(r);
  EXPECT_TRUE(r.roots.empty());
  EXPECT_GT(tracker().iterations.load(), 0);
  EXPECT_LT(tracker().iterations.load(), 1000);
  // The op was unwound out of its loop: it never returned a result.
  EXPECT_TRUE(ran_ids().empty());
  EXPECT_TRUE(r.stats.empty());
  EXPECT_EQ(cache.stores, 0);
}

TEST_F(Evaluator, CancelFlagSetBeforehandRunsAndLoadsNothing) {
  auto b = build(R"([
    {"id": "a", "op": "test.source", "params": {"value": 1}},
    {"id": "b", "op": "test.add", "in": ["a"]}
  ])");
  MemoryCache cache;
  tracker().cancel = true;
  EvalOptions opts;
  opts.cache = &cache;
  opts.cancel = &tracker().cancel;
  EvalResult r = evaluate(b->graph, {b->node("b")}, opts);
  EXPECT_TRUE(r.cancelled);
  EXPECT_TRUE(r.roots.empty());
  EXPECT_TRUE(ran_ids().empty());
  EXPECT_EQ(cache.loads, 0);
  EXPECT_EQ(cache.stores, 0);
}

TEST_F(Evaluator, ReportsResultAndLiveMemory) {
  auto b = build(R"([
    {"id": "big", "op": "test.source", "params": {"value": 1, "side": 16}},
    {"id": "small", "op": "test.source", "params": {"value": 2, "side": 2}},
    {"id": "r", "op": "test.add", "in": ["small", "small"]},
    {"id": "i", "op": "test.inplace", "in": ["big"]}
  ])");
  const size_t big_bytes = 16 * 16 * 4 * sizeof(uint16_t);
  const size_t small_bytes = 2 * 2 * 4 * sizeof(uint16_t);
  const std::map<size_t, size_t> expected_output = {{b->node("big"), big_bytes},
                                                    {b->node("small"), small_bytes},
                                                    {b->node("r"), small_bytes},
                                                    {b->node("i"), big_bytes}};
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    tracker().reset();
    Traced t = run(b->graph, b->nodes({"i", "r"}), threads);
    ASSERT_TRUE(t.result.errors.empty()) << describe(t.result);
    ASSERT_EQ(t.result.stats.size(), 4u);
    EXPECT_GT(t.result.peak_bytes, 0u);
    EXPECT_GE(t.result.peak_bytes, big_bytes);
    for (const OpRunStats& st : t.result.stats) {
      SCOPED_TRACE(b->graph.nodes[st.node].id);
      EXPECT_EQ(st.output_bytes, expected_output.at(st.node));
      EXPECT_GE(st.live_bytes, st.output_bytes);  // its own result is live
      EXPECT_LE(st.live_bytes, t.result.peak_bytes);
      EXPECT_GE(t.result.peak_bytes, st.output_bytes);
      EXPECT_GE(st.ms, 0.0);
    }
    // on_op_done saw the same stats; after the last op only the roots are live.
    ASSERT_EQ(t.reported.size(), 4u);
    for (const OpRunStats& st : t.reported) {
      auto it = std::find_if(t.result.stats.begin(), t.result.stats.end(),
                             [&](const OpRunStats& s) { return s.node == st.node; });
      ASSERT_NE(it, t.result.stats.end());
      EXPECT_EQ(it->output_bytes, st.output_bytes);
      EXPECT_EQ(it->live_bytes, st.live_bytes);
    }
    EXPECT_EQ(t.reported.back().live_bytes, big_bytes + small_bytes);
  }
}

// ---------------------------------------------------------------------------
// Memory budget.

// Four 512-byte sources, each reduced to one texel, then summed: a 600-byte
// budget holds one source and a few texels, so no two sources may be live
// or running at once.
const char* kBudgetOps = R"([
  {"id": "s1", "op": "test.sized", "params": {"value": 1, "side": 8}},
  {"id": "s2", "op": "test.sized", "params": {"value": 2, "side": 8}},
  {"id": "s3", "op": "test.sized", "params": {"value": 3, "side": 8}},
  {"id": "s4", "op": "test.sized", "params": {"value": 4, "side": 8}},
  {"id": "t1", "op": "test.sized", "in": ["s1"], "params": {"value": 10}},
  {"id": "t2", "op": "test.sized", "in": ["s2"], "params": {"value": 20}},
  {"id": "t3", "op": "test.sized", "in": ["s3"], "params": {"value": 30}},
  {"id": "t4", "op": "test.sized", "in": ["s4"], "params": {"value": 40}},
  {"id": "j", "op": "test.sized", "in": ["t1", "t2", "t3", "t4"], "params": {"value": 100}}
])";

EvalResult run_budget(const Graph& g, const std::vector<size_t>& roots, int threads,
                      uint64_t max_memory) {
  EvalOptions opts;
  opts.threads = threads;
  opts.max_memory = max_memory;
  return evaluate(g, roots, opts);
}

TEST_F(Evaluator, TightBudgetRunsOneOpAtATimeWithTheSameResults) {
  tbb::global_control allow(tbb::global_control::max_allowed_parallelism,
                            size_t(std::max(2, tbb::info::default_concurrency())));
  auto b = build(kBudgetOps);
  const std::vector<size_t> roots = b->nodes({"j", "t2"});
  EvalResult free_run = run_budget(b->graph, roots, 2, 0);
  ASSERT_TRUE(free_run.errors.empty()) << describe(free_run);
  ASSERT_EQ(free_run.roots.size(), 2u);
  EXPECT_EQ(first_channel(free_run.roots[0]), 210);  // 100 + 11 + 22 + 33 + 44
  EXPECT_EQ(first_channel(free_run.roots[1]), 22);
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    tracker().reset();
    EvalResult r = run_budget(b->graph, roots, threads, 600);
    ASSERT_TRUE(r.errors.empty()) << describe(r);
    ASSERT_EQ(r.roots.size(), 2u);
    for (size_t i = 0; i < roots.size(); ++i)
      EXPECT_EQ(tex(r.roots[i]).rgba, tex(free_run.roots[i]).rgba);
    EXPECT_LE(r.peak_bytes, 600u);
    EXPECT_GE(r.peak_bytes, 512u);
    EXPECT_EQ(tracker().max_running.load(), 1);
    EXPECT_EQ(r.stats.size(), b->graph.nodes.size());
  }
}

TEST_F(Evaluator, BudgetThatFitsEveryOpLetsThemRunSideBySide) {
  auto b = build(kBudgetOps);
  for (uint64_t budget : {uint64_t(4096), uint64_t(1) << 40}) {
    tracker().reset();
    EvalResult r = run_budget(b->graph, b->nodes({"j"}), 2, budget);
    ASSERT_TRUE(r.errors.empty()) << describe(r);
    ASSERT_EQ(r.roots.size(), 1u);
    EXPECT_EQ(first_channel(r.roots[0]), 210);
    EXPECT_LE(r.peak_bytes, budget);
  }
}

TEST_F(Evaluator, OpWhoseEstimateCannotFitAloneFailsNamingTheBudget) {
  auto b = build(kBudgetOps);
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    tracker().reset();
    EvalResult r = run_budget(b->graph, b->nodes({"j"}), threads, 500);
    ASSERT_EQ(r.errors.size(), 1u) << describe(r);
    EXPECT_EQ(r.errors[0].node, b->node("s1"));  // the first of the ready ones
    EXPECT_NE(r.errors[0].message.find("--max-memory"), std::string::npos) << describe(r);
    EXPECT_NE(r.errors[0].message.find("MiB"), std::string::npos) << describe(r);
    EXPECT_TRUE(r.roots.empty());
    EXPECT_TRUE(ran_ids().empty());  // refused before it ran
  }
}

TEST_F(Evaluator, ResultOverTheBudgetFailsTheEvaluation) {
  // test.source declares no estimate (its default, the largest input, is 0),
  // so the 2 KiB result is only seen once made.
  auto b = build(R"([
    {"id": "big", "op": "test.source", "params": {"value": 1, "side": 16}},
    {"id": "i", "op": "test.inplace", "in": ["big"]}
  ])");
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    tracker().reset();
    EvalResult r = run_budget(b->graph, b->nodes({"i"}), threads, 1024);
    ASSERT_EQ(r.errors.size(), 1u) << describe(r);
    EXPECT_EQ(r.errors[0].node, b->node("big"));
    EXPECT_NE(r.errors[0].message.find("--max-memory"), std::string::npos) << describe(r);
    EXPECT_TRUE(r.roots.empty());
    EXPECT_EQ(ran_ids(), std::set<std::string>{"big"});  // nothing downstream started
  }
}

// ---------------------------------------------------------------------------
// Hashes.

const char* kHashOps = R"([
  {"id": "a", "op": "test.source", "params": {"value": %A%}},
  {"id": "b", "op": "test.source", "params": {"value": 2}},
  {"id": "c", "op": "test.add", "in": ["a"], "params": {"bias": %BIAS%}},
  {"id": "d", "op": "test.add", "in": ["c", "b"]},
  {"id": "u", "op": "test.source", "params": {"value": 9}},
  {"id": "v", "op": "test.inplace", "in": ["u"]}
])";

std::string hash_ops(int a, int bias) {
  std::string s = kHashOps;
  s.replace(s.find("%A%"), 3, std::to_string(a));
  s.replace(s.find("%BIAS%"), 6, std::to_string(bias));
  return s;
}

TEST_F(Evaluator, SameProjectGivesTheSameHashes) {
  auto b1 = build(hash_ops(1, 0));
  auto b2 = build(hash_ops(1, 0));
  ASSERT_EQ(b1->graph.nodes.size(), b2->graph.nodes.size());
  std::set<Hash128> distinct;
  for (const char* id : {"a", "b", "c", "d", "u", "v"}) {
    EXPECT_EQ(b1->hash(id), b2->hash(id)) << id;
    distinct.insert(b1->hash(id));
  }
  EXPECT_EQ(distinct.size(), 6u);
  // A parameter spelled as its default hashes like the default.
  auto b3 = build(R"([
    {"id": "a", "op": "test.source", "params": {"value": 1, "side": 1}},
    {"id": "b", "op": "test.source", "params": {"value": 2}},
    {"id": "c", "op": "test.add", "in": ["a"]},
    {"id": "d", "op": "test.add", "in": ["c", "b"]}
  ])");
  for (const char* id : {"a", "b", "c", "d"}) EXPECT_EQ(b1->hash(id), b3->hash(id)) << id;
}

TEST_F(Evaluator, ParameterChangeRehashesTheNodeAndItsDownstreamOnly) {
  auto base = build(hash_ops(1, 0));
  auto changed_source = build(hash_ops(3, 0));
  for (const char* id : {"a", "c", "d"}) EXPECT_NE(base->hash(id), changed_source->hash(id)) << id;
  for (const char* id : {"b", "u", "v"}) EXPECT_EQ(base->hash(id), changed_source->hash(id)) << id;

  auto changed_middle = build(hash_ops(1, 5));
  for (const char* id : {"c", "d"}) EXPECT_NE(base->hash(id), changed_middle->hash(id)) << id;
  for (const char* id : {"a", "b", "u", "v"})
    EXPECT_EQ(base->hash(id), changed_middle->hash(id)) << id;
}

TEST_F(Evaluator, HashDependsOnInputOrderAndNamesButNotIds) {
  auto b = build(R"([
    {"id": "a", "op": "test.source", "params": {"value": 1}},
    {"id": "b", "op": "test.source", "params": {"value": 2}},
    {"id": "ab", "op": "test.add", "in": ["a", "b"]},
    {"id": "ba", "op": "test.add", "in": ["b", "a"]},
    {"id": "nx", "op": "test.named", "in": {"x": "a"}},
    {"id": "ny", "op": "test.named", "in": {"y": "a"}},
    {"id": "nxy", "op": "test.named", "in": {"x": "a", "y": "b"}},
    {"id": "nyx", "op": "test.named", "in": {"x": "b", "y": "a"}},
    {"id": "a2", "op": "test.source", "params": {"value": 1}},
    {"id": "ab2", "op": "test.add", "in": ["a2", "b"]}
  ])");
  EXPECT_NE(b->hash("ab"), b->hash("ba"));
  EXPECT_NE(b->hash("nx"), b->hash("ny"));
  EXPECT_NE(b->hash("nxy"), b->hash("nyx"));
  // The same computation under other ids is the same content.
  EXPECT_EQ(b->hash("a"), b->hash("a2"));
  EXPECT_EQ(b->hash("ab"), b->hash("ab2"));
  // Sums commute, so the values agree even though the hashes do not.
  Traced t = run(b->graph, b->nodes({"ab", "ba", "nxy", "nyx"}), 2);
  ASSERT_TRUE(t.result.errors.empty()) << describe(t.result);
  ASSERT_EQ(t.result.roots.size(), 4u);
  for (const Value& v : t.result.roots) EXPECT_EQ(first_channel(v), 3);
}

}  // namespace
}  // namespace kiln
