// texture.format, mip chains and the texture chunk formats packs store.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <memory>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "baker/texture/mips.h"
#include "formats/pack/pack_chunks.h"
#include "formats/pack/pack_reader.h"
#include "packer/pack_builder.h"
#include "packer/pack_records.h"
#include "support/op_harness.h"
#include "support/texture_fixtures.h"
#include "support/threads.h"

namespace {

using kiln::test::flat_texture;

using kiln::PixelFormat;
using kiln::StorageFormat;
using kiln::Texture;

Texture checkerboard(int w, int h) {
  Texture t(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint16_t v = (x + y) % 2 ? 65535 : 0;
      uint16_t* p = t.pixel(x, y);
      p[0] = p[1] = p[2] = v;
      p[3] = 65535;
    }
  return t;
}

// RGB565 to 8-bit RGB, replicating high bits.
void expand565(uint16_t c, int* rgb) {
  int r = (c >> 11) & 31, g = (c >> 5) & 63, b = c & 31;
  rgb[0] = (r << 3) | (r >> 2);
  rgb[1] = (g << 2) | (g >> 4);
  rgb[2] = (b << 3) | (b >> 2);
}

// Decodes one BC1 block into 16 RGB texels (row-major).
std::vector<int> decode_bc1(const uint8_t* b) {
  uint16_t c0 = uint16_t(b[0] | (b[1] << 8)), c1 = uint16_t(b[2] | (b[3] << 8));
  int pal[4][3];
  expand565(c0, pal[0]);
  expand565(c1, pal[1]);
  for (int c = 0; c < 3; ++c) {
    if (c0 > c1) {
      pal[2][c] = (2 * pal[0][c] + pal[1][c]) / 3;
      pal[3][c] = (pal[0][c] + 2 * pal[1][c]) / 3;
    } else {
      pal[2][c] = (pal[0][c] + pal[1][c]) / 2;
      pal[3][c] = 0;
    }
  }
  uint32_t idx = uint32_t(b[4]) | uint32_t(b[5]) << 8 | uint32_t(b[6]) << 16 | uint32_t(b[7]) << 24;
  std::vector<int> out;
  for (int i = 0; i < 16; ++i)
    for (int c = 0; c < 3; ++c) out.push_back(pal[(idx >> (2 * i)) & 3][c]);
  return out;
}

// Decodes one BC4 block into 16 values (row-major).
std::vector<int> decode_bc4(const uint8_t* b) {
  int r0 = b[0], r1 = b[1];
  int pal[8] = {r0, r1, 0, 0, 0, 0, 0, 0};
  if (r0 > r1) {
    for (int i = 2; i < 8; ++i) pal[i] = ((8 - i) * r0 + (i - 1) * r1) / 7;
  } else {
    for (int i = 2; i < 6; ++i) pal[i] = ((6 - i) * r0 + (i - 1) * r1) / 5;
    pal[6] = 0;
    pal[7] = 255;
  }
  uint64_t bits = 0;
  for (int i = 0; i < 6; ++i) bits |= uint64_t(b[2 + i]) << (8 * i);
  std::vector<int> out;
  for (int i = 0; i < 16; ++i) out.push_back(pal[(bits >> (3 * i)) & 7]);
  return out;
}

Texture with_storage(Texture t, StorageFormat f, bool mips) {
  t.storage.format = f;
  t.storage.mips = mips;
  return t;
}

TEST(MipChain, LevelSizes) {
  std::vector<Texture> chain = kiln::mip_chain(Texture(256, 256), false);
  ASSERT_EQ(chain.size(), 9u);
  for (size_t k = 0; k < chain.size(); ++k) {
    EXPECT_EQ(chain[k].width, 256 >> k);
    EXPECT_EQ(chain[k].height, 256 >> k);
  }
  std::vector<Texture> odd = kiln::mip_chain(Texture(5, 3), true);
  ASSERT_EQ(odd.size(), 3u);
  EXPECT_EQ(odd[1].width, 2);
  EXPECT_EQ(odd[1].height, 1);
  EXPECT_EQ(odd[2].width, 1);
  EXPECT_EQ(odd[2].height, 1);
}

TEST(MipChain, ConstantStaysConstant) {
  Texture base = flat_texture(37, 20, 1234, 40000, 65535, 777);
  for (bool srgb : {false, true})
    for (const Texture& level : kiln::mip_chain(base, srgb))
      for (int y = 0; y < level.height; ++y)
        for (int x = 0; x < level.width; ++x)
          for (int c = 0; c < 4; ++c)
            EXPECT_NEAR(level.pixel(x, y)[c], base.rgba[size_t(c)], 1) << srgb << " " << c;
}

TEST(MipChain, CheckerboardAveragesInLinearLight) {
  Texture board = checkerboard(16, 16);
  Texture srgb = kiln::mip_down(board, true);
  Texture linear = kiln::mip_down(board, false);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(srgb.pixel(3, 5)[c], 48193, 2);
    EXPECT_NEAR(linear.pixel(3, 5)[c], 32768, 1);
  }
  EXPECT_EQ(srgb.pixel(3, 5)[3], 65535);  // alpha stays linear
}

TEST(MipChain, SameBytesForAnyThreadCount) {
  Texture base = checkerboard(301, 77);
  for (size_t i = 0; i < base.rgba.size(); ++i) base.rgba[i] = uint16_t(base.rgba[i] ^ (i * 7919));
  std::vector<Texture> one, two;
  kiln::test::on_threads(1, [&] { one = kiln::mip_chain(base, true); });
  kiln::test::on_threads(kiln::test::kManyThreads, [&] { two = kiln::mip_chain(base, true); });
  ASSERT_EQ(one.size(), two.size());
  for (size_t k = 0; k < one.size(); ++k) EXPECT_EQ(one[k].rgba, two[k].rgba) << k;
}

TEST(TextureEncode, Bc1ConstantBlock) {
  Texture t =
      with_storage(flat_texture(4, 4, 0x3000, 0x9000, 0xd000, 65535), StorageFormat::bc1, false);
  kiln::TextureChunk c;
  std::vector<uint8_t> bytes = kiln::encode_texture(t, false);
  c = kiln::parse_texture_chunk(bytes);
  EXPECT_EQ(c.format, PixelFormat::BC1_UNORM);
  ASSERT_EQ(c.levels.size(), 1u);
  ASSERT_EQ(c.levels[0].size(), 8u);
  std::vector<int> rgb = decode_bc1(c.levels[0].data());
  const int want[3] = {0x3000 * 255 / 65535, 0x9000 * 255 / 65535, 0xd000 * 255 / 65535};
  for (int i = 0; i < 16; ++i)
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(rgb[size_t(i * 3 + ch)], want[ch], 8);
}

TEST(TextureEncode, Bc4Gradient) {
  Texture t(16, 16);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) t.pixel(x, y)[0] = uint16_t((64 + x + y) * 257);
  t.storage.format = StorageFormat::bc4;
  std::vector<uint8_t> bytes = kiln::encode_texture(t, false);
  kiln::TextureChunk c = kiln::parse_texture_chunk(bytes);
  EXPECT_EQ(c.format, PixelFormat::BC4_UNORM);
  ASSERT_EQ(c.levels[0].size(), 16u * 8u);
  for (int by = 0; by < 4; ++by)
    for (int bx = 0; bx < 4; ++bx) {
      std::vector<int> r = decode_bc4(c.levels[0].data() + (by * 4 + bx) * 8);
      for (int i = 0; i < 16; ++i)
        EXPECT_NEAR(r[size_t(i)], 64 + bx * 4 + i % 4 + by * 4 + i / 4, 2);
    }
}

TEST(TextureEncode, LevelCountsAndSizesPerFormat) {
  struct Case {
    StorageFormat storage;
    bool srgb_role;
    PixelFormat format;
  };
  const Case cases[] = {
      {StorageFormat::automatic, true, PixelFormat::RGBA8_SRGB},
      {StorageFormat::automatic, false, PixelFormat::RGBA8_UNORM},
      {StorageFormat::rgba8_srgb, false, PixelFormat::RGBA8_SRGB},
      {StorageFormat::rgba8_linear, true, PixelFormat::RGBA8_UNORM},
      {StorageFormat::rgba16, true, PixelFormat::RGBA16_UNORM},
      {StorageFormat::bc1, true, PixelFormat::BC1_SRGB},
      {StorageFormat::bc1, false, PixelFormat::BC1_UNORM},
      {StorageFormat::bc3, true, PixelFormat::BC3_SRGB},
      {StorageFormat::bc3, false, PixelFormat::BC3_UNORM},
      {StorageFormat::bc4, true, PixelFormat::BC4_UNORM},
      {StorageFormat::bc5, true, PixelFormat::BC5_UNORM},
  };
  Texture base = checkerboard(20, 12);
  for (const Case& k : cases)
    for (bool mips : {false, true}) {
      std::vector<uint8_t> bytes =
          kiln::encode_texture(with_storage(base, k.storage, mips), k.srgb_role);
      kiln::TextureChunk c = kiln::parse_texture_chunk(bytes);
      EXPECT_EQ(c.format, k.format);
      ASSERT_EQ(c.levels.size(), mips ? 5u : 1u);  // 20x12 10x6 5x3 2x1 1x1
      for (uint32_t l = 0; l < c.levels.size(); ++l) {
        uint32_t w = std::max(1u, 20u >> l), h = std::max(1u, 12u >> l);
        EXPECT_EQ(c.levels[l].size(), kiln::level_size(k.format, w, h));
      }
    }
  EXPECT_EQ(kiln::level_size(PixelFormat::BC1_UNORM, 5, 3), 2u * 1u * 8u);
  EXPECT_EQ(kiln::level_size(PixelFormat::BC5_UNORM, 9, 4), 3u * 1u * 16u);
  EXPECT_EQ(kiln::level_size(PixelFormat::RGBA16_UNORM, 5, 3), 5u * 3u * 8u);
}

TEST(TextureEncode, AutomaticMatchesRgba8) {
  Texture t = checkerboard(9, 7);
  t.rgba[5] = 12345;
  EXPECT_EQ(kiln::encode_texture(t, true), kiln::encode_texture_rgba8(t.rgba.data(), 9, 7, true));
  EXPECT_EQ(kiln::encode_texture(t, false), kiln::encode_texture_rgba8(t.rgba.data(), 9, 7, false));
}

TEST(TextureChunk, ParseAcceptsNewFormatsAndRejectsWrongLevelSize) {
  for (uint32_t id = 4; id <= 9; ++id) {
    PixelFormat f = PixelFormat(id);
    std::vector<uint8_t> l0(kiln::level_size(f, 6, 5), 1), l1(kiln::level_size(f, 3, 2), 2),
        l2(kiln::level_size(f, 1, 1), 3);
    kiln::TextureChunk t{6, 5, f, {l0, l1, l2}};
    std::vector<uint8_t> bytes = kiln::encode_texture_chunk(t);
    kiln::TextureChunk back = kiln::parse_texture_chunk(bytes);
    EXPECT_EQ(back.format, f);
    ASSERT_EQ(back.levels.size(), 3u);
    EXPECT_TRUE(std::equal(back.levels[1].begin(), back.levels[1].end(), l1.begin(), l1.end()));
    std::vector<uint8_t> bad = bytes;
    bad[16] = uint8_t(bad[16] + 1);  // level 0's size field
    EXPECT_THROW(kiln::parse_texture_chunk(bad), kiln::PackError) << id;
    std::vector<uint8_t> short_level(l0.size() - 1);
    kiln::TextureChunk wrong{6, 5, f, {short_level}};
    EXPECT_THROW(kiln::encode_texture_chunk(wrong), kiln::PackError) << id;
  }
  std::vector<uint8_t> px(4);
  kiln::TextureChunk unknown{1, 1, PixelFormat(10), {px}};
  EXPECT_THROW(kiln::encode_texture_chunk(unknown), kiln::PackError);
}

TEST(TextureFormatOp, SetsStorageAndKeepsPixels) {
  Texture base = checkerboard(13, 8);
  kiln::test::TestInputs in;
  in.add("in", std::make_shared<Texture>(base));
  kiln::Value v = kiln::test::run_op("texture.format", {{"format", "bc5"}}, in);
  const Texture& out = *std::get<std::shared_ptr<Texture>>(v);
  EXPECT_EQ(out.storage.format, StorageFormat::bc5);
  EXPECT_TRUE(out.storage.mips);
  EXPECT_EQ(out.width, 13);
  EXPECT_EQ(out.rgba, base.rgba);

  kiln::test::TestInputs in2;
  in2.add("in", std::make_shared<Texture>(base));
  kiln::Value d = kiln::test::run_op("texture.format", {{"mips", false}}, in2);
  const Texture& def = *std::get<std::shared_ptr<Texture>>(d);
  EXPECT_EQ(def.storage.format, StorageFormat::rgba8_srgb);
  EXPECT_FALSE(def.storage.mips);
}

TEST(TextureFormatOp, RejectsUnknownFormat) {
  kiln::test::TestInputs in;
  in.add("in", std::make_shared<Texture>(2, 2));
  EXPECT_THROW(kiln::test::run_op("texture.format", {{"format", "bc7"}}, in),
               std::invalid_argument);
}

TEST(PackBuilder, Bc1MipsTextureExport) {
  Texture tex = with_storage(checkerboard(256, 256), StorageFormat::bc1, true);
  Texture plain = checkerboard(256, 256);
  std::vector<kiln::PackTextureExport> exports{{"t", &tex, kiln::Hash128{}},
                                               {"u", &plain, kiln::Hash128{}}};
  std::vector<uint8_t> pack = kiln::build_pack(kiln::assemble_pack("p", {}, exports));
  kiln::PackReader r{std::span<const uint8_t>(pack)};
  size_t textures = 0;
  bool found_bc1 = false;
  for (size_t i = 0; i < r.chunk_count(); ++i) {
    if (r.chunk(i).kind != kiln::ChunkKind::Texture) continue;
    ++textures;
    std::vector<uint8_t> bytes = r.decode(i);
    kiln::TextureChunk c = kiln::parse_texture_chunk(bytes);
    if (c.format != PixelFormat::BC1_SRGB) continue;
    found_bc1 = true;
    EXPECT_EQ(c.levels.size(), 9u);
  }
  EXPECT_EQ(textures, 2u);  // same content, two storages: two chunks
  EXPECT_TRUE(found_bc1);
}

}  // namespace
