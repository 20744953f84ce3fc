#include "baker/ops/registry.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>

#include <fmt/format.h>

namespace kiln {

const char* param_type_name(ParamType t) {
  switch (t) {
    case ParamType::Int:
      return "int";
    case ParamType::Float:
      return "float";
    case ParamType::Bool:
      return "bool";
    case ParamType::String:
      return "string";
    case ParamType::Enum:
      return "enum";
    case ParamType::Color:
      return "color";
    case ParamType::Vec2:
      return "vec2";
    case ParamType::Vec3:
      return "vec3";
    case ParamType::File:
      return "file";
  }
  return "?";
}

ParamSpec ParamSpec::Integer(std::string name, int def, int min, int max, std::string doc) {
  return {std::move(name), ParamType::Int, def, min, max, {}, std::move(doc)};
}
ParamSpec ParamSpec::Real(std::string name, double def, double min, double max, std::string doc) {
  return {std::move(name), ParamType::Float, def, min, max, {}, std::move(doc)};
}
ParamSpec ParamSpec::Boolean(std::string name, bool def, std::string doc) {
  return {std::move(name), ParamType::Bool, def, {}, {}, {}, std::move(doc)};
}
ParamSpec ParamSpec::Text(std::string name, std::string def, std::string doc) {
  return {std::move(name), ParamType::String, std::move(def), {}, {}, {}, std::move(doc)};
}
ParamSpec ParamSpec::Choice(std::string name, std::vector<std::string> values, std::string def,
                            std::string doc) {
  return {std::move(name),   ParamType::Enum, std::move(def), {}, {},
          std::move(values), std::move(doc)};
}
ParamSpec ParamSpec::Rgba(std::string name, glm::vec4 def, std::string doc) {
  return {
      std::move(name), ParamType::Color, nlohmann::json{def.r, def.g, def.b, def.a}, 0.0, 1.0, {},
      std::move(doc)};
}
ParamSpec ParamSpec::Vector2(std::string name, glm::vec2 def, double min, double max,
                             std::string doc) {
  return {std::move(name), ParamType::Vec2, nlohmann::json{def.x, def.y}, min, max, {},
          std::move(doc)};
}
ParamSpec ParamSpec::Vector3(std::string name, glm::vec3 def, double min, double max,
                             std::string doc) {
  return {std::move(name), ParamType::Vec3, nlohmann::json{def.x, def.y, def.z}, min, max, {},
          std::move(doc)};
}
ParamSpec ParamSpec::Path(std::string name, std::string def, std::string doc) {
  return {std::move(name), ParamType::File, std::move(def), {}, {}, {}, std::move(doc)};
}

uint64_t largest_input_estimate(const nlohmann::json&, std::span<const uint64_t> input_bytes) {
  uint64_t most = 0;
  for (uint64_t b : input_bytes) most = std::max(most, b);
  return most;
}

const ParamSpec* OpSpec::find_param(std::string_view n) const {
  for (const ParamSpec& p : params)
    if (p.name == n) return &p;
  return nullptr;
}

int OpSpec::find_input(std::string_view n) const {
  for (size_t i = 0; i < inputs.size(); ++i)
    if (inputs[i].name == n) return int(i);
  return -1;
}

Registry& Registry::global() {
  static Registry registry;
  return registry;
}

void Registry::add(OpSpec spec) {
  if (find(spec.name)) {
    std::fprintf(stderr, "kiln: op '%s' registered twice\n", spec.name.c_str());
    std::abort();
  }
  ops_.push_back(std::move(spec));
}

const OpSpec* Registry::find(std::string_view name) const {
  for (const OpSpec& s : ops_)
    if (s.name == name) return &s;
  return nullptr;
}

std::vector<const OpSpec*> Registry::all() const {
  std::vector<const OpSpec*> out;
  for (const OpSpec& s : ops_) out.push_back(&s);
  std::sort(out.begin(), out.end(), [](auto* a, auto* b) { return a->name < b->name; });
  return out;
}

nlohmann::json registry_json(const Registry& reg) {
  nlohmann::json ops = nlohmann::json::array();
  for (const OpSpec* s : reg.all()) {
    nlohmann::json op;
    op["name"] = s->name;
    op["version"] = s->version;
    op["doc"] = s->doc;
    op["output"] = value_type_name(s->output);
    op["inputs"] = nlohmann::json::array();
    for (const InputSpec& in : s->inputs) {
      nlohmann::json j{{"name", in.name}, {"type", value_type_name(in.type)}};
      if (in.variadic) j["variadic"] = true;
      if (in.optional) j["optional"] = true;
      op["inputs"].push_back(j);
    }
    op["params"] = nlohmann::json::array();
    for (const ParamSpec& p : s->params) {
      nlohmann::json j{{"name", p.name},
                       {"type", param_type_name(p.type)},
                       {"default", p.default_value},
                       {"doc", p.doc}};
      if (p.min)
        j["min"] =
            p.type == ParamType::Int ? nlohmann::json(int64_t(*p.min)) : nlohmann::json(*p.min);
      if (p.max)
        j["max"] =
            p.type == ParamType::Int ? nlohmann::json(int64_t(*p.max)) : nlohmann::json(*p.max);
      if (!p.values.empty()) j["values"] = p.values;
      op["params"].push_back(j);
    }
    ops.push_back(op);
  }
  return ops;
}

std::string registry_markdown(const Registry& reg) {
  std::string md = "# kiln operator reference\n\nGenerated by `kiln ops --markdown`.\n";
  for (const OpSpec* s : reg.all()) {
    md += fmt::format("\n## `{}` (version {})\n\n{}\n\nOutput: `{}`.\n", s->name, s->version,
                      s->doc, value_type_name(s->output));
    if (!s->inputs.empty()) {
      md += "\n| input | type | notes |\n|---|---|---|\n";
      for (const InputSpec& in : s->inputs) {
        std::string notes;
        if (in.variadic) notes += "any number";
        if (in.optional) notes += notes.empty() ? "optional" : ", optional";
        md += fmt::format("| `{}` | {} | {} |\n", in.name, value_type_name(in.type), notes);
      }
    }
    if (!s->params.empty()) {
      md += "\n| parameter | type | default | range | description |\n|---|---|---|---|---|\n";
      for (const ParamSpec& p : s->params) {
        std::string range;
        if (!p.values.empty()) {
          for (size_t i = 0; i < p.values.size(); ++i) range += (i ? ", " : "") + p.values[i];
        } else if (p.min && p.max) {
          if (p.type == ParamType::Int)
            range = fmt::format("{} .. {}", int64_t(*p.min), int64_t(*p.max));
          else
            range = fmt::format("{} .. {}", *p.min, *p.max);
        }
        md += fmt::format("| `{}` | {} | `{}` | {} | {} |\n", p.name, param_type_name(p.type),
                          p.default_value.dump(), range, p.doc);
      }
    }
  }
  return md;
}

}  // namespace kiln
