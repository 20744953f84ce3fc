// The value codec of the op-result cache: exact round trips of every value
// type, deterministic bytes, and rejection of corrupted, truncated and forged
// bytes without over-allocating.
#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#define XXH_INLINE_ALL
#include <xxhash.h>
#include <zstd.h>

#include "baker/cache/value_codec.h"
#include "baker/mesh/primitives.h"
#include "support/mesh_fixtures.h"
#include "support/texture_fixtures.h"

#include "support/largest_allocation.h"

namespace kiln {
namespace {

using Bytes = std::vector<uint8_t>;

constexpr size_t kSmallAllocation = size_t(4) << 20;

// Same size and the same bytes (so floats compare by bits: -0, NaN payloads).
template <class T>
::testing::AssertionResult same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  if (a.size() != b.size())
    return ::testing::AssertionFailure() << a.size() << " vs " << b.size() << " elements";
  if (!a.empty() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) != 0)
    return ::testing::AssertionFailure() << "elements differ";
  return ::testing::AssertionSuccess();
}

template <class T>
bool same_bits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

void expect_same_texture(const Texture& a, const Texture& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_TRUE(same_bytes(a.rgba, b.rgba));
  EXPECT_EQ(a.storage.format, b.storage.format);
  EXPECT_EQ(a.storage.mips, b.storage.mips);
}

void expect_same_mesh(const Mesh& a, const Mesh& b) {
  EXPECT_TRUE(same_bytes(a.positions, b.positions)) << "positions";
  EXPECT_TRUE(same_bytes(a.vertex_selected, b.vertex_selected)) << "vertex_selected";
  EXPECT_TRUE(same_bytes(a.face_begin, b.face_begin)) << "face_begin";
  EXPECT_TRUE(same_bytes(a.corner_vertex, b.corner_vertex)) << "corner_vertex";
  EXPECT_TRUE(same_bytes(a.corner_normal, b.corner_normal)) << "corner_normal";
  EXPECT_TRUE(same_bytes(a.corner_tangent, b.corner_tangent)) << "corner_tangent";
  EXPECT_TRUE(same_bytes(a.corner_uv0, b.corner_uv0)) << "corner_uv0";
  EXPECT_TRUE(same_bytes(a.corner_uv1, b.corner_uv1)) << "corner_uv1";
  EXPECT_TRUE(same_bytes(a.corner_color, b.corner_color)) << "corner_color";
  EXPECT_TRUE(same_bytes(a.face_material, b.face_material)) << "face_material";
  EXPECT_TRUE(same_bytes(a.face_selected, b.face_selected)) << "face_selected";
  EXPECT_TRUE(same_bytes(a.creases, b.creases)) << "creases";
}

Value round_trip(const Value& v) {
  return decode_value(encode_value(v));
}

// The message decode_value throws, or "" when it returns a value.
std::string decode_error(const Bytes& bytes) {
  try {
    decode_value(bytes);
  } catch (const ValueCodecError& e) {
    return e.what();
  }
  return "";
}

// A sphere with every attribute set, including floats whose bits only an
// exact copy keeps (-0, a NaN with a payload, a denormal, infinity).
Mesh rich_mesh() {
  Mesh m = make_sphere(1.0f, 12, 7);
  const size_t nc = m.corner_count();
  for (size_t c = 0; c < nc; ++c) {
    const float t = float(c);
    m.corner_tangent.push_back(glm::vec4(std::cos(t), 0.0f, std::sin(t), c % 3 ? 1.0f : -1.0f));
    m.corner_uv1.push_back(glm::vec2(t * 0.01f, 1.0f - t * 0.02f));
    m.corner_color.push_back(glm::vec4(0.1f * t, 0.5f, 1.0f / (t + 1.0f), 0.25f));
  }
  m.vertex_selected.resize(m.vertex_count());
  for (size_t v = 0; v < m.vertex_count(); v += 3) m.vertex_selected[v] = 1;
  m.face_selected.resize(m.face_count());
  for (size_t f = 0; f < m.face_count(); ++f) {
    m.face_selected[f] = f % 4 == 1;
    m.face_material[f] = uint32_t(f % 3);
  }
  // Creases on the edges of face 5, sorted and unique as the mesh requires.
  for (uint32_t k = 0; k < m.face_size(5); ++k) {
    const uint32_t a = m.corner_vertex[m.face_begin[5] + k];
    const uint32_t b = m.corner_vertex[m.face_begin[5] + (k + 1) % m.face_size(5)];
    m.creases.push_back({std::min(a, b), std::max(a, b), 0.5f + float(k)});
  }
  std::sort(m.creases.begin(), m.creases.end(), [](const EdgeCrease& x, const EdgeCrease& y) {
    return x.a != y.a ? x.a < y.a : x.b < y.b;
  });
  m.positions[0].x = -0.0f;
  m.corner_uv1[3].y = std::bit_cast<float>(uint32_t(0x7fc01234));
  m.corner_color[5].w = std::numeric_limits<float>::denorm_min();
  m.corner_tangent[7].y = std::numeric_limits<float>::infinity();
  EXPECT_EQ(mesh_consistency_error(m), "");
  return m;
}

// A tetrahedron with normals, as small a mesh as exercises arrays of several types.
Mesh small_mesh() {
  Mesh m = test::tetrahedron();
  for (size_t c = 0; c < m.corner_count(); ++c) m.corner_normal.push_back(glm::vec3(0, 0, 1));
  m.face_selected = {1, 0, 0, 1};
  return m;
}

// Hand-made codec bytes around `payload`, sealed as the encoder does: the
// format's header, a matching checksum and one zstd frame.
Bytes sealed(uint8_t type, const Bytes& payload) {
  Bytes out = {'K', 'I', 'L', 'N', 'V', 'A', 'L', kValueCodecVersion, type};
  const uint64_t size = payload.size();
  const uint64_t checksum = XXH3_64bits_withSeed(payload.data(), payload.size(), type);
  out.resize(kValueHeaderSize);
  std::memcpy(out.data() + 9, &size, 8);
  std::memcpy(out.data() + 17, &checksum, 8);
  Bytes frame(ZSTD_compressBound(payload.size()));
  frame.resize(ZSTD_compress(frame.data(), frame.size(), payload.data(), payload.size(), 1));
  out.insert(out.end(), frame.begin(), frame.end());
  return out;
}

// The uncompressed payload of codec bytes.
Bytes payload_of(const Bytes& bytes) {
  uint64_t size;
  std::memcpy(&size, bytes.data() + 9, 8);
  Bytes out(size);
  EXPECT_EQ(ZSTD_decompress(out.data(), out.size(), bytes.data() + kValueHeaderSize,
                            bytes.size() - kValueHeaderSize),
            size);
  return out;
}

void put_u32(Bytes& b, uint32_t v) {
  b.insert(b.end(), reinterpret_cast<uint8_t*>(&v), reinterpret_cast<uint8_t*>(&v) + 4);
}
void put_u64(Bytes& b, uint64_t v) {
  b.insert(b.end(), reinterpret_cast<uint8_t*>(&v), reinterpret_cast<uint8_t*>(&v) + 8);
}

TEST(ValueCodec, TextureOfOddSizeRoundTripsWithItsStorage) {
  for (auto [w, h] : {std::pair{37, 19}, std::pair{1, 1}, std::pair{0, 0}}) {
    auto t = std::make_shared<Texture>(test::random_texture(w, h, 11));
    t->storage = {StorageFormat::bc3, true};
    const Value v = round_trip(t);
    ASSERT_EQ(value_type(v), ValueType::texture);
    expect_same_texture(*std::get<std::shared_ptr<Texture>>(v), *t);
  }
  auto plain = std::make_shared<Texture>(test::random_texture(3, 5, 2));
  plain->storage = {StorageFormat::rgba16, false};
  expect_same_texture(*std::get<std::shared_ptr<Texture>>(round_trip(plain)), *plain);
}

TEST(ValueCodec, MeshWithEveryAttributeRoundTripsBitExactly) {
  const Mesh m = rich_mesh();
  const Value v = round_trip(std::make_shared<Mesh>(m));
  ASSERT_EQ(value_type(v), ValueType::mesh);
  const Mesh& back = *std::get<std::shared_ptr<Mesh>>(v);
  expect_same_mesh(back, m);
  EXPECT_TRUE(std::signbit(back.positions[0].x));
  EXPECT_EQ(std::bit_cast<uint32_t>(back.corner_uv1[3].y), 0x7fc01234u);
}

TEST(ValueCodec, AbsentMeshAttributesStayAbsent) {
  Mesh bare = test::tetrahedron();
  Mesh only_uv1 = bare;
  only_uv1.corner_uv1.assign(only_uv1.corner_count(), glm::vec2(0.5f));
  for (const Mesh& m : {bare, only_uv1, Mesh{}}) {
    const Mesh back = *std::get<std::shared_ptr<Mesh>>(round_trip(std::make_shared<Mesh>(m)));
    expect_same_mesh(back, m);
    EXPECT_TRUE(back.corner_normal.empty());
    EXPECT_TRUE(back.corner_tangent.empty());
    EXPECT_TRUE(back.corner_uv0.empty());
    EXPECT_TRUE(back.corner_color.empty());
    EXPECT_TRUE(back.vertex_selected.empty());
    EXPECT_TRUE(back.face_selected.empty());
    EXPECT_TRUE(back.creases.empty());
  }
}

TEST(ValueCodec, MaterialRoundTripsEveryFieldAndItsTextures) {
  auto m = std::make_shared<Material>();
  m->name = "materials.brick";
  m->base_color_factor = {0.8f, 0.5f, 0.25f, 0.75f};
  m->metallic_factor = 0.3f;
  m->roughness_factor = 0.6f;
  m->emissive_factor = {0.1f, 0.2f, 0.3f};
  m->normal_scale = 0.7f;
  m->occlusion_strength = 0.4f;
  m->double_sided = true;
  m->alpha_mode = Material::AlphaMode::mask;
  m->alpha_cutoff = 0.35f;
  auto base = std::make_shared<Texture>(test::random_texture(13, 7, 1));
  base->storage = {StorageFormat::rgba8_srgb, false};
  auto normal = std::make_shared<Texture>(test::random_texture(5, 9, 2));
  normal->storage = {StorageFormat::bc5, true};
  m->base_color = {base, {0x0123456789abcdefull, 0xfedcba9876543210ull}};
  m->normal = {normal, {7, 8}};
  m->emissive.hash = {1, 2};  // a hash on an unused slot is kept too

  const Material back = *std::get<std::shared_ptr<Material>>(round_trip(m));
  EXPECT_EQ(back.name, m->name);
  EXPECT_TRUE(same_bits(back.base_color_factor, m->base_color_factor));
  EXPECT_TRUE(same_bits(back.metallic_factor, m->metallic_factor));
  EXPECT_TRUE(same_bits(back.roughness_factor, m->roughness_factor));
  EXPECT_TRUE(same_bits(back.emissive_factor, m->emissive_factor));
  EXPECT_TRUE(same_bits(back.normal_scale, m->normal_scale));
  EXPECT_TRUE(same_bits(back.occlusion_strength, m->occlusion_strength));
  EXPECT_EQ(back.double_sided, true);
  EXPECT_EQ(back.alpha_mode, Material::AlphaMode::mask);
  EXPECT_TRUE(same_bits(back.alpha_cutoff, m->alpha_cutoff));
  ASSERT_TRUE(back.base_color);
  ASSERT_TRUE(back.normal);
  expect_same_texture(*back.base_color.texture, *base);
  expect_same_texture(*back.normal.texture, *normal);
  EXPECT_EQ(back.base_color.hash, m->base_color.hash);
  EXPECT_EQ(back.normal.hash, m->normal.hash);
  EXPECT_FALSE(back.metallic_roughness);
  EXPECT_FALSE(back.occlusion);
  EXPECT_FALSE(back.emissive);
  EXPECT_EQ(back.emissive.hash, (Hash128{1, 2}));
}

TEST(ValueCodec, TextureSharedBySlotsIsStoredOnceAndStaysShared) {
  auto orm = std::make_shared<Texture>(test::random_texture(64, 64, 5));
  auto m = std::make_shared<Material>();
  m->metallic_roughness = {orm, {3, 4}};
  m->occlusion = {orm, {3, 4}};
  auto once = std::make_shared<Material>();
  once->metallic_roughness = m->metallic_roughness;

  const Bytes bytes = encode_value(m);
  EXPECT_LT(bytes.size(), encode_value(once).size() + 64);
  const Material back = *std::get<std::shared_ptr<Material>>(decode_value(bytes));
  ASSERT_TRUE(back.occlusion);
  EXPECT_EQ(back.occlusion.texture, back.metallic_roughness.texture);
  expect_same_texture(*back.occlusion.texture, *orm);
}

TEST(ValueCodec, EncodeIsDeterministic) {
  auto t = std::make_shared<Texture>(test::random_texture(33, 17, 9));
  auto mat = std::make_shared<Material>();
  mat->base_color = {t, {5, 6}};
  for (const Value& v : {Value(t), Value(std::make_shared<Mesh>(rich_mesh())), Value(mat)}) {
    const Bytes a = encode_value(v);
    EXPECT_EQ(encode_value(v), a);
    EXPECT_EQ(encode_value(decode_value(a)), a);
  }
}

// Ops encode and decode from parallel tasks; each thread has its own zstd contexts.
TEST(ValueCodec, ConcurrentEncodesAndDecodesAgree) {
  const Value mesh = std::make_shared<Mesh>(rich_mesh());
  const Value texture = std::make_shared<Texture>(test::random_texture(40, 30, 4));
  const Bytes mesh_bytes = encode_value(mesh);
  const Bytes texture_bytes = encode_value(texture);
  std::atomic<int> mismatches{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (int i = 0; i < 20; ++i) {
        const Value& v = (t + i) % 2 ? mesh : texture;
        const Bytes& want = (t + i) % 2 ? mesh_bytes : texture_bytes;
        if (encode_value(v) != want || encode_value(decode_value(want)) != want) ++mismatches;
      }
    });
  for (std::thread& th : threads) th.join();
  EXPECT_EQ(mismatches.load(), 0);
}

TEST(ValueCodec, EncodeRefusesValuesDecodeWouldReject) {
  EXPECT_THROW(encode_value(std::shared_ptr<Mesh>()), std::invalid_argument);
  auto m = std::make_shared<Mesh>(test::tetrahedron());
  m->corner_normal.resize(2);
  EXPECT_THROW(encode_value(m), std::invalid_argument);
  auto t = std::make_shared<Texture>(4, 4);
  t->rgba.pop_back();
  EXPECT_THROW(encode_value(t), std::invalid_argument);
}

// No flipped byte anywhere, header or zstd stream, makes decode return
// anything but the original value.
TEST(ValueCodec, EverySingleByteCorruptionIsRejectedOrHarmless) {
  const Bytes good = encode_value(std::make_shared<Mesh>(small_mesh()));
  int accepted = 0;
  for (uint8_t mask : {uint8_t(0xff), uint8_t(0x01), uint8_t(0x80)}) {
    for (size_t i = 0; i < good.size(); ++i) {
      Bytes bad = good;
      bad[i] ^= mask;
      try {
        const Value v = decode_value(bad);
        EXPECT_EQ(encode_value(v), good) << "byte " << i << " ^ " << int(mask);
        ++accepted;
      } catch (const ValueCodecError&) {
      }
    }
  }
  // Only bits zstd ignores may pass (in its frame header's descriptors).
  EXPECT_LT(accepted, 8);
}

TEST(ValueCodec, PayloadChangedInsideAValidZstdFrameFailsTheChecksum) {
  const Bytes good = encode_value(std::make_shared<Mesh>(small_mesh()));
  Bytes payload = payload_of(good);
  payload.back() ^= 1;  // the last face_selected entry: still a consistent mesh
  Bytes bad = sealed(uint8_t(ValueType::mesh), payload);
  std::copy(good.begin() + 17, good.begin() + 25, bad.begin() + 17);  // the old checksum
  EXPECT_EQ(decode_error(bad), "payload checksum mismatch");
}

TEST(ValueCodec, EveryTruncationThrows) {
  auto mat = std::make_shared<Material>();
  mat->base_color = {std::make_shared<Texture>(test::random_texture(3, 2, 1)), {1, 1}};
  for (const Value& v : {Value(std::make_shared<Mesh>(small_mesh())), Value(mat)}) {
    const Bytes good = encode_value(v);
    for (size_t n = 0; n < good.size(); ++n)
      EXPECT_NE(decode_error(Bytes(good.begin(), good.begin() + n)), "") << n << " bytes";
    Bytes longer = good;
    longer.push_back(0);
    EXPECT_NE(decode_error(longer), "");
  }
}

TEST(ValueCodec, EmptyInputThrows) {
  EXPECT_THROW(decode_value({}), ValueCodecError);
}

TEST(ValueCodec, WrongMagicVersionOrTypeIsNamed) {
  const Bytes good = encode_value(std::make_shared<Mesh>(small_mesh()));
  Bytes bad = good;
  bad[0] = 'X';
  EXPECT_NE(decode_error(bad).find("magic"), std::string::npos);
  bad = good;
  bad[7] = kValueCodecVersion + 1;
  EXPECT_NE(decode_error(bad).find("version"), std::string::npos);
  bad = good;
  bad[8] = 7;
  EXPECT_NE(decode_error(bad).find("type"), std::string::npos);
  bad = good;
  bad[8] = uint8_t(ValueType::texture);  // the checksum is seeded with the type
  EXPECT_EQ(decode_error(bad), "payload checksum mismatch");
}

TEST(ValueCodec, ForgedHugeSizeThrowsWithoutAllocatingIt) {
  const Bytes good = encode_value(std::make_shared<Mesh>(small_mesh()));
  for (uint64_t size : {uint64_t(1) << 62, kMaxValuePayload + 1, uint64_t(3) << 30}) {
    Bytes bad = good;
    std::memcpy(bad.data() + 9, &size, 8);
    g_largest_allocation = 0;
    EXPECT_NE(decode_error(bad), "") << size;
    EXPECT_LT(g_largest_allocation.load(), kSmallAllocation);
  }
  // Both the header and a zstd frame header claim 3 GiB, over one short block.
  Bytes forged(good.begin(), good.begin() + kValueHeaderSize);
  const uint64_t size = uint64_t(3) << 30;
  std::memcpy(forged.data() + 9, &size, 8);
  forged.insert(forged.end(),
                {0x28, 0xb5, 0x2f, 0xfd, 0xe0});  // magic, 8-byte size, single segment
  put_u64(forged, size);
  forged.insert(forged.end(),
                {0x2d, 0x00, 0x00, 1, 2, 3, 4, 5});  // last compressed block of 5 bytes
  g_largest_allocation = 0;
  EXPECT_NE(decode_error(forged).find("cannot hold"), std::string::npos) << decode_error(forged);
  EXPECT_LT(g_largest_allocation.load(), kSmallAllocation);
}

TEST(ValueCodec, ForgedArrayCountsThrowWithoutAllocatingThem) {
  // A mesh whose positions claim 2^40 elements, properly sealed.
  Bytes mesh;
  put_u64(mesh, uint64_t(1) << 40);
  put_u32(mesh, 0);
  g_largest_allocation = 0;
  EXPECT_NE(decode_error(sealed(uint8_t(ValueType::mesh), mesh)).find("mesh positions claims"),
            std::string::npos);
  EXPECT_LT(g_largest_allocation.load(), kSmallAllocation);

  // The largest texture, with all its pixels claimed but none present.
  Bytes texture;
  put_u32(texture, uint32_t(kTextureSideCeiling));
  put_u32(texture, uint32_t(kTextureSideCeiling));
  texture.push_back(0);
  texture.push_back(0);
  put_u64(texture, uint64_t(kTextureSideCeiling) * kTextureSideCeiling * 4);
  g_largest_allocation = 0;
  EXPECT_NE(decode_error(sealed(uint8_t(ValueType::texture), texture)).find("texture pixels"),
            std::string::npos);
  EXPECT_LT(g_largest_allocation.load(), kSmallAllocation);

  // A material name longer than the payload.
  Bytes material;
  put_u64(material, uint64_t(1) << 50);
  EXPECT_NE(decode_error(sealed(uint8_t(ValueType::material), material)).find("name"),
            std::string::npos);
}

TEST(ValueCodec, DecodedValuesAreCheckedForConsistency) {
  // A mesh face over a vertex that does not exist, properly sealed.
  Bytes payload = payload_of(encode_value(std::make_shared<Mesh>(test::tetrahedron())));
  Bytes bad_payload = payload_of(encode_value(std::make_shared<Mesh>(test::tetrahedron())));
  // positions: 8 + 4*12 bytes, vertex_selected: 8, face_begin: 8 + 5*4, then
  // corner_vertex's count and the third corner.
  const size_t third_corner = 8 + 48 + 8 + 8 + 20 + 8 + 2 * 4;
  uint32_t nine = 9;
  std::memcpy(bad_payload.data() + third_corner, &nine, 4);
  EXPECT_NE(decode_error(sealed(uint8_t(ValueType::mesh), bad_payload)).find("inconsistent mesh"),
            std::string::npos);
  EXPECT_EQ(decode_error(sealed(uint8_t(ValueType::mesh), payload)), "");

  // A texture whose pixel count does not match its sides.
  Bytes texture;
  put_u32(texture, 2);
  put_u32(texture, 2);
  texture.push_back(0);
  texture.push_back(0);
  put_u64(texture, 3);
  for (int i = 0; i < 3; ++i) texture.insert(texture.end(), {0, 0});
  EXPECT_NE(decode_error(sealed(uint8_t(ValueType::texture), texture)).find("channels"),
            std::string::npos);
  // Sides over the limit.
  Bytes wide;
  put_u32(wide, uint32_t(kTextureSideCeiling) + 1);
  put_u32(wide, 0);
  wide.push_back(0);
  wide.push_back(0);
  put_u64(wide, 0);
  EXPECT_NE(decode_error(sealed(uint8_t(ValueType::texture), wide)).find("outside"),
            std::string::npos);
}

}  // namespace
}  // namespace kiln
