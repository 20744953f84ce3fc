// Splitting a run's exports into N shares for `kiln bake --shard K/N`, so
// that N machines can fill a shared cache at once (docs/ci.md).
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "baker/graph/graph.h"

namespace kiln {

// Share K (1-based) of N.
struct ShardSpec {
  size_t index = 1;
  size_t count = 1;
};

// "K/N" with 1 <= K <= N <= kMaxShards; nothing for anything else.
inline constexpr size_t kMaxShards = 4096;
std::optional<ShardSpec> parse_shard(std::string_view text);

// Run times of ops by (project name, op id), in milliseconds, as earlier bake
// reports recorded them.
using OpCosts = std::map<std::pair<std::string, std::string>, double>;

// Reads `kiln bake --report` files into `costs`: each op that ran (not
// loaded from the cache) gives its time; an op in several reports keeps the
// largest. Throws std::runtime_error naming the file when one cannot be read
// or is not such a report.
void read_op_costs(const std::filesystem::path& report, OpCosts& costs);

// One export of one project of the run, with what it costs to bake.
struct ShardUnit {
  size_t project = 0;  // index into the run's projects
  size_t export_index = 0;
  double cost = 0.0;
};

// What baking export `export_index` of `graph` costs: the sum over the ops it
// needs (its mesh or texture, its materials and everything upstream) of each
// op's recorded time, or `unknown_cost` for an op without one.
double export_cost(const Graph& graph, const std::string& project_name, size_t export_index,
                   const OpCosts& costs, double unknown_cost);

// The cost given to ops no report covers: the mean of the recorded ones, or
// 1 when there are none (every op then counts the same).
double unknown_op_cost(const OpCosts& costs);

// Deals the units to `count` shares, largest cost first (ties in run order),
// each to the share with the least cost so far (ties to the lowest index),
// and returns the units of share `index` (1-based) in run order. The same
// units and costs give the same shares on every machine.
std::vector<ShardUnit> shard_units(const std::vector<ShardUnit>& units, ShardSpec shard);

// For each of a run's projects, the exports (indices, ascending) that share
// `shard` bakes, by shard_units over every export of every project, costed by
// export_cost. A project that does not load or check gets none here (its
// bake then reports why).
std::vector<std::vector<size_t>> plan_shard(const std::vector<std::filesystem::path>& projects,
                                            const LoadOptions& load, ShardSpec shard,
                                            const OpCosts& costs);

}  // namespace kiln
