#include "formats/image/png.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>

#include <libdeflate.h>

#include "formats/io/atomic_file.h"

namespace kiln {
namespace {

// libdeflate's level 4: measured on 2048x2048 RGBA textures (tests/bench,
// PngEncode) it is several times faster than zlib's level 6 that OpenImageIO
// used, for files of about the same size. Part of png_encoding_version().
constexpr int kDeflateLevel = 4;
// Bump whenever encode_png_rgba8 changes what it writes (filters, chunks,
// level). 1 was OpenImageIO's (libpng, zlib level 6) writer.
constexpr int kEncoderRevision = 2;

void put_u32(std::vector<uint8_t>& out, uint32_t v) {
  out.push_back(uint8_t(v >> 24));
  out.push_back(uint8_t(v >> 16));
  out.push_back(uint8_t(v >> 8));
  out.push_back(uint8_t(v));
}

// Appends a chunk: length, type, the `n` bytes at `data`, CRC-32 of type and data.
void put_chunk(std::vector<uint8_t>& out, const char type[4], const uint8_t* data, size_t n) {
  put_u32(out, uint32_t(n));
  const size_t start = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), data, data + n);
  put_u32(out, libdeflate_crc32(0, out.data() + start, n + 4));
}

// PNG's Paeth predictor, branch-free so that the row loops vectorise.
inline uint8_t paeth(uint8_t a, uint8_t b, uint8_t c) {
  const int16_t pa = int16_t(std::abs(int16_t(b) - int16_t(c)));
  const int16_t pb = int16_t(std::abs(int16_t(a) - int16_t(c)));
  const int16_t pc = int16_t(std::abs(int16_t(a) + int16_t(b) - 2 * int16_t(c)));
  const uint8_t bc = pb <= pc ? b : c;
  return pa <= pb && pa <= pc ? a : bc;
}

// Sum of the filtered bytes read as signed: libpng's "minimum sum of absolute
// differences" heuristic for choosing a row's filter.
inline uint32_t score(const uint8_t* f, size_t n) {
  uint32_t s = 0;
  for (size_t i = 0; i < n; ++i) s += uint32_t(std::abs(int(int8_t(f[i]))));
  return s;
}

// Writes the row `cur` (previous row `prev`, zeros for the first) filtered
// into out[0] = filter type, out[1..n]: the one of PNG's five filters with
// the lowest score. `scratch` holds 5 * n bytes. n >= 4.
void filter_row(const uint8_t* __restrict cur, const uint8_t* __restrict prev, size_t n,
                uint8_t* __restrict out, uint8_t* __restrict scratch) {
  constexpr size_t bpp = 4;  // RGBA8
  uint8_t* __restrict f0 = scratch;
  uint8_t* __restrict f1 = scratch + n;
  uint8_t* __restrict f2 = scratch + 2 * n;
  uint8_t* __restrict f3 = scratch + 3 * n;
  uint8_t* __restrict f4 = scratch + 4 * n;
  // The first pixel has no left neighbour (a = c = 0).
  for (size_t i = 0; i < bpp; ++i) {
    f0[i] = cur[i];
    f1[i] = cur[i];
    f2[i] = uint8_t(cur[i] - prev[i]);
    f3[i] = uint8_t(cur[i] - (prev[i] >> 1));
    f4[i] = uint8_t(cur[i] - prev[i]);  // Paeth(0, b, 0) = b
  }
  for (size_t i = bpp; i < n; ++i) {
    const uint8_t a = cur[i - bpp], b = prev[i], c = prev[i - bpp];
    f0[i] = cur[i];
    f1[i] = uint8_t(cur[i] - a);
    f2[i] = uint8_t(cur[i] - b);
    f3[i] = uint8_t(cur[i] - uint8_t((unsigned(a) + unsigned(b)) >> 1));
    f4[i] = uint8_t(cur[i] - paeth(a, b, c));
  }
  int best = 0;
  uint32_t best_score = std::numeric_limits<uint32_t>::max();
  for (int k = 0; k < 5; ++k) {
    const uint32_t s = score(scratch + size_t(k) * n, n);
    if (s < best_score) {
      best_score = s;
      best = k;
    }
  }
  out[0] = uint8_t(best);
  std::memcpy(out + 1, scratch + size_t(best) * n, n);
}

struct CompressorFree {
  void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

}  // namespace

std::vector<uint8_t> encode_png_rgba8(const uint16_t* rgba16, int width, int height) {
  if (width <= 0 || height <= 0)
    throw std::runtime_error("PNG encode: invalid size " + std::to_string(width) + "x" +
                             std::to_string(height));
  if (rgba16 == nullptr) throw std::runtime_error("PNG encode: no pixels");
  const size_t count = size_t(width) * size_t(height) * 4;
  if (count / 4 / size_t(width) != size_t(height) ||
      count > size_t(std::numeric_limits<int32_t>::max()))
    throw std::runtime_error("PNG encode: image too large");

  // Rows rounded to 8 bits by kiln (nearest), then filtered: one filter-type
  // byte and 4 * width bytes per row.
  const size_t row = size_t(width) * 4;
  std::vector<uint8_t> rows(2 * row, 0);  // previous and current 8-bit row
  std::vector<uint8_t> scratch(5 * row);
  std::vector<uint8_t> filtered((row + 1) * size_t(height));
  for (int y = 0; y < height; ++y) {
    uint8_t* cur = rows.data() + size_t(y & 1) * row;
    const uint8_t* prev = rows.data() + size_t((y + 1) & 1) * row;
    const uint16_t* src = rgba16 + size_t(y) * row;
    for (size_t i = 0; i < row; ++i) cur[i] = uint8_t((uint32_t(src[i]) * 255u + 32767u) / 65535u);
    filter_row(cur, prev, row, filtered.data() + size_t(y) * (row + 1), scratch.data());
  }

  std::unique_ptr<libdeflate_compressor, CompressorFree> compressor(
      libdeflate_alloc_compressor(kDeflateLevel));
  if (!compressor) throw std::runtime_error("PNG encode: out of memory");
  const size_t bound = libdeflate_zlib_compress_bound(compressor.get(), filtered.size());
  std::vector<uint8_t> idat(bound);
  const size_t idat_size = libdeflate_zlib_compress(compressor.get(), filtered.data(),
                                                    filtered.size(), idat.data(), idat.size());
  if (idat_size == 0) throw std::runtime_error("PNG encode: deflate failed");
  // One IDAT chunk: a chunk holds up to 2^31 - 1 bytes, far more than any
  // texture kiln accepts compresses to.
  if (idat_size > size_t(std::numeric_limits<int32_t>::max()))
    throw std::runtime_error("PNG encode: image too large");

  std::vector<uint8_t> out;
  out.reserve(idat_size + 64);
  static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  out.insert(out.end(), kSignature, kSignature + 8);
  uint8_t ihdr[13];
  for (int i = 0; i < 4; ++i) {
    ihdr[i] = uint8_t(uint32_t(width) >> (24 - 8 * i));
    ihdr[4 + i] = uint8_t(uint32_t(height) >> (24 - 8 * i));
  }
  ihdr[8] = 8;   // bits per channel
  ihdr[9] = 6;   // colour type: RGBA (straight alpha, as kiln's textures hold it)
  ihdr[10] = 0;  // deflate
  ihdr[11] = 0;  // adaptive filtering
  ihdr[12] = 0;  // not interlaced
  put_chunk(out, "IHDR", ihdr, sizeof ihdr);
  put_chunk(out, "IDAT", idat.data(), idat_size);
  put_chunk(out, "IEND", nullptr, 0);
  return out;
}

std::string png_encoding_version() {
  return "kiln png " + std::to_string(kEncoderRevision) + ", libdeflate " +
         LIBDEFLATE_VERSION_STRING + " level " + std::to_string(kDeflateLevel);
}

void write_png_rgba8(const std::filesystem::path& path, const uint16_t* rgba16, int width,
                     int height) {
  std::vector<uint8_t> png;
  try {
    png = encode_png_rgba8(rgba16, width, height);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path.string() + ": " + e.what());
  }
  write_file_atomic(path, std::span<const uint8_t>(png));
}

}  // namespace kiln
