#include "baker/cache/op_manifest.h"

#include <fmt/format.h>

namespace kiln {

namespace {

// Short text of a JSON value for a sentence: long arrays and strings cut.
std::string brief(const nlohmann::json& v) {
  std::string s = v.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

}  // namespace

Hash128 op_manifest_key(const std::filesystem::path& project, const std::string& op_id) {
  Hasher h;
  h.add("kiln op manifest 1");
  h.add(std::filesystem::absolute(project).lexically_normal().string());
  h.add(uint64_t(op_id.size()));
  h.add(op_id);
  return h.finish();
}

nlohmann::json op_manifest(const Graph& graph, size_t n) {
  const GraphNode& node = graph.nodes[n];
  nlohmann::json inputs = nlohmann::json::array();
  for (size_t i = 0; i < node.inputs.size(); ++i) {
    const GraphNode& in = graph.nodes[node.inputs[i]];
    inputs.push_back({{"name", node.input_names[i]}, {"id", in.id}, {"hash", in.hash.hex()}});
  }
  return {{"op", node.spec->name},
          {"version", node.spec->version},
          {"params", node.params},
          {"inputs", inputs},
          {"hash", node.hash.hex()}};
}

std::vector<std::string> op_changes(const Graph& graph, size_t n, const nlohmann::json& before) {
  std::vector<std::string> why;
  const nlohmann::json now = op_manifest(graph, n);
  if (before.value("hash", "") == now["hash"]) return why;
  if (before.value("op", "") != now["op"]) {
    why.push_back(fmt::format("the op changed from {} to {}", before.value("op", "?"),
                              now["op"].get<std::string>()));
    return why;
  }
  if (before.value("version", 0) != now["version"])
    why.push_back(fmt::format("{} went from version {} to {}", now["op"].get<std::string>(),
                              before.value("version", 0), now["version"].get<int>()));
  const nlohmann::json old_params = before.value("params", nlohmann::json::object());
  for (const auto& [name, value] : now["params"].items()) {
    auto it = old_params.find(name);
    if (it == old_params.end())
      why.push_back(fmt::format("parameter /params/{} is new ({})", name, brief(value)));
    else if (*it != value)
      why.push_back(
          fmt::format("parameter /params/{} changed: {} -> {}", name, brief(*it), brief(value)));
  }
  const nlohmann::json old_inputs = before.value("inputs", nlohmann::json::array());
  const nlohmann::json& inputs = now["inputs"];
  for (size_t i = 0; i < inputs.size(); ++i) {
    const std::string name = inputs[i]["name"];
    const std::string id = inputs[i]["id"];
    if (i >= old_inputs.size() || old_inputs[i].value("name", "") != name ||
        old_inputs[i].value("id", "") != id)
      why.push_back(fmt::format("input '{}' is now op '{}'", name, id));
    else if (old_inputs[i].value("hash", "") != inputs[i]["hash"])
      why.push_back(fmt::format("input '{}' (op '{}') changed", name, id));
  }
  if (old_inputs.size() > inputs.size())
    why.push_back(fmt::format("{} input{} fewer", old_inputs.size() - inputs.size(),
                              old_inputs.size() - inputs.size() == 1 ? "" : "s"));
  if (why.empty()) why.push_back("a file it reads changed");
  return why;
}

}  // namespace kiln
