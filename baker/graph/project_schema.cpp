#include "baker/graph/project_schema.h"

#include "baker/graph/graph.h"
#include "formats/pack/pack_level.h"
#include "formats/project/project_file.h"
#include "packer/surface_attributes.h"

namespace kiln {

using nlohmann::json;

namespace {

json surface_attribute_list() {
  json names = json::array();
  for (const SurfaceAttribute& a : kSurfaceAttributes) names.push_back(std::string(a.name));
  return names;
}

json number_schema(const ParamSpec& p, const char* type) {
  json s{{"type", type}};
  if (p.min) s["minimum"] = *p.min;
  if (p.max) s["maximum"] = *p.max;
  return s;
}

json param_schema(const ParamSpec& p) {
  json s;
  switch (p.type) {
    case ParamType::Int:
      s = number_schema(p, "integer");
      break;
    case ParamType::Float:
      s = number_schema(p, "number");
      break;
    case ParamType::Bool:
      s = {{"type", "boolean"}};
      break;
    case ParamType::String:
      s = {{"type", "string"}};
      break;
    case ParamType::File:
      s = {{"type", "string"}, {"minLength", 1}};
      break;
    case ParamType::Enum:
      s = {{"enum", p.values}};
      break;
    case ParamType::Vec2:
    case ParamType::Vec3: {
      int n = p.type == ParamType::Vec2 ? 2 : 3;
      // One number stands for every component, as the project reader allows.
      json array{{"type", "array"},
                 {"items", number_schema(p, "number")},
                 {"minItems", n},
                 {"maxItems", n}};
      s = {{"oneOf", {number_schema(p, "number"), array}}};
      break;
    }
    case ParamType::Color:
      s = {{"oneOf",
            {{{"type", "array"},
              {"items", number_schema(p, "number")},
              {"minItems", 3},
              {"maxItems", 4}},
             {{"type", "string"}, {"pattern", "^#([0-9a-fA-F]{6}|[0-9a-fA-F]{8})$"}}}}};
      break;
  }
  s["description"] = p.doc;
  s["default"] = p.default_value;
  return s;
}

json op_schema(const OpSpec& spec) {
  json params{{"type", "object"}, {"additionalProperties", false}, {"properties", json::object()}};
  for (const ParamSpec& p : spec.params) params["properties"][p.name] = param_schema(p);
  json id_list{{"type", "array"}, {"items", {{"type", "string"}}}};
  json named{{"type", "object"}, {"additionalProperties", false}, {"properties", json::object()}};
  for (const InputSpec& in : spec.inputs)
    named["properties"][in.name] =
        in.variadic ? json{{"oneOf", {{{"type", "string"}}, id_list}}} : json{{"type", "string"}};
  json op{{"type", "object"},
          {"description", spec.doc},
          {"required", {"id", "op"}},
          {"additionalProperties", false},
          {"properties",
           {{"id", {{"$ref", "#/$defs/op_id"}}},
            {"op", {{"const", spec.name}}},
            {"in", {{"oneOf", {id_list, named}}}},
            {"params", params}}}};
  return op;
}

}  // namespace

json project_schema(const Registry& registry) {
  json ops_any = json::array();
  json op_names = json::array();
  for (const OpSpec* s : registry.all()) {
    ops_any.push_back(op_schema(*s));
    op_names.push_back(s->name);
  }
  json name{{"type", "string"}, {"pattern", "^[A-Za-z0-9_.-]{1,128}$"}};
  json exp{{"type", "object"},
           {"required", {"name"}},
           {"additionalProperties", false},
           {"oneOf", {{{"required", {"mesh"}}}, {{"required", {"texture"}}}}},
           {"properties",
            {{"name", name},
             {"mesh", {{"type", "string"}, {"description", "id of the mesh op to export"}}},
             {"texture", {{"type", "string"}, {"description", "id of the texture op to export"}}},
             {"materials",
              {{"type", "array"},
               {"items", {{"type", "string"}}},
               {"description", "material op id per material slot"}}},
             {"program", {{"enum", known_programs()}, {"default", "static"}}},
             {"vertex",
              {{"type", "object"},
               {"additionalProperties", false},
               {"description", "vertex layout of the static and dynamic programs"},
               {"properties",
                {{"attributes",
                  {{"type", "array"},
                   {"uniqueItems", true},
                   {"minItems", 1},
                   {"prefixItems", {{{"const", "position"}}}},
                   {"items", {{"enum", surface_attribute_list()}}}}},
                 {"precision",
                  {{"enum", {"compact", "float32"}},
                   {"default", "compact"},
                   {"description", "storage of the attributes not given their own"}}},
                 {"position", {{"enum", {"float32", "unorm16"}}, {"default", "unorm16"}}},
                 {"normal", {{"enum", {"float32", "oct16", "snorm8"}}, {"default", "oct16"}}},
                 {"uv", {{"enum", {"float32", "float16"}}, {"default", "float16"}}},
                 {"color", {{"enum", {"float32", "unorm8"}}, {"default", "unorm8"}}}}}}},
             {"compression",
              {{"enum", {"none", "zstd", "meshopt", "meshopt_zstd", "draco"}},
               {"description", "default meshopt_zstd for static and dynamic, zstd otherwise"}}},
             {"sprites",
              {{"type", "object"},
               {"additionalProperties", false},
               {"description", "quads of the sprites and trees programs"},
               {"properties",
                {{"source", {{"enum", {"vertices", "faces"}}, {"default", "vertices"}}},
                 {"size",
                  {{"type", "number"},
                   {"exclusiveMinimum", 0},
                   {"maximum", 1e6},
                   {"default", 1}}}}}}}}}};
  return {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
          {"title", "kiln project file, format version 1"},
          {"type", "object"},
          {"required", {"kiln", "name"}},
          {"additionalProperties", false},
          {"$defs",
           {{"op_id", {{"type", "string"}, {"pattern", "^[A-Za-z_][A-Za-z0-9_.-]{0,127}$"}}},
            {"op_name", {{"enum", op_names}}}}},
          {"properties",
           {{"kiln", {{"const", kProjectFormatVersion}}},
            {"name", name},
            {"include", {{"type", "array"}, {"items", {{"type", "string"}, {"minLength", 1}}}}},
            {"ops", {{"type", "array"}, {"items", {{"oneOf", ops_any}}}}},
            {"exports", {{"type", "array"}, {"items", exp}}},
            {"pack",
             {{"type", "object"},
              {"additionalProperties", false},
              {"description", "pack settings of the project file being baked"},
              {"properties",
               {{"level",
                 {{"enum", kPackLevelNames},
                  {"default", pack_level_name(PackLevel::Default)},
                  {"description",
                   "zstd effort: fast, default (within a few percent of max), max "
                   "(smallest); kiln bake --pack-level overrides it"}}}}}}}}}};
}

}  // namespace kiln
