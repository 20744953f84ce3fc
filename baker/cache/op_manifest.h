// What an op looked like when it last ran, kept in the cache so that
// `kiln explain` can say why it would run again.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "baker/graph/graph.h"

namespace kiln {

// The cache key of the manifest of op `op_id` of the project file `project`
// (made absolute): one per op of each project, replaced by every bake.
Hash128 op_manifest_key(const std::filesystem::path& project, const std::string& op_id);

// {"op", "version", "params", "inputs": [{"name", "id", "hash"}], "hash"} of
// node `n`.
nlohmann::json op_manifest(const Graph& graph, size_t n);

// Why node `n` differs from the manifest of its last run, one sentence per
// reason: op or version changed, each parameter that changed (by JSON
// pointer, with old and new values), each input that changed or was rebound,
// else that an imported file's content changed. Empty when the hashes match.
std::vector<std::string> op_changes(const Graph& graph, size_t n, const nlohmann::json& manifest);

}  // namespace kiln
