// The operator registry: every op declares its name, version, typed inputs,
// output and parameters in one registration beside its implementation.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "baker/graph/value.h"

namespace kiln {

class OpContext;

enum class ParamType { Int, Float, Bool, String, Enum, Color, Vec2, Vec3, File };

// The name used in project files, `kiln ops` and errors.
const char* param_type_name(ParamType t);

struct ParamSpec {
  std::string name;
  ParamType type = ParamType::Float;
  nlohmann::json default_value;  // already valid for the type
  std::optional<double> min;     // Int, Float; per component for Color, Vec2, Vec3
  std::optional<double> max;
  std::vector<std::string> values;  // Enum
  std::string doc;

  static ParamSpec Integer(std::string name, int def, int min, int max, std::string doc);
  static ParamSpec Real(std::string name, double def, double min, double max, std::string doc);
  static ParamSpec Boolean(std::string name, bool def, std::string doc);
  static ParamSpec Text(std::string name, std::string def, std::string doc);
  static ParamSpec Choice(std::string name, std::vector<std::string> values, std::string def,
                          std::string doc);
  // RGBA in [0, 1]; colours are given as sRGB-encoded values.
  static ParamSpec Rgba(std::string name, glm::vec4 def, std::string doc);
  static ParamSpec Vector2(std::string name, glm::vec2 def, double min, double max,
                           std::string doc);
  static ParamSpec Vector3(std::string name, glm::vec3 def, double min, double max,
                           std::string doc);
  // A path relative to the project file that names the op.
  static ParamSpec Path(std::string name, std::string def, std::string doc);
};

struct InputSpec {
  std::string name;
  ValueType type = ValueType::texture;
  bool variadic = false;  // last input only: takes any number >= 1 (0 when optional)
  bool optional = false;
};

using OpRun = std::function<Value(OpContext&)>;

// Bytes an op's result will hold, from its parameters (validated, defaults
// filled in) and the bytes of its inputs' results: what the evaluator
// charges an op against --max-memory before starting it (EvalOptions).
using OpEstimate =
    std::function<uint64_t(const nlohmann::json& params, std::span<const uint64_t> input_bytes)>;

// The default estimate: the largest input. Most ops transform an input into
// a result of about its size; generators (no inputs) estimate 0 unless they
// declare their own.
uint64_t largest_input_estimate(const nlohmann::json& params,
                                std::span<const uint64_t> input_bytes);

struct OpSpec {
  std::string name;  // "texture.perlin"
  int version = 1;   // bump whenever the output for the same inputs changes
  std::string doc;   // one line
  std::vector<InputSpec> inputs;
  ValueType output = ValueType::texture;
  std::vector<ParamSpec> params;
  OpRun run;
  // Null: largest_input_estimate. Ops whose result size follows from their
  // parameters (a texture's width and height) say so here.
  OpEstimate estimate;

  const ParamSpec* find_param(std::string_view name) const;
  // Index into `inputs`, or -1.
  int find_input(std::string_view name) const;
};

class Registry {
 public:
  // The registry every op file registers into at static-initialisation time.
  static Registry& global();

  // Adds an op; aborts with a message on a duplicate name (a programming error).
  void add(OpSpec spec);
  const OpSpec* find(std::string_view name) const;
  // All ops sorted by name.
  std::vector<const OpSpec*> all() const;

 private:
  std::vector<OpSpec> ops_;
};

// Registers an op at static-initialisation time:
//   static const kiln::OpRegistration reg{make_spec()};
struct OpRegistration {
  explicit OpRegistration(OpSpec spec) { Registry::global().add(std::move(spec)); }
};

// JSON description of every op, as `kiln ops --json` prints it.
nlohmann::json registry_json(const Registry& reg);

// Markdown reference of every op, as `kiln ops --markdown` prints it.
std::string registry_markdown(const Registry& reg);

}  // namespace kiln
