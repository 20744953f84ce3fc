// PNG encoding of RGBA16 pixels through OpenImageIO.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace kiln {

// Encodes width x height RGBA pixels (16 bits per channel, rows top to
// bottom) as an 8-bit RGBA PNG, rounding each channel to nearest. The bytes
// depend only on the pixels.
std::vector<uint8_t> encode_png_rgba8(const uint16_t* rgba16, int width, int height);

// Names everything encode_png_rgba8's bytes depend on besides the pixels:
// kiln's encoding settings and the OpenImageIO version, for caches of
// encoded PNGs.
std::string png_encoding_version();

// encode_png_rgba8, then an atomic write.
void write_png_rgba8(const std::filesystem::path& path, const uint16_t* rgba16, int width,
                     int height);

}  // namespace kiln
