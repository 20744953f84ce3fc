// What flows along the graph's links: a texture, a mesh or a material.
#pragma once

#include <memory>
#include <string>
#include <variant>

#include "baker/material/material.h"
#include "baker/mesh/mesh.h"
#include "baker/texture/texture.h"

namespace kiln {

enum class ValueType { texture, mesh, material };

// The name used in project files, `kiln ops` and errors.
const char* value_type_name(ValueType t);

// A result held by the evaluator. Exactly one alternative is set.
using Value =
    std::variant<std::shared_ptr<Texture>, std::shared_ptr<Mesh>, std::shared_ptr<Material>>;

ValueType value_type(const Value& v);

// Memory held by the value (for reports and limits).
size_t value_bytes(const Value& v);

// A deep copy (textures a material refers to stay shared).
Value clone_value(const Value& v);

}  // namespace kiln
