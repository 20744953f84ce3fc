#include "baker/material/material.h"

#include <algorithm>

namespace kiln {

std::array<MaterialSlot, 5> texture_slots(const Material& m) {
  return {{{"base_color", &m.base_color},
           {"metallic_roughness", &m.metallic_roughness},
           {"normal", &m.normal},
           {"occlusion", &m.occlusion},
           {"emissive", &m.emissive}}};
}

AlphaRange base_color_alpha_range(const Material& m) {
  const float factor = m.base_color_factor.a;
  if (!m.base_color || m.base_color.texture->rgba.empty()) return {factor, factor};
  // 16-bit alpha rounded to 8 bits as the PNG and pack writers round it, so
  // a texel that stores 255 counts as opaque.
  uint32_t lo = 255, hi = 0;
  const std::vector<uint16_t>& px = m.base_color.texture->rgba;
  for (size_t i = 3; i < px.size(); i += 4) {
    const uint32_t a8 = (uint32_t(px[i]) * 255u + 32767u) / 65535u;
    lo = std::min(lo, a8);
    hi = std::max(hi, a8);
  }
  return {factor * float(lo) / 255.0f, factor * float(hi) / 255.0f};
}

Material::AlphaMode resolved_alpha_mode(const Material& m) {
  if (m.alpha_mode != Material::AlphaMode::auto_) return m.alpha_mode;
  return base_color_alpha_range(m).lowest < 1.0f ? Material::AlphaMode::blend
                                                 : Material::AlphaMode::opaque;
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
