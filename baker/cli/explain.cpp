#include "baker/cli/explain.h"

#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "baker/bake/bake.h"
#include "baker/cache/local_cache.h"
#include "baker/cache/op_manifest.h"
#include "baker/cache/result_store.h"

namespace kiln {

int run_explain(const ExplainArgs& a) {
  Diagnostics diags;
  Graph graph;
  const bool ok = check_project(a.project, load_options(a.input), diags, &graph);
  diags.sort();
  for (const Diagnostic& d : diags.all()) fmt::print(stderr, "{}\n", d.format());
  if (!ok) return 1;
  const BakeCaches caches(cache_settings(a.cache), print_cache_warning);
  if (!caches.local()) {
    fmt::print(stderr,
               "kiln: error: explain needs the cache; --no-cache leaves nothing to explain\n");
    return 2;
  }
  const LocalCache& cache = *caches.local();
  // A result only the remote cache holds is fetched to the local one, where
  // the bake that follows finds it.
  auto stored = [&](const Hash128& hash) {
    return has_stored_result(cache, hash) ||
           (caches.remote() && fetch_stored_result(*caches.store(), hash));
  };

  // The evaluator's plan, by existence of entries instead of loads: a node
  // found in the cache needs nothing, so its inputs are needed only when
  // another node that runs reads them.
  const size_t n_nodes = graph.nodes.size();
  std::vector<char> needed(n_nodes, 0), cached(n_nodes, 0), reached(n_nodes, 0);
  for (size_t r : bake_roots(graph)) needed[r] = reached[r] = 1;
  for (size_t n = n_nodes; n-- > 0;) {
    if (reached[n])
      for (size_t in : graph.nodes[n].inputs) reached[in] = 1;
    if (!needed[n]) continue;
    cached[n] = stored(graph.nodes[n].hash);
    if (cached[n]) continue;
    for (size_t in : graph.nodes[n].inputs) needed[in] = 1;
  }

  nlohmann::json out = nlohmann::json::array();
  size_t runs = 0, loads = 0;
  for (size_t n = 0; n < n_nodes; ++n) {
    if (!reached[n]) continue;  // no export needs it: a bake never looks at it
    const GraphNode& node = graph.nodes[n];
    nlohmann::json j{{"id", node.id}, {"op", node.spec->name}, {"hash", node.hash.hex()}};
    std::vector<std::string> why;
    if (!needed[n]) {
      j["status"] = "skipped";
      why.push_back("every op that reads it is cached");
    } else if (cached[n]) {
      j["status"] = "cached";
      ++loads;
    } else {
      j["status"] = "runs";
      ++runs;
      const std::optional<std::vector<uint8_t>> bytes =
          caches.local()->get("manifest", op_manifest_key(a.project, node.id));
      nlohmann::json manifest;
      if (bytes) manifest = nlohmann::json::parse(bytes->begin(), bytes->end(), nullptr, false);
      if (!bytes || !manifest.is_object())
        why.push_back("not baked before with this cache");
      else if (manifest.value("hash", "") == node.hash.hex())
        why.push_back("its result is no longer in the cache (evicted or removed)");
      else
        why = op_changes(graph, n, manifest);
    }
    j["why"] = why;
    out.push_back(j);
  }

  if (a.json) {
    std::cout << nlohmann::json{{"project", a.project}, {"ops", out}}.dump(2) << "\n";
    return 0;
  }
  for (const nlohmann::json& j : out) {
    const std::string status = j["status"];
    std::string line = fmt::format("{:<8} {} ({})", status, j["id"].get<std::string>(),
                                   j["op"].get<std::string>());
    const auto& why = j["why"];
    for (size_t i = 0; i < why.size(); ++i)
      line += (i == 0 ? ": " : "; ") + why[i].get<std::string>();
    std::cout << line << "\n";
  }
  std::cout << fmt::format("{}: {} op{} would run, {} would be loaded from {}\n", a.project, runs,
                           runs == 1 ? "" : "s", loads, cache.dir().string());
  return 0;
}

}  // namespace kiln
