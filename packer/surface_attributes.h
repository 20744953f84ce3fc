// The vertex attributes of the static and dynamic programs: the one list that
// the project schema, export options, vertex layouts and default layouts
// consult. Header-only, so the project checker needs no link to the packer.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace kiln {

enum class Surface : uint8_t { position, normal, tangent, uv0, uv1, color0 };

struct SurfaceAttribute {
  Surface id;
  std::string_view name;  // the GeoBuffer semantic and the project file's spelling
};

// In default vertex order: a layout without an explicit attribute list
// stores these in this order.
inline constexpr std::array<SurfaceAttribute, 6> kSurfaceAttributes{{
    {Surface::position, "position"},
    {Surface::normal, "normal"},
    {Surface::tangent, "tangent"},
    {Surface::uv0, "uv0"},
    {Surface::uv1, "uv1"},
    {Surface::color0, "color0"},
}};

static_assert([] {
  for (size_t i = 0; i < kSurfaceAttributes.size(); ++i)
    if (size_t(kSurfaceAttributes[i].id) != i) return false;
  return true;
}());

// The attribute called `name`, or nullptr.
constexpr const SurfaceAttribute* find_surface_attribute(std::string_view name) {
  for (const SurfaceAttribute& a : kSurfaceAttributes)
    if (a.name == name) return &a;
  return nullptr;
}

constexpr std::string_view surface_name(Surface id) {
  return kSurfaceAttributes[size_t(id)].name;
}

// "position, normal, tangent, uv0, uv1, color0", for messages.
inline std::string surface_attribute_names() {
  std::string s;
  for (const SurfaceAttribute& a : kSurfaceAttributes)
    s += (s.empty() ? "" : ", ") + std::string(a.name);
  return s;
}

}  // namespace kiln
