#include "baker/ops/op_context.h"

#include "baker/ops/registry.h"
#include "formats/io/read_file.h"

namespace kiln {

glm::vec2 OpContext::param_vec2(const char* name) const {
  const auto& a = params_.at(name);
  return {a.at(0).get<float>(), a.at(1).get<float>()};
}

glm::vec3 OpContext::param_vec3(const char* name) const {
  const auto& a = params_.at(name);
  return {a.at(0).get<float>(), a.at(1).get<float>(), a.at(2).get<float>()};
}

glm::vec4 OpContext::param_color(const char* name) const {
  const auto& a = params_.at(name);
  return {a.at(0).get<float>(), a.at(1).get<float>(), a.at(2).get<float>(), a.at(3).get<float>()};
}

std::filesystem::path OpContext::param_file(const char* name) const {
  if (auto it = files_.find(name); it != files_.end()) return it->second;
  const std::string written = params_.at(name).get<std::string>();
  try {
    return scope_.resolve(dir_, written);
  } catch (const PathError& e) {
    throw OpError(name, "file " + in_quotes(written) + ": " + e.what());
  }
}

void OpContext::log(std::string message, std::string param) {
  log_.push_back({std::move(param), std::move(message)});
}

int OpContext::input_index(std::string_view name) const {
  for (size_t i = 0; i < inputs_.count(); ++i)
    if (inputs_.name(i) == name) return int(i);
  return -1;
}

}  // namespace kiln
