// JSON Schema (draft 2020-12) of project files, generated from the registry
// so that editors validate and complete ops and their parameters.
#pragma once

#include <nlohmann/json.hpp>

#include "baker/ops/registry.h"

namespace kiln {

nlohmann::json project_schema(const Registry& registry);

}  // namespace kiln
