// Per-pixel colour adjustments: colour arithmetic, HSV-based hue / saturation /
// contrast / brightness, and levels. All work on the stored values (sRGB-encoded
// for colour maps), not on linear light.
#pragma once

#include <glm/vec4.hpp>

#include "baker/texture/texture.h"

namespace kiln {

enum class ColorMode {
  mul,     // every channel, alpha included, times the colour's channel
  add,     // RGB plus the colour's RGB, clamped; alpha kept
  sub,     // RGB minus the colour's RGB, clamped; alpha kept
  gray,    // RGB set to the Rec.709 luma of the stored RGB; alpha kept
  invert,  // RGB to 1 - RGB, exactly; alpha kept
  scale    // RGB times `amount`, clamped; alpha kept
};

// Applies `mode` in place. `color` is used by mul, add and sub, `amount` by scale.
void color_texture(Texture& tex, ColorMode mode, glm::vec4 color, float amount);

struct HscbParams {
  float hue = 0.0f;         // degrees added to the HSV hue
  float saturation = 1.0f;  // factor on the HSV saturation, clamped to 1
  float contrast = 1.0f;    // factor on RGB around 0.5, after the HSV step
  float brightness = 0.0f;  // added to RGB after the contrast
};

// True when `p` changes nothing, so hscb_texture leaves the texture untouched.
bool hscb_is_identity(const HscbParams& p);

// Rotates hue and scales saturation in HSV, then applies contrast and
// brightness to RGB: c' = (c - 0.5) * contrast + 0.5 + brightness. Alpha kept.
void hscb_texture(Texture& tex, const HscbParams& p);

struct LevelsParams {
  float in_black = 0.0f;  // input value mapped to out_black (and everything below it)
  float in_white = 1.0f;  // input value mapped to out_white (and everything above); > in_black
  float gamma = 1.0f;     // midtone exponent 1 / gamma: above 1 brightens
  float out_black = 0.0f;
  float out_white = 1.0f;
};

// Maps each RGB channel through the same levels curve; alpha kept. The
// identity curve leaves the texture untouched. Requires in_white > in_black.
void levels_texture(Texture& tex, const LevelsParams& p);

}  // namespace kiln
