#include "formats/image/png.h"

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include "formats/io/atomic_file.h"

namespace {

struct Decoded {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<uint8_t> pixels;
};

// Decodes PNG bytes with OIIO from memory, leaving alpha unassociated so the
// stored values come back unchanged.
Decoded decode(const std::vector<uint8_t>& png) {
  OIIO::Filesystem::IOMemReader reader(png.data(), png.size());
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  OIIO::Filesystem::IOProxy* proxy = &reader;
  config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
  // "png" names the plugin; the bytes come from the proxy.
  auto in = OIIO::ImageInput::create("png", false, &config);
  if (!in) throw std::runtime_error("decode: " + OIIO::geterror());
  OIIO::ImageSpec spec;
  if (!in->open("memory.png", spec, config)) throw std::runtime_error("decode: " + in->geterror());
  Decoded d;
  d.width = spec.width;
  d.height = spec.height;
  d.channels = spec.nchannels;
  d.pixels.resize(size_t(d.width) * size_t(d.height) * size_t(d.channels));
  if (!in->read_image(0, 0, 0, d.channels, OIIO::TypeDesc::UINT8, d.pixels.data()))
    throw std::runtime_error("decode: " + in->geterror());
  in->close();
  return d;
}

uint8_t to8(uint16_t v) {
  return uint8_t((uint32_t(v) * 255u + 32767u) / 65535u);
}

// A gradient that covers the full 16-bit range and partial alpha, so both the
// rounding and the alpha handling are exercised.
std::vector<uint16_t> gradient(int w, int h) {
  std::vector<uint16_t> px(size_t(w) * size_t(h) * 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint16_t* p = &px[(size_t(y) * size_t(w) + size_t(x)) * 4];
      p[0] = uint16_t(x * 65535 / (w - 1));
      p[1] = uint16_t(y * 65535 / (h - 1));
      p[2] = uint16_t((x * 7919 + y * 104729) & 0xffff);
      p[3] = uint16_t(65535 - (x + y) * 65535 / (w + h - 2));
    }
  return px;
}

TEST(Png, RoundTripsGradient) {
  const int w = 17, h = 9;
  std::vector<uint16_t> px = gradient(w, h);
  std::vector<uint8_t> png = kiln::encode_png_rgba8(px.data(), w, h);
  ASSERT_GE(png.size(), 8u);
  EXPECT_EQ(0, std::memcmp(png.data(), "\x89PNG\r\n\x1a\n", 8));

  Decoded d = decode(png);
  ASSERT_EQ(d.width, w);
  ASSERT_EQ(d.height, h);
  ASSERT_EQ(d.channels, 4);
  for (size_t i = 0; i < px.size(); ++i) ASSERT_EQ(d.pixels[i], to8(px[i])) << "value " << i;
}

TEST(Png, RoundsToNearest) {
  // 257 * k is exactly k in 8 bits; 128 is below the half-way point of the
  // first step and 129 above it.
  const uint16_t values[] = {0, 128, 129, 257, 32767, 32768, 65278, 65535};
  const uint8_t expected[] = {0, 0, 1, 1, 127, 128, 254, 255};
  std::vector<uint16_t> px;
  for (uint16_t v : values) px.insert(px.end(), {v, v, v, 65535});
  Decoded d = decode(kiln::encode_png_rgba8(px.data(), 8, 1));
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(d.pixels[size_t(i) * 4], expected[i]) << "input " << values[i];
    EXPECT_EQ(d.pixels[size_t(i) * 4 + 3], 255);
  }
}

TEST(Png, Deterministic) {
  std::vector<uint16_t> px = gradient(32, 32);
  EXPECT_EQ(kiln::encode_png_rgba8(px.data(), 32, 32), kiln::encode_png_rgba8(px.data(), 32, 32));
}

TEST(Png, NoTimeOrTextChunks) {
  std::vector<uint16_t> px = gradient(4, 4);
  std::vector<uint8_t> png = kiln::encode_png_rgba8(px.data(), 4, 4);
  size_t pos = 8;
  while (pos + 8 <= png.size()) {
    uint32_t len = uint32_t(png[pos]) << 24 | uint32_t(png[pos + 1]) << 16 |
                   uint32_t(png[pos + 2]) << 8 | uint32_t(png[pos + 3]);
    std::string type(reinterpret_cast<const char*>(&png[pos + 4]), 4);
    EXPECT_NE(type, "tIME");
    EXPECT_NE(type, "tEXt");
    EXPECT_NE(type, "zTXt");
    EXPECT_NE(type, "iTXt");
    pos += 12 + len;
  }
  EXPECT_EQ(pos, png.size());
}

TEST(Png, RejectsBadInput) {
  uint16_t px[4] = {};
  EXPECT_THROW(kiln::encode_png_rgba8(px, 0, 1), std::runtime_error);
  EXPECT_THROW(kiln::encode_png_rgba8(px, 1, -1), std::runtime_error);
  EXPECT_THROW(kiln::encode_png_rgba8(nullptr, 1, 1), std::runtime_error);
}

TEST(Png, WritesFileAtomically) {
  std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("kiln_png_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::vector<uint16_t> px = gradient(5, 3);
  kiln::write_png_rgba8(dir / "sub" / "out.png", px.data(), 5, 3);
  EXPECT_EQ(kiln::read_file_bytes(dir / "sub" / "out.png"),
            kiln::encode_png_rgba8(px.data(), 5, 3));
  std::filesystem::remove_all(dir);
}

}  // namespace
