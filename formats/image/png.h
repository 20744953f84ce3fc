// PNG encoding of RGBA16 pixels: kiln's own small writer over libdeflate.
//
// Deliberately not OpenImageIO: every bake encodes PNGs, and linking OIIO
// into the kiln binary costs ~0.2 s of dynamic loading at every start (see
// docs/performance.md, "Start-up"). PNG needs only zlib-framed deflate and
// CRC-32, which libdeflate provides without further dependencies.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace kiln {

// Encodes width x height RGBA pixels (16 bits per channel, rows top to
// bottom) as an 8-bit RGBA PNG, rounding each channel to nearest. The file
// holds IHDR, one IDAT and IEND only: no time stamp, text or gamma chunk, so
// the bytes depend only on the pixels (and on png_encoding_version()).
std::vector<uint8_t> encode_png_rgba8(const uint16_t* rgba16, int width, int height);

// Names everything encode_png_rgba8's bytes depend on besides the pixels:
// kiln's encoding settings and the libdeflate version, for caches of
// encoded PNGs.
std::string png_encoding_version();

// encode_png_rgba8, then an atomic write.
void write_png_rgba8(const std::filesystem::path& path, const uint16_t* rgba16, int width,
                     int height);

}  // namespace kiln
