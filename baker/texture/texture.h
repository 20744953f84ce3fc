// The texture value: RGBA, 16 unsigned bits per channel, 65535 meaning 1.0.
// Colour maps hold sRGB-encoded values, data maps (normals, roughness, height,
// occlusion) linear values; see docs/textures.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace kiln {

// How packs store a texture. `automatic` keeps the default: RGBA8 sRGB for
// colour slots, RGBA8 linear for data slots, one level.
enum class StorageFormat { automatic, rgba8_srgb, rgba8_linear, rgba16, bc1, bc3, bc4, bc5 };

struct TextureStorage {
  StorageFormat format = StorageFormat::automatic;
  bool mips = false;  // store a full box-filtered mip chain down to 1x1
};

struct Texture {
  int width = 0;
  int height = 0;
  // width * height * 4 channels, rows top to bottom, RGBA interleaved.
  std::vector<uint16_t> rgba;
  // Set by texture.format; pixels do not depend on it.
  TextureStorage storage;

  Texture() = default;
  // Allocates a width x height texture filled with zeros. Caller checks sizes.
  Texture(int w, int h) : width(w), height(h), rgba(size_t(w) * size_t(h) * 4, 0) {}

  uint16_t* pixel(int x, int y) {
    return rgba.data() + (size_t(y) * size_t(width) + size_t(x)) * 4;
  }
  const uint16_t* pixel(int x, int y) const {
    return rgba.data() + (size_t(y) * size_t(width) + size_t(x)) * 4;
  }
  size_t bytes() const { return rgba.size() * sizeof(uint16_t); }
};

// Converts a value in [0, 1] (clamped) to a 16-bit channel, rounding to nearest.
inline uint16_t to_unorm16(float v) {
  if (!(v > 0.0f)) return 0;  // also catches NaN
  if (v >= 1.0f) return 65535;
  return uint16_t(v * 65535.0f + 0.5f);
}

// Converts a 16-bit channel to [0, 1].
inline float from_unorm16(uint16_t v) {
  return float(v) * (1.0f / 65535.0f);
}

}  // namespace kiln
