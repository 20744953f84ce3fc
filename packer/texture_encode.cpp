// Texture chunks in the format a texture's storage asks for.
#include <algorithm>
#include <cstring>  // stb_dxt uses memcpy without including it
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "baker/texture/mips.h"
#include "formats/pack/pack_chunks.h"
#include "packer/pack_records.h"

#define STB_DXT_IMPLEMENTATION
#include <stb/stb_dxt.h>

namespace kiln {
namespace {

// Nearest 8-bit value: round(v * 255 / 65535), in integers so it is exact.
uint8_t to_u8(uint16_t v) {
  return uint8_t((uint32_t(v) * 255u + 32767u) / 65535u);
}

std::vector<uint8_t> encode_rgba8(const Texture& t) {
  std::vector<uint8_t> out(t.rgba.size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = to_u8(t.rgba[i]);
  return out;
}

std::vector<uint8_t> encode_rgba16(const Texture& t) {
  std::vector<uint8_t> out(t.rgba.size() * 2);
  for (size_t i = 0; i < t.rgba.size(); ++i) {
    out[2 * i] = uint8_t(t.rgba[i] & 0xff);
    out[2 * i + 1] = uint8_t(t.rgba[i] >> 8);
  }
  return out;
}

// The 4x4 block at (bx, by) as RGBA8, texels past the edge clamped to it.
void gather_block(const Texture& t, int bx, int by, uint8_t* rgba) {
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) {
      const uint16_t* p =
          t.pixel(std::min(bx * 4 + x, t.width - 1), std::min(by * 4 + y, t.height - 1));
      for (int c = 0; c < 4; ++c) rgba[(y * 4 + x) * 4 + c] = to_u8(p[c]);
    }
}

// Compresses one gathered block into `dest` (8 or 16 bytes).
void compress_block(PixelFormat format, const uint8_t* rgba, uint8_t* dest) {
  uint8_t channels[32];
  switch (format) {
    case PixelFormat::BC1_UNORM:
    case PixelFormat::BC1_SRGB:
      stb_compress_dxt_block(dest, rgba, 0, STB_DXT_HIGHQUAL);
      break;
    case PixelFormat::BC3_UNORM:
    case PixelFormat::BC3_SRGB:
      stb_compress_dxt_block(dest, rgba, 1, STB_DXT_HIGHQUAL);
      break;
    case PixelFormat::BC4_UNORM:
      for (int i = 0; i < 16; ++i) channels[i] = rgba[i * 4];
      stb_compress_bc4_block(dest, channels);
      break;
    default:  // BC5_UNORM
      for (int i = 0; i < 16; ++i) {
        channels[2 * i] = rgba[i * 4];
        channels[2 * i + 1] = rgba[i * 4 + 1];
      }
      stb_compress_bc5_block(dest, channels);
      break;
  }
}

// A level as BCn blocks, block rows in parallel (each block independent).
std::vector<uint8_t> encode_blocks(const Texture& t, PixelFormat format) {
  const int bw = (t.width + 3) / 4;
  const int bh = (t.height + 3) / 4;
  const size_t block = level_size(format, 1, 1);
  std::vector<uint8_t> out(size_t(bw) * size_t(bh) * block);
  tbb::parallel_for(
      tbb::blocked_range<int>(0, bh, 4),
      [&](const tbb::blocked_range<int>& rows) {
        uint8_t rgba[64];
        for (int by = rows.begin(); by < rows.end(); ++by)
          for (int bx = 0; bx < bw; ++bx) {
            gather_block(t, bx, by, rgba);
            compress_block(format, rgba, out.data() + (size_t(by) * bw + bx) * block);
          }
      },
      tbb::static_partitioner());
  return out;
}

std::vector<uint8_t> encode_level(const Texture& t, PixelFormat format) {
  switch (format) {
    case PixelFormat::RGBA8_SRGB:
    case PixelFormat::RGBA8_UNORM:
      return encode_rgba8(t);
    case PixelFormat::RGBA16_UNORM:
      return encode_rgba16(t);
    default:
      return encode_blocks(t, format);
  }
}

bool is_srgb(PixelFormat f) {
  return f == PixelFormat::RGBA8_SRGB || f == PixelFormat::BC1_SRGB || f == PixelFormat::BC3_SRGB;
}

}  // namespace

PixelFormat stored_pixel_format(const TextureStorage& storage, bool srgb_role) {
  switch (storage.format) {
    case StorageFormat::automatic:
      return srgb_role ? PixelFormat::RGBA8_SRGB : PixelFormat::RGBA8_UNORM;
    case StorageFormat::rgba8_srgb:
      return PixelFormat::RGBA8_SRGB;
    case StorageFormat::rgba8_linear:
      return PixelFormat::RGBA8_UNORM;
    case StorageFormat::rgba16:
      return PixelFormat::RGBA16_UNORM;
    case StorageFormat::bc1:
      return srgb_role ? PixelFormat::BC1_SRGB : PixelFormat::BC1_UNORM;
    case StorageFormat::bc3:
      return srgb_role ? PixelFormat::BC3_SRGB : PixelFormat::BC3_UNORM;
    case StorageFormat::bc4:
      return PixelFormat::BC4_UNORM;
    case StorageFormat::bc5:
      return PixelFormat::BC5_UNORM;
  }
  return PixelFormat::RGBA8_UNORM;
}

std::string storage_suffix(const TextureStorage& storage) {
  static const char* const names[] = {"",     "-rgba8_srgb", "-rgba8_linear", "-rgba16",
                                      "-bc1", "-bc3",        "-bc4",          "-bc5"};
  std::string s = names[size_t(storage.format)];
  if (storage.mips) s += "-mips";
  return s;
}

std::vector<uint8_t> encode_texture(const Texture& tex, bool srgb_role) {
  if (tex.width <= 0 || tex.height <= 0 || uint32_t(tex.width) > kMaxTextureChunkSide ||
      uint32_t(tex.height) > kMaxTextureChunkSide)
    throw PackError("texture chunk: size " + std::to_string(tex.width) + "x" +
                    std::to_string(tex.height) + " is outside 1.." +
                    std::to_string(kMaxTextureChunkSide));
  const PixelFormat format = stored_pixel_format(tex.storage, srgb_role);
  std::vector<Texture> chain;
  if (tex.storage.mips) chain = mip_chain(tex, is_srgb(format));
  const size_t count = tex.storage.mips ? chain.size() : 1;
  std::vector<std::vector<uint8_t>> levels;
  for (size_t k = 0; k < count; ++k)
    levels.push_back(encode_level(k == 0 ? tex : chain[k], format));
  TextureChunk t;
  t.width = uint32_t(tex.width);
  t.height = uint32_t(tex.height);
  t.format = format;
  for (const std::vector<uint8_t>& level : levels) t.levels.emplace_back(level);
  return encode_texture_chunk(t);
}

}  // namespace kiln
