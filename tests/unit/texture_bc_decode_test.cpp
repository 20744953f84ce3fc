// BCn texture chunks as bakes store them, decoded by code kiln did not write
// and compared with the source textures. kiln compresses with stb_dxt; the
// decoder here is OpenImageIO's DDS reader (bcdec inside), given the chunk's
// levels behind a DDS header written below. Channels in the wrong place,
// blocks or pixel rows out of order, an sRGB conversion too many or mip
// levels filtered in the wrong space survive kiln's own round trips (it
// reads back what it wrote) but fail here.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "formats/pack/pack_chunks.h"
#include "formats/pack/pack_reader.h"
#include "formats/pack/pack_writer.h"
#include "packer/pack_builder.h"
#include "packer/pack_records.h"
#include "support/op_harness.h"

namespace {

using kiln::DecodedTexture;
using kiln::PixelFormat;
using kiln::Texture;

// ---------------------------------------------------------------------------
// Textures through kiln's ops and its pack path

Texture generated(const std::string& op, const nlohmann::json& params) {
  kiln::test::TestInputs none;
  return *std::get<std::shared_ptr<Texture>>(kiln::test::run_op(op, params, none));
}

Texture filtered(const std::string& op, const nlohmann::json& params, const Texture& in) {
  kiln::test::TestInputs inputs;
  inputs.add("in", std::make_shared<Texture>(in));
  return *std::get<std::shared_ptr<Texture>>(kiln::test::run_op(op, params, inputs));
}

// `src` through texture.format, as a project chooses a stored format.
Texture formatted(const Texture& src, const std::string& format, bool mips) {
  return filtered("texture.format", {{"format", format}, {"mips", mips}}, src);
}

// The chunk a bake writes for a texture export of `tex` (a colour role, so
// BC1 and BC3 get their sRGB ids), read back from the pack's bytes.
DecodedTexture baked_export(const Texture& tex) {
  std::vector<kiln::PackTextureExport> exports{{"t", &tex, kiln::Hash128{}}};
  std::vector<uint8_t> pack = kiln::build_pack(kiln::assemble_pack("p", {}, exports));
  kiln::PackReader reader{std::span<const uint8_t>(pack)};
  for (size_t i = 0; i < reader.chunk_count(); ++i)
    if (reader.chunk(i).kind == kiln::ChunkKind::Texture)
      return kiln::decode_texture(reader.decode(i));
  throw std::runtime_error("the pack has no texture chunk");
}

// The chunk the pack builder encodes for `tex` in a material's data slot
// (normals, metallic-roughness, occlusion): the same encoder, linear ids.
DecodedTexture data_slot_chunk(const Texture& tex) {
  return kiln::decode_texture(kiln::encode_texture(tex, false));
}

// ---------------------------------------------------------------------------
// The independent decoder

bool is_bc1(PixelFormat f) {
  return f == PixelFormat::BC1_UNORM || f == PixelFormat::BC1_SRGB;
}
bool is_bc3(PixelFormat f) {
  return f == PixelFormat::BC3_UNORM || f == PixelFormat::BC3_SRGB;
}

size_t block_bytes(PixelFormat f) {
  return is_bc1(f) || f == PixelFormat::BC4_UNORM ? 8 : 16;
}

// The channels a format stores, R first: BC1 keeps no alpha.
int stored_channels(PixelFormat f) {
  if (is_bc1(f)) return 3;
  if (is_bc3(f)) return 4;
  return f == PixelFormat::BC4_UNORM ? 1 : 2;
}

// Legacy FourCCs, not a DX10 header: OpenImageIO 2.4 reads BC1 and BC3 only
// through them. No DDS reader converts sRGB, so the _SRGB ids need none.
const char* fourcc(PixelFormat f) {
  if (is_bc1(f)) return "DXT1";
  if (is_bc3(f)) return "DXT5";
  return f == PixelFormat::BC4_UNORM ? "ATI1" : "ATI2";
}

// What OpenImageIO reports having decoded for that FourCC.
std::string oiio_compression(PixelFormat f) {
  if (is_bc1(f)) return "DXT1";
  if (is_bc3(f)) return "DXT5";
  return f == PixelFormat::BC4_UNORM ? "BC4" : "BC5";
}

void put_u32(std::vector<uint8_t>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
}

// A DDS file around the chunk's levels, copied unchanged: SPEC.md's block
// order (rows of blocks from the top left, levels largest first, no gaps) is
// the one DDS defines, so any reordering kiln did would reach the decoder.
std::vector<uint8_t> dds_file(const DecodedTexture& t) {
  constexpr uint32_t kCaps = 0x1, kHeight = 0x2, kWidth = 0x4, kPixelFormat = 0x1000,
                     kMipMapCount = 0x20000, kLinearSize = 0x80000;
  constexpr uint32_t kFourCC = 0x4;
  constexpr uint32_t kComplex = 0x8, kTexture = 0x1000, kMipMap = 0x400000;
  const bool mips = t.levels.size() > 1;
  std::vector<uint8_t> out = {'D', 'D', 'S', ' '};
  put_u32(out, 124);  // header size
  put_u32(out, kCaps | kHeight | kWidth | kPixelFormat | kLinearSize | (mips ? kMipMapCount : 0));
  put_u32(out, uint32_t(t.height));
  put_u32(out, uint32_t(t.width));
  put_u32(out, uint32_t(t.levels[0].size()));
  put_u32(out, 0);  // depth
  put_u32(out, uint32_t(t.levels.size()));
  for (int i = 0; i < 11; ++i) put_u32(out, 0);
  put_u32(out, 32);  // pixel format size
  put_u32(out, kFourCC);
  const char* cc = fourcc(t.format);
  out.insert(out.end(), cc, cc + 4);
  for (int i = 0; i < 5; ++i) put_u32(out, 0);  // bit count and masks
  put_u32(out, kTexture | (mips ? kComplex | kMipMap : 0));
  for (int i = 0; i < 4; ++i) put_u32(out, 0);  // caps 2 to 4, reserved
  for (const std::vector<uint8_t>& level : t.levels)
    out.insert(out.end(), level.begin(), level.end());
  return out;
}

// A w x h image in 8-bit units (0 to 255, not always whole numbers).
struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<double> v;

  Image() = default;
  Image(int w, int h, int c) : width(w), height(h), channels(c), v(size_t(w) * h * c, 0.0) {}
  double& at(int x, int y, int c) { return v[(size_t(y) * width + x) * channels + c]; }
  double at(int x, int y, int c) const { return v[(size_t(y) * width + x) * channels + c]; }
};

// Every level of the chunk as OpenImageIO's DDS reader decodes it. Throws
// when it reads another format or another size than the chunk's.
std::vector<Image> oiio_decode(const DecodedTexture& t) {
  const std::vector<uint8_t> dds = dds_file(t);
  OIIO::Filesystem::IOMemReader reader(dds.data(), dds.size());
  OIIO::Filesystem::IOProxy* proxy = &reader;
  OIIO::ImageSpec config;
  config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
  // "dds" names the plugin; the bytes come from the proxy.
  auto in = OIIO::ImageInput::create("dds", false, &config);
  if (!in) throw std::runtime_error("decode: " + OIIO::geterror());
  OIIO::ImageSpec spec;
  if (!in->open("memory.dds", spec, config)) throw std::runtime_error("decode: " + in->geterror());
  std::vector<Image> levels;
  for (int k = 0; k < int(t.levels.size()); ++k) {
    if (!in->seek_subimage(0, k)) throw std::runtime_error("decode: no level " + std::to_string(k));
    const OIIO::ImageSpec& s = in->spec();
    const std::string compression = s.get_string_attribute("compression");
    if (compression != oiio_compression(t.format))
      throw std::runtime_error("decode: read as " + compression);
    if (s.width != std::max(1, t.width >> k) || s.height != std::max(1, t.height >> k) ||
        s.nchannels < stored_channels(t.format))
      throw std::runtime_error("decode: level " + std::to_string(k) + " has another shape");
    std::vector<uint8_t> px(size_t(s.width) * s.height * s.nchannels);
    if (!in->read_image(0, k, 0, s.nchannels, OIIO::TypeDesc::UINT8, px.data()))
      throw std::runtime_error("decode: " + in->geterror());
    Image img(s.width, s.height, s.nchannels);
    std::copy(px.begin(), px.end(), img.v.begin());
    levels.push_back(std::move(img));
  }
  in->close();
  return levels;
}

// ---------------------------------------------------------------------------
// References from the source texture and SPEC.md alone

double srgb_to_linear(double c) {
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}
double linear_to_srgb(double l) {
  return l <= 0.0031308 ? l * 12.92 : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055;
}

// Mip level `k` of `src` (sides powers of two) as SPEC.md defines it: 2x2
// boxes repeated, so each texel is the mean of the source texels it covers,
// R, G and B in linear light when `srgb`, alpha always as stored. Level 0 is
// the source's own values.
Image reference_level(const Texture& src, int k, bool srgb) {
  const int w = std::max(1, src.width >> k), h = std::max(1, src.height >> k);
  const int sx = src.width / w, sy = src.height / h;
  Image out(w, h, 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 4; ++c) {
        const bool light = srgb && c < 3;
        double sum = 0.0;
        for (int j = 0; j < sy; ++j)
          for (int i = 0; i < sx; ++i) {
            const double v = src.pixel(x * sx + i, y * sy + j)[c] / 65535.0;
            sum += light ? srgb_to_linear(v) : v;
          }
        const double mean = sum / (sx * sy);
        out.at(x, y, c) = 255.0 * (light ? linear_to_srgb(mean) : mean);
      }
  return out;
}

Image source_image(const Texture& src) {
  return reference_level(src, 0, false);
}

// `img` with `f` applied to R, G and B, for values that were converted once
// too often on the way in.
template <class F>
Image converted_rgb(Image img, F f) {
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < 3; ++c) img.at(x, y, c) = 255.0 * f(img.at(x, y, c) / 255.0);
  return img;
}

// RMS difference between channel `ca` of `a` and channel `cb` of `b`, over
// the pixels with x >= x0 or y >= y0 (all of them by default).
double channel_rms(const Image& a, int ca, const Image& b, int cb, int x0 = 0, int y0 = 0) {
  if (a.width != b.width || a.height != b.height) throw std::invalid_argument("sizes differ");
  double sum = 0.0;
  size_t n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      if (x < x0 && y < y0) continue;
      const double d = a.at(x, y, ca) - b.at(x, y, cb);
      sum += d * d;
      ++n;
    }
  return std::sqrt(sum / double(n));
}

// ---------------------------------------------------------------------------
// Sources and error bounds

// RMS bounds in 8-bit units, about 1.5 times what stb_dxt's blocks measure
// through bcdec, so that an encoder update does not trip them, yet at most
// half of what the corruptions further down measure.
struct Bounds {
  double colour;   // BC1 and BC3: R, G, B
  double alpha;    // BC3: A
  double channel;  // BC4: R; BC5: R, G (each a BC4 block of 8 levels)
};

struct Source {
  const char* name;
  Texture texture;
  Bounds level0;
  // Small levels squeeze many source texels into each block, so they are
  // harder to compress than level 0: a ramp over the whole texture has eight
  // distinct values in a 4x2 level, more than BC1's four palette entries.
  Bounds mips;
};

// A diagonal two-colour ramp whose channels run different ways (R rises, G
// falls, B barely moves, alpha rises), so a channel moved elsewhere shows,
// and whose rows differ, so reordered rows show.
Texture smooth_source(int w, int h) {
  return generated("texture.gradient", {{"width", w},
                                        {"height", h},
                                        {"angle", 30.0},
                                        {"color_a", {0.05, 0.9, 0.3, 0.2}},
                                        {"color_b", {0.95, 0.15, 0.7, 1.0}}});
}

// Detail at every scale down to single texels, colours and alpha varying.
Texture noise_source(int w, int h) {
  return generated("texture.perlin", {{"width", w},
                                      {"height", h},
                                      {"frequency", 4},
                                      {"octaves", 4},
                                      {"seed", 11},
                                      {"color_a", {0.85, 0.2, 0.1, 1.0}},
                                      {"color_b", {0.1, 0.6, 0.9, 0.25}}});
}

// Hard edges between flat colours.
Texture bricks_source(int w, int h) {
  return generated("texture.bricks", {{"width", w}, {"height", h}, {"seed", 5}});
}

// A tangent-space normal map, X in R and Y in G varying independently.
Texture normal_source(int w, int h) {
  Texture height =
      generated("texture.perlin",
                {{"width", w}, {"height", h}, {"frequency", 4}, {"octaves", 3}, {"seed", 3}});
  return filtered("texture.normals", {{"strength", 4.0}}, height);
}

// Measured level 0 maxima (colour, alpha, channel): smooth 1.6, 0.3, 0.3;
// noise 2.8, 1.1, 1.1; bricks 1.2, 0, 0.3; normals 3.7, 0, 1.2. Mip levels:
// smooth 14, 4.8, 5.3; noise 5.2, 2.3, 2.3; bricks 3.0, 0, 0.8; normals 6.6, 0, 1.7.
std::vector<Source> sources() {
  const int w = 128, h = 64;
  return {
      {"smooth", smooth_source(w, h), {2.5, 0.75, 0.75}, {18.0, 7.0, 7.5}},
      {"noise", noise_source(w, h), {4.0, 1.75, 1.75}, {7.5, 3.5, 3.5}},
      {"bricks", bricks_source(w, h), {2.0, 0.5, 0.5}, {4.5, 0.5, 1.25}},
      {"normals", normal_source(w, h), {5.5, 0.5, 2.0}, {10.0, 0.5, 2.5}},
  };
}

Source source_named(const std::string& name) {
  for (Source& s : sources())
    if (s.name == name) return std::move(s);
  throw std::invalid_argument("no source " + name);
}

// The bound for stored channel `c` of format `f`.
double bound_for(PixelFormat f, int c, const Bounds& b) {
  if (is_bc1(f) || is_bc3(f)) return c == 3 ? b.alpha : b.colour;
  return b.channel;
}

// The largest RMS error over the channels `f` stores, as a fraction of each
// channel's bound: a level matches its reference when this is at most 1.
double worst_ratio(PixelFormat f, const Image& decoded, const Image& reference, const Bounds& b) {
  double worst = 0.0;
  for (int c = 0; c < stored_channels(f); ++c)
    worst = std::max(worst, channel_rms(decoded, c, reference, c) / bound_for(f, c, b));
  return worst;
}

// Every level of `chunk` decoded, each stored channel against the reference
// level of `src` in the same channel, within the source's bounds.
void expect_levels_match(const DecodedTexture& chunk, const Source& src, bool srgb) {
  std::vector<Image> decoded = oiio_decode(chunk);
  for (int k = 0; k < int(decoded.size()); ++k) {
    const Image ref = reference_level(src.texture, k, srgb);
    const Bounds& b = k == 0 ? src.level0 : src.mips;
    for (int c = 0; c < stored_channels(chunk.format); ++c)
      EXPECT_LE(channel_rms(decoded[size_t(k)], c, ref, c), bound_for(chunk.format, c, b))
          << src.name << " format " << int(chunk.format) << " level " << k << " channel " << c;
  }
}

// ---------------------------------------------------------------------------
// Corruptions of level 0, each a mistake an encoder could make

// Exchanges the 8-byte halves of each 16-byte block: BC5's R and G, BC3's
// alpha and colour.
DecodedTexture swap_halves(DecodedTexture t) {
  std::vector<uint8_t>& l = t.levels[0];
  for (auto b = l.begin(); b + 16 <= l.end(); b += 16) std::swap_ranges(b, b + 8, b + 8);
  return t;
}

// Block rows in reverse order: the image stored bottom-up.
DecodedTexture flip_block_rows(DecodedTexture t) {
  const size_t bw = size_t(t.width + 3) / 4, bh = size_t(t.height + 3) / 4;
  const ptrdiff_t row = ptrdiff_t(bw * block_bytes(t.format));
  auto l = t.levels[0].begin();
  for (ptrdiff_t y = 0; y < ptrdiff_t(bh / 2); ++y)
    std::swap_ranges(l + y * row, l + (y + 1) * row, l + (ptrdiff_t(bh) - 1 - y) * row);
  return t;
}

// The blocks of each block row in reverse order.
DecodedTexture mirror_blocks(DecodedTexture t) {
  const ptrdiff_t bw = (t.width + 3) / 4, bh = (t.height + 3) / 4;
  const ptrdiff_t bb = ptrdiff_t(block_bytes(t.format));
  auto l = t.levels[0].begin();
  for (ptrdiff_t y = 0; y < bh; ++y)
    for (ptrdiff_t x = 0; x < bw / 2; ++x)
      std::swap_ranges(l + (y * bw + x) * bb, l + (y * bw + x + 1) * bb,
                       l + (y * bw + bw - 1 - x) * bb);
  return t;
}

// Reverses the pixel rows of a BC1 colour block (one byte of indices a row).
void flip_colour_rows(uint8_t* b) {
  std::swap(b[4], b[7]);
  std::swap(b[5], b[6]);
}

// Reverses the pixel rows of a BC4 block (12 bits of indices a row).
void flip_channel_rows(uint8_t* b) {
  uint64_t bits = 0;
  for (int i = 0; i < 6; ++i) bits |= uint64_t(b[2 + i]) << (8 * i);
  uint64_t out = 0;
  for (int r = 0; r < 4; ++r) out |= ((bits >> (12 * r)) & 0xfff) << (12 * (3 - r));
  for (int i = 0; i < 6; ++i) b[2 + i] = uint8_t(out >> (8 * i));
}

// The pixel rows inside every block in reverse order, blocks in place.
DecodedTexture flip_rows_in_blocks(DecodedTexture t) {
  const size_t bb = block_bytes(t.format);
  std::vector<uint8_t>& l = t.levels[0];
  for (size_t o = 0; o + bb <= l.size(); o += bb) {
    uint8_t* b = l.data() + o;
    if (is_bc1(t.format)) {
      flip_colour_rows(b);
    } else if (is_bc3(t.format)) {
      flip_channel_rows(b);
      flip_colour_rows(b + 8);
    } else {
      flip_channel_rows(b);
      if (t.format == PixelFormat::BC5_UNORM) flip_channel_rows(b + 8);
    }
  }
  return t;
}

using Corruption = DecodedTexture (*)(DecodedTexture);

// The corrupted chunk must fail the comparison the tests above pass: some
// channel more than twice its bound off. The uncorrupted chunk passing it
// first shows the failure comes from the corruption.
void expect_corruption_fails(const Source& src, const std::string& format, Corruption corrupt,
                             const char* what) {
  const DecodedTexture chunk = baked_export(formatted(src.texture, format, false));
  const Image ref = source_image(src.texture);
  const double intact = worst_ratio(chunk.format, oiio_decode(chunk)[0], ref, src.level0);
  const double broken = worst_ratio(chunk.format, oiio_decode(corrupt(chunk))[0], ref, src.level0);
  EXPECT_LE(intact, 1.0) << src.name << " " << format;
  EXPECT_GT(broken, 2.0) << what << " is not caught for " << src.name << " " << format
                         << ": worst error " << broken << " times the bound";
}

// ---------------------------------------------------------------------------

TEST(BcIndependentDecode, Bc1AndBc3ColourAndAlphaMatchTheSourceInEveryMipLevel) {
  for (const Source& src : sources())
    for (const char* format : {"bc1", "bc3"}) {
      const Texture tex = formatted(src.texture, format, true);
      // A texture export stores sRGB ids, filtering its mips in linear light.
      const DecodedTexture exported = baked_export(tex);
      EXPECT_EQ(exported.format,
                format == std::string("bc1") ? PixelFormat::BC1_SRGB : PixelFormat::BC3_SRGB);
      ASSERT_EQ(exported.levels.size(), 8u);  // 128x64 down to 1x1
      expect_levels_match(exported, src, true);
      const DecodedTexture data = data_slot_chunk(tex);
      EXPECT_EQ(data.format,
                format == std::string("bc1") ? PixelFormat::BC1_UNORM : PixelFormat::BC3_UNORM);
      expect_levels_match(data, src, false);
    }
}

TEST(BcIndependentDecode, Bc4HoldsTheSourceRedChannelNotGreen) {
  for (const Source& src : sources()) {
    const DecodedTexture chunk = baked_export(formatted(src.texture, "bc4", true));
    EXPECT_EQ(chunk.format, PixelFormat::BC4_UNORM);
    expect_levels_match(chunk, src, false);
    const Image decoded = oiio_decode(chunk)[0];
    const Image ref = source_image(src.texture);
    // Every source's G is far from its R, so red taken from green would show.
    EXPECT_GT(channel_rms(decoded, 0, ref, 1), 4.0 * src.level0.channel) << src.name;
  }
}

TEST(BcIndependentDecode, Bc5HoldsRedAndGreenInTheirPlacesNotSwapped) {
  for (const Source& src : sources()) {
    const DecodedTexture chunk = baked_export(formatted(src.texture, "bc5", true));
    EXPECT_EQ(chunk.format, PixelFormat::BC5_UNORM);
    expect_levels_match(chunk, src, false);
    const Image decoded = oiio_decode(chunk)[0];
    const Image ref = source_image(src.texture);
    EXPECT_GT(channel_rms(decoded, 0, ref, 1), 4.0 * src.level0.channel) << src.name;
    EXPECT_GT(channel_rms(decoded, 1, ref, 0), 4.0 * src.level0.channel) << src.name;
  }
}

TEST(BcIndependentDecode, PartialEdgeBlocksMatchTheSourceAndBlackPaddingWouldNot) {
  // 37x23: a last block column with 1 texel inside, a last block row with 3.
  // Noise this size has detail at single texels, hence looser bounds than
  // at 128x64 (measured: whole 4.8, 2.2, 2.2; edge blocks 3.5, 1.5, 1.5).
  const int w = 37, h = 23, x0 = w / 4 * 4, y0 = h / 4 * 4;
  const Texture noise = noise_source(w, h);
  const Bounds whole{7.0, 3.25, 3.25}, edge{5.25, 2.25, 2.25};
  const Image ref = source_image(noise);
  // The blocks kiln would store if it padded with black instead of
  // repeating the edge texels, as the chunk of the same 37x23 size.
  Texture padded((w + 3) / 4 * 4, (h + 3) / 4 * 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) std::copy_n(noise.pixel(x, y), 4, padded.pixel(x, y));
  for (const char* format : {"bc1", "bc3", "bc4", "bc5"}) {
    const DecodedTexture chunk = baked_export(formatted(noise, format, false));
    const Image decoded = oiio_decode(chunk)[0];
    double worst_edge = 0.0;
    for (int c = 0; c < stored_channels(chunk.format); ++c) {
      EXPECT_LE(channel_rms(decoded, c, ref, c), bound_for(chunk.format, c, whole))
          << format << " channel " << c;
      // The partial blocks alone, which the whole image would dilute.
      EXPECT_LE(channel_rms(decoded, c, ref, c, x0, y0), bound_for(chunk.format, c, edge))
          << format << " channel " << c << " in the edge blocks";
    }
    DecodedTexture black = baked_export(formatted(padded, format, false));
    black.width = w;
    black.height = h;
    const Image black_decoded = oiio_decode(black)[0];
    for (int c = 0; c < stored_channels(chunk.format); ++c)
      worst_edge = std::max(worst_edge, channel_rms(black_decoded, c, ref, c, x0, y0) /
                                            bound_for(chunk.format, c, edge));
    EXPECT_GT(worst_edge, 2.0) << format << ": black padding is not caught";
  }
}

TEST(BcIndependentDecode, SrgbBlocksHoldTheSourceBytesNeitherLinearisedNorEncodedTwice) {
  for (const Source& src : sources()) {
    const Image ref = source_image(src.texture);
    const Image linearised = converted_rgb(ref, srgb_to_linear);
    const Image encoded_twice = converted_rgb(ref, linear_to_srgb);
    for (const char* format : {"bc1", "bc3"}) {
      const Texture tex = formatted(src.texture, format, false);
      const DecodedTexture srgb = baked_export(tex);
      const DecodedTexture unorm = data_slot_chunk(tex);
      ASSERT_NE(srgb.format, unorm.format);
      // Only the id says sRGB: the blocks are those of the stored values.
      EXPECT_EQ(srgb.levels[0], unorm.levels[0]) << src.name << " " << format;
      const Image decoded = oiio_decode(srgb)[0];
      EXPECT_LE(worst_ratio(srgb.format, decoded, ref, src.level0), 1.0)
          << src.name << " " << format;
      // Either extra conversion moves mid-tones far past the bounds.
      EXPECT_GT(worst_ratio(srgb.format, decoded, linearised, src.level0), 4.0) << src.name;
      EXPECT_GT(worst_ratio(srgb.format, decoded, encoded_twice, src.level0), 4.0) << src.name;
    }
  }
}

TEST(BcIndependentDecode, SrgbMipsAverageColourInLinearLightAndAlphaAsStored) {
  // Texels alternate transparent black and opaque white: every level below
  // 0 is flat, sRGB 187.5 when averaged in linear light, 127.5 when averaged
  // as stored, and alpha 127.5 either way.
  Texture board(64, 64);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      std::fill_n(board.pixel(x, y), 4, uint16_t((x + y) % 2 ? 65535 : 0));
  const Texture tex = formatted(board, "bc3", true);
  const Bounds bounds{3.0, 1.0, 1.0};  // 5 and 6 bits per colour endpoint, 8 for alpha
  for (bool srgb : {true, false}) {
    const DecodedTexture chunk = srgb ? baked_export(tex) : data_slot_chunk(tex);
    EXPECT_EQ(chunk.format, srgb ? PixelFormat::BC3_SRGB : PixelFormat::BC3_UNORM);
    const std::vector<Image> decoded = oiio_decode(chunk);
    ASSERT_EQ(decoded.size(), 7u);
    for (int k = 0; k < int(decoded.size()); ++k) {
      const Image& level = decoded[size_t(k)];
      EXPECT_LE(worst_ratio(chunk.format, level, reference_level(board, k, srgb), bounds), 1.0)
          << "srgb " << srgb << " level " << k;
      if (k == 0) continue;
      EXPECT_NEAR(level.at(0, 0, 0), srgb ? 187.5 : 127.5, bounds.colour) << "level " << k;
      EXPECT_NEAR(level.at(0, 0, 3), 127.5, bounds.alpha) << "level " << k;
      // Averaged in the other space, the level is 60 steps off.
      EXPECT_GT(channel_rms(level, 0, reference_level(board, k, !srgb), 0), 50.0) << k;
    }
  }
}

TEST(BcIndependentDecode, BlocksInTheWrongOrderFailTheComparison) {
  for (const Source& src : sources())
    for (const char* format : {"bc1", "bc3", "bc4", "bc5"}) {
      expect_corruption_fails(src, format, flip_block_rows, "block rows bottom-up");
      expect_corruption_fails(src, format, mirror_blocks, "blocks mirrored in their rows");
    }
}

TEST(BcIndependentDecode, PixelRowsFlippedInsideBlocksFailTheComparison) {
  // Sources with detail inside blocks: the ramp changes too little over 4
  // rows to tell, and bricks are mostly flat within a block.
  for (const char* name : {"noise", "normals"}) {
    const Source src = source_named(name);
    for (const char* format : {"bc1", "bc3", "bc4", "bc5"})
      expect_corruption_fails(src, format, flip_rows_in_blocks, "pixel rows flipped in blocks");
  }
}

TEST(BcIndependentDecode, SwappedBc5ChannelsAndBc3HalvesFailTheComparison) {
  for (const Source& src : sources()) {
    expect_corruption_fails(src, "bc5", swap_halves, "R and G swapped");
    // Colour endpoints read as alpha and alpha bits read as colour.
    expect_corruption_fails(src, "bc3", swap_halves, "alpha and colour swapped");
  }
}

}  // namespace
