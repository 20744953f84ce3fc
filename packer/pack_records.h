// GeoBuffers and textures as pack chunk bytes, and back. The byte layouts
// live in formats/pack/pack_chunks.h (kept free of glm for the reader); these
// functions convert kiln's own types to and from them.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "baker/texture/texture.h"
#include "formats/pack/pack_format.h"
#include "packer/geobuffer.h"

namespace kiln {

// The bytes of a GeoBuffer chunk. Throws PackError (a std::runtime_error) when
// the GeoBuffer is inconsistent: unknown semantic, sizes that do not match the
// counts, an index out of range.
std::vector<uint8_t> encode_geobuffer(const GeoBuffer& geo);

// Parses GeoBuffer chunk bytes, validating every size against the span.
// Throws PackError (a std::runtime_error) naming the problem.
GeoBuffer decode_geobuffer(std::span<const uint8_t> bytes);

// The bytes of a one-level RGBA8 Texture chunk from kiln's 16-bit RGBA
// (w * h * 4 channels, rows top to bottom): each channel rounded to 8 bits,
// its encoding kept. `srgb` selects RGBA8_SRGB (colour maps) or RGBA8_UNORM
// (data maps). Throws PackError for sizes outside 1..kMaxTextureChunkSide.
std::vector<uint8_t> encode_texture_rgba8(const uint16_t* rgba16, int w, int h, bool srgb);

// The bytes of a Texture chunk stored as `tex.storage` says (texture_encode.cpp).
// `srgb_role` says whether the slot holds colour: automatic storage then means
// RGBA8_SRGB (else RGBA8_UNORM), and BC1/BC3 use their _SRGB ids. With mips,
// every level of mip_chain (filtered in linear light for sRGB formats). BCn
// blocks past the edge repeat the edge texels. Throws PackError for sizes
// outside 1..kMaxTextureChunkSide.
std::vector<uint8_t> encode_texture(const Texture& tex, bool srgb_role);

// The pixel format encode_texture writes for `storage` in a slot of that role.
PixelFormat stored_pixel_format(const TextureStorage& storage, bool srgb_role);

// Distinguishes chunk names of one content stored in different ways: empty for
// the default storage, else e.g. "-bc1", "-rgba16-mips".
std::string storage_suffix(const TextureStorage& storage);

// A Texture chunk, owning its pixel bytes.
struct DecodedTexture {
  int width = 0;
  int height = 0;
  PixelFormat format = PixelFormat::RGBA8_SRGB;
  std::vector<std::vector<uint8_t>> levels;  // level 0 first, tightly packed rows
};

// Parses Texture chunk bytes. Throws PackError (a std::runtime_error).
DecodedTexture decode_texture(std::span<const uint8_t> bytes);

}  // namespace kiln
