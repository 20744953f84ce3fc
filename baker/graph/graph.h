// The checked op graph of a project: every op resolved against the registry,
// parameters validated with defaults filled in, links resolved to node
// indices, nodes in dependency order, and a content hash per node.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "baker/graph/hash.h"
#include "baker/ops/registry.h"
#include "formats/project/project_file.h"

namespace kiln {

// Mesh-preparation programs an export may name.
const std::vector<std::string>& known_programs();

struct GraphNode {
  std::string id;
  const OpSpec* spec = nullptr;
  nlohmann::json params;                 // every declared parameter, canonical form
  std::vector<size_t> inputs;            // producer node per input, in declared order
  std::vector<std::string> input_names;  // declared input name per entry of `inputs`
  std::filesystem::path dir;             // directory of the declaring file (relative paths)
  // Each file parameter's file, resolved through the project's ReadScope
  // (absolute, links followed), by parameter name.
  std::map<std::string, std::filesystem::path> files;
  size_t doc = 0;       // Project::docs index, for messages
  std::string pointer;  // "/ops/3"
  Hash128 hash;         // XXH3-128 of op name, version, params, input hashes
};

struct ResolvedExport {
  ExportDecl decl;                // a copy, so the graph does not depend on the Project living on
  size_t node = 0;                // the mesh or texture node
  std::vector<size_t> materials;  // material node per slot
};

struct Graph {
  std::vector<GraphNode> nodes;  // topological order: inputs before consumers
  std::vector<ResolvedExport> exports;
  ReadScope scope;  // the project's, for files the ops find inside files (glTF buffers)
  Limits limits;    // the project's caps, for the ops and the evaluator
};

// Checks `project` against `registry` and builds its graph. Reports every
// problem (unknown ops and parameters with suggestions, type and range errors,
// dangling links, wrong input counts and types, cycles, bad exports; unused
// ops as warnings). The graph is only meaningful when no error was added.
Graph build_graph(const Project& project, const Registry& registry, Diagnostics& diags);

// Validates one parameter value against its spec and returns its canonical
// form (floats as doubles, colours as 4 components), or sets `error` to
// "expected ..., found ..." and returns null.
nlohmann::json canonical_param(const ParamSpec& spec, const nlohmann::json& value,
                               std::string& error);

}  // namespace kiln
