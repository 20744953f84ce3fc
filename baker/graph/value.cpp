#include "baker/graph/value.h"

namespace kiln {

const char* value_type_name(ValueType t) {
  switch (t) {
    case ValueType::texture:
      return "texture";
    case ValueType::mesh:
      return "mesh";
    case ValueType::material:
      return "material";
  }
  return "?";
}

ValueType value_type(const Value& v) {
  return static_cast<ValueType>(v.index());
}

size_t value_bytes(const Value& v) {
  return std::visit([](const auto& p) -> size_t { return p ? p->bytes() : 0; }, v);
}

Value clone_value(const Value& v) {
  return std::visit(
      [](const auto& p) -> Value {
        using T = typename std::decay_t<decltype(p)>::element_type;
        return std::make_shared<T>(*p);
      },
      v);
}

}  // namespace kiln
