// Combining textures of equal size: blend modes and masked blends. All work on
// the stored values (sRGB-encoded for colour maps), not on linear light.
#pragma once

#include "baker/texture/texture.h"

namespace kiln {

// How `top` combines with the accumulated `base`, per channel in [0, 1]. Every
// mode but alpha treats the four channels alike, alpha included.
enum class MergeMode {
  add,         // base + top, clamped
  sub,         // base - top, clamped
  mul,         // base * top
  difference,  // |base - top|
  alpha,       // top over base by top's alpha (straight alpha, Porter-Duff over)
  brightness,  // top below 0.5 darkens (base * 2top), above brightens; 0.5 is neutral
  hardlight,   // top below 0.5 multiplies (2 base top), above screens
  screen,      // 1 - (1 - base)(1 - top)
  min,
  max,
  addsmooth  // base + top - base * top (Direct3D's ADDSMOOTH; the same values as screen)
};

// Combines `top` into `base` in place. Both must have the same size.
void merge_into(Texture& base, const Texture& top, MergeMode mode);

// How `b` enters `a` where the mask is set; m is the mask's red channel.
enum class MaskMode {
  mix,  // a (1 - m) + b m
  add,  // a + b m, clamped
  sub,  // a - b m, clamped
  mul   // a (1 - m + b m): a times b where the mask is white
};

// Combines `b` into `a` in place, weighted per pixel by the red channel of
// `mask` (grey masks have equal channels) on all four channels. All three
// must have the same size.
void mask_into(Texture& a, const Texture& b, const Texture& mask, MaskMode mode);

}  // namespace kiln
