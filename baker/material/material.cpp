#include "baker/material/material.h"

namespace kiln {

Material::AlphaMode resolved_alpha_mode(const Material& m) {
  if (m.alpha_mode != Material::AlphaMode::auto_) return m.alpha_mode;
  if (m.base_color_factor.a < 1.0f) return Material::AlphaMode::blend;
  if (m.base_color) {
    // 16-bit alpha that rounds to 255 at 8 bits counts as opaque.
    const std::vector<uint16_t>& px = m.base_color.texture->rgba;
    for (size_t i = 3; i < px.size(); i += 4)
      if (px[i] < 65535 - 128) return Material::AlphaMode::blend;
  }
  return Material::AlphaMode::opaque;
}

const char* alpha_mode_name(Material::AlphaMode mode) {
  switch (mode) {
    case Material::AlphaMode::mask:
      return "MASK";
    case Material::AlphaMode::blend:
      return "BLEND";
    default:
      return "OPAQUE";
  }
}

}  // namespace kiln
