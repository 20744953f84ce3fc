#include "baker/bake/shard.h"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <numeric>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "formats/project/project_file.h"

namespace kiln {

namespace {

std::optional<size_t> parse_count(std::string_view text) {
  size_t v = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || text.empty()) return std::nullopt;
  return v;
}

}  // namespace

std::optional<ShardSpec> parse_shard(std::string_view text) {
  const size_t slash = text.find('/');
  if (slash == std::string_view::npos) return std::nullopt;
  std::optional<size_t> k = parse_count(text.substr(0, slash));
  std::optional<size_t> n = parse_count(text.substr(slash + 1));
  if (!k || !n || *k < 1 || *k > *n || *n > kMaxShards) return std::nullopt;
  return ShardSpec{*k, *n};
}

void read_op_costs(const std::filesystem::path& report, OpCosts& costs) {
  std::ifstream in(report, std::ios::binary);
  if (!in) throw std::runtime_error(report.string() + ": cannot read the report");
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("kiln_report"))
    throw std::runtime_error(report.string() + ": not a kiln bake report (--report)");
  try {
    for (const nlohmann::json& project : j.at("projects")) {
      const std::string name = project.at("name").get<std::string>();
      for (const nlohmann::json& op : project.at("ops")) {
        if (op.at("cached").get<bool>()) continue;  // a load, not what the op costs
        const double ms = op.at("ms").get<double>();
        if (!(ms >= 0.0)) continue;
        double& slot = costs[{name, op.at("id").get<std::string>()}];
        slot = std::max(slot, ms);
      }
    }
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(report.string() + ": not a kiln bake report: " + e.what());
  }
}

double unknown_op_cost(const OpCosts& costs) {
  if (costs.empty()) return 1.0;
  double sum = 0.0;
  for (const auto& [key, ms] : costs) sum += ms;
  return sum / double(costs.size());
}

double export_cost(const Graph& graph, const std::string& project_name, size_t export_index,
                   const OpCosts& costs, double unknown_cost) {
  const ResolvedExport& x = graph.exports.at(export_index);
  std::vector<bool> needed(graph.nodes.size(), false);
  needed[x.node] = true;
  for (size_t m : x.materials) needed[m] = true;
  double cost = 0.0;
  // Nodes are in dependency order, so one backward sweep finds the cone.
  for (size_t n = graph.nodes.size(); n-- > 0;) {
    if (!needed[n]) continue;
    for (size_t in : graph.nodes[n].inputs) needed[in] = true;
    auto it = costs.find({project_name, graph.nodes[n].id});
    cost += it != costs.end() ? it->second : unknown_cost;
  }
  return cost;
}

std::vector<ShardUnit> shard_units(const std::vector<ShardUnit>& units, ShardSpec shard) {
  std::vector<size_t> order(units.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return units[a].cost > units[b].cost; });
  std::vector<double> load(shard.count, 0.0);
  std::vector<size_t> owner(units.size());
  for (size_t u : order) {
    const size_t least = size_t(std::min_element(load.begin(), load.end()) - load.begin());
    owner[u] = least;
    load[least] += units[u].cost;
  }
  std::vector<ShardUnit> mine;
  for (size_t u = 0; u < units.size(); ++u)
    if (owner[u] == shard.index - 1) mine.push_back(units[u]);
  return mine;
}

std::vector<std::vector<size_t>> plan_shard(const std::vector<std::filesystem::path>& projects,
                                            const LoadOptions& load, ShardSpec shard,
                                            const OpCosts& costs) {
  const double unknown = unknown_op_cost(costs);
  std::vector<ShardUnit> units;
  for (size_t p = 0; p < projects.size(); ++p) {
    Diagnostics diags;
    Project project = load_project(projects[p], diags, load);
    if (diags.has_errors()) continue;
    Graph graph = build_graph(project, Registry::global(), diags);
    if (diags.has_errors()) continue;
    for (size_t x = 0; x < graph.exports.size(); ++x)
      units.push_back({p, x, export_cost(graph, project.name, x, costs, unknown)});
  }
  std::vector<std::vector<size_t>> plan(projects.size());
  for (const ShardUnit& u : shard_units(units, shard)) plan[u.project].push_back(u.export_index);
  return plan;
}

}  // namespace kiln
