#include "formats/pack/pack_chunks.h"

#include <algorithm>
#include <cstring>

#include "formats/pack/pack_bytes.h"

namespace kiln {

namespace {

using namespace pack_bytes;

// GeoBuffer chunk: fixed header, then 16 bytes per attribute.
constexpr uint32_t kGeoHeaderSize = 96;
constexpr uint32_t kGeoAttributeSize = 16;
constexpr uint32_t kProgramField = kMaxProgramName + 1;
// Texture chunk: 16 bytes, then one u64 size per level.
constexpr uint32_t kTexHeaderSize = 16;

[[noreturn]] void geo_fail(const std::string& why) {
  throw PackError("geobuffer chunk: " + why);
}
[[noreturn]] void tex_fail(const std::string& why) {
  throw PackError("texture chunk: " + why);
}

std::string str(uint64_t v) {
  return std::to_string(v);
}

// Where the vertex and index sections start, from the counts alone: readers
// compute them rather than trusting stored offsets.
struct GeoSections {
  uint64_t vertex_begin, vertex_bytes, index_begin, index_bytes, total;
};

GeoSections geo_sections(uint32_t attribute_count, uint32_t stride, uint32_t vertex_count,
                         uint32_t index_size, uint32_t index_count) {
  GeoSections s;
  s.vertex_begin =
      align_up(uint64_t(kGeoHeaderSize) + uint64_t(attribute_count) * kGeoAttributeSize, 64);
  s.vertex_bytes = uint64_t(vertex_count) * stride;  // < 2^40, no overflow
  s.index_begin = align_up(s.vertex_begin + s.vertex_bytes, 64);
  s.index_bytes = uint64_t(index_count) * index_size;
  s.total = s.index_begin + s.index_bytes;
  return s;
}

// The checks shared by encode and parse, on everything but the byte spans.
void check_geo_layout(const GeoBufferChunk& g) {
  if (g.program.empty() || g.program.size() > kMaxProgramName)
    geo_fail("program name must be 1 to " + str(kMaxProgramName) + " bytes, got " +
             str(g.program.size()));
  if (g.program.find('\0') != std::string::npos) geo_fail("program name contains a NUL");
  if (g.primitive != PrimitiveKind::Triangles && g.primitive != PrimitiveKind::Lines &&
      g.primitive != PrimitiveKind::Points)
    geo_fail("unknown primitive " + str(uint32_t(g.primitive)));
  if (g.attributes.empty() || g.attributes.size() > kMaxGeoAttributes)
    geo_fail("attribute count must be 1 to " + str(kMaxGeoAttributes) + ", got " +
             str(g.attributes.size()));
  if (g.stride == 0 || g.stride > kMaxGeoStride || g.stride % 4 != 0)
    geo_fail("stride " + str(g.stride) + " is not a multiple of 4 in [4, " + str(kMaxGeoStride) +
             "]");
  for (size_t a = 0; a < g.attributes.size(); ++a) {
    const GeoAttributeDesc& at = g.attributes[a];
    std::string which = "attribute " + str(a) + ": ";
    if (!semantic_name(at.semantic))
      geo_fail(which + "unknown semantic " + str(uint32_t(at.semantic)));
    uint32_t size = attribute_format_size(at.format);
    if (size == 0) geo_fail(which + "unknown format " + str(uint32_t(at.format)));
    if (at.offset % 4 != 0 || uint64_t(at.offset) + size > g.stride)
      geo_fail(which + "offset " + str(at.offset) + " does not fit a 4-byte aligned " + str(size) +
               "-byte value in the " + str(g.stride) + "-byte stride");
    for (size_t b = 0; b < a; ++b)
      if (g.attributes[b].semantic == at.semantic)
        geo_fail(which + "semantic " + semantic_name(at.semantic) + " appears twice");
  }
  if (g.index_size != 2 && g.index_size != 4)
    geo_fail("index size " + str(g.index_size) + " is neither 2 nor 4");
  uint32_t per = g.primitive == PrimitiveKind::Triangles ? 3
                 : g.primitive == PrimitiveKind::Lines   ? 2
                                                         : 1;
  if (g.index_count % per != 0)
    geo_fail("index count " + str(g.index_count) + " is not a multiple of " + str(per));
}

void check_indices(const GeoBufferChunk& g) {
  const uint8_t* p = g.indices.data();
  for (uint32_t i = 0; i < g.index_count; ++i) {
    uint32_t v = g.index_size == 2 ? uint32_t(p[2 * i]) | uint32_t(p[2 * i + 1]) << 8
                                   : load_u32(p + 4 * size_t(i));
    if (v >= g.vertex_count)
      geo_fail("index " + str(i) + " is " + str(v) + ", not below the vertex count " +
               str(g.vertex_count));
  }
}

uint32_t level_side(uint32_t side, uint32_t level) {
  return std::max<uint32_t>(1, side >> level);
}

uint32_t max_levels(uint32_t w, uint32_t h) {
  uint32_t n = 1;
  for (uint32_t m = std::max(w, h); m > 1; m >>= 1) ++n;
  return n;
}

void check_tex_header(uint32_t w, uint32_t h, PixelFormat format, uint64_t levels) {
  if (w == 0 || h == 0 || w > kMaxTextureChunkSide || h > kMaxTextureChunkSide)
    tex_fail("size " + str(w) + "x" + str(h) + " is outside 1.." + str(kMaxTextureChunkSide));
  if (level_size(format, 1, 1) == 0) tex_fail("unknown pixel format " + str(uint32_t(format)));
  if (levels == 0 || levels > max_levels(w, h))
    tex_fail("mip count " + str(levels) + " is outside 1.." + str(max_levels(w, h)) + " for " +
             str(w) + "x" + str(h));
}

uint64_t expected_level_size(uint32_t w, uint32_t h, PixelFormat format, uint32_t level) {
  return level_size(format, level_side(w, level), level_side(h, level));
}

}  // namespace

const char* semantic_name(AttributeSemantic semantic) {
  switch (semantic) {
    case AttributeSemantic::Position:
      return "position";
    case AttributeSemantic::Normal:
      return "normal";
    case AttributeSemantic::Tangent:
      return "tangent";
    case AttributeSemantic::Uv0:
      return "uv0";
    case AttributeSemantic::Uv1:
      return "uv1";
    case AttributeSemantic::Color0:
      return "color0";
  }
  return nullptr;
}

std::optional<AttributeSemantic> semantic_from_name(std::string_view name) {
  for (uint32_t id = 1; id <= 6; ++id)
    if (name == semantic_name(AttributeSemantic(id))) return AttributeSemantic(id);
  return std::nullopt;
}

uint32_t attribute_format_size(AttributeFormat format) {
  switch (format) {
    case AttributeFormat::Float32x2:
      return 8;
    case AttributeFormat::Float32x3:
      return 12;
    case AttributeFormat::Float32x4:
      return 16;
  }
  return 0;
}

uint32_t pixel_format_size(PixelFormat format) {
  switch (format) {
    case PixelFormat::RGBA8_SRGB:
      return 4;
    case PixelFormat::RGBA8_UNORM:
      return 4;
    case PixelFormat::RGBA16_UNORM:
      return 8;
    default:
      return 0;
  }
}

// Bytes per 4x4 block of a block-compressed format (0 otherwise).
static uint32_t block_size(PixelFormat format) {
  switch (format) {
    case PixelFormat::BC1_UNORM:
    case PixelFormat::BC1_SRGB:
    case PixelFormat::BC4_UNORM:
      return 8;
    case PixelFormat::BC3_UNORM:
    case PixelFormat::BC3_SRGB:
    case PixelFormat::BC5_UNORM:
      return 16;
    default:
      return 0;
  }
}

uint64_t level_size(PixelFormat format, uint32_t w, uint32_t h) {
  if (uint32_t block = block_size(format))
    return (uint64_t(w) + 3) / 4 * ((uint64_t(h) + 3) / 4) * block;
  return uint64_t(w) * h * pixel_format_size(format);
}

std::vector<uint8_t> encode_geobuffer_chunk(const GeoBufferChunk& g) {
  check_geo_layout(g);
  GeoSections s = geo_sections(uint32_t(g.attributes.size()), g.stride, g.vertex_count,
                               g.index_size, g.index_count);
  if (g.vertices.size() != s.vertex_bytes)
    geo_fail("vertex bytes are " + str(g.vertices.size()) + ", expected " + str(s.vertex_bytes));
  if (g.indices.size() != s.index_bytes)
    geo_fail("index bytes are " + str(g.indices.size()) + ", expected " + str(s.index_bytes));
  check_indices(g);

  std::vector<uint8_t> out(s.total, 0);
  uint8_t* p = out.data();
  std::memcpy(p, g.program.data(), g.program.size());
  store_u32(p + 32, g.material);
  store_u32(p + 36, uint32_t(g.primitive));
  store_u32(p + 40, uint32_t(g.attributes.size()));
  store_u32(p + 44, g.stride);
  store_u32(p + 48, g.vertex_count);
  store_u32(p + 52, g.index_size);
  store_u32(p + 56, g.index_count);
  for (int k = 0; k < 3; ++k) {
    store_f32(p + 64 + 4 * k, g.bounds_min[k]);
    store_f32(p + 76 + 4 * k, g.bounds_max[k]);
  }
  for (size_t a = 0; a < g.attributes.size(); ++a) {
    uint8_t* e = p + kGeoHeaderSize + a * kGeoAttributeSize;
    store_u32(e + 0, uint32_t(g.attributes[a].semantic));
    store_u32(e + 4, uint32_t(g.attributes[a].format));
    store_u32(e + 8, g.attributes[a].offset);
  }
  if (!g.vertices.empty()) std::memcpy(p + s.vertex_begin, g.vertices.data(), g.vertices.size());
  if (!g.indices.empty()) std::memcpy(p + s.index_begin, g.indices.data(), g.indices.size());
  return out;
}

GeoBufferChunk parse_geobuffer_chunk(std::span<const uint8_t> bytes) {
  if (bytes.size() < kGeoHeaderSize)
    geo_fail(str(bytes.size()) + " bytes, shorter than the " + str(kGeoHeaderSize) +
             "-byte header");
  const uint8_t* p = bytes.data();
  GeoBufferChunk g;
  const void* nul = std::memchr(p, 0, kProgramField);
  if (!nul) geo_fail("program name is not NUL-terminated");
  size_t name_len = size_t(static_cast<const uint8_t*>(nul) - p);
  for (size_t k = name_len; k < kProgramField; ++k)
    if (p[k] != 0) geo_fail("program name padding is not zero");
  g.program.assign(reinterpret_cast<const char*>(p), name_len);
  g.material = load_u32(p + 32);
  g.primitive = PrimitiveKind(load_u32(p + 36));
  uint32_t attribute_count = load_u32(p + 40);
  g.stride = load_u32(p + 44);
  g.vertex_count = load_u32(p + 48);
  g.index_size = load_u32(p + 52);
  g.index_count = load_u32(p + 56);
  if (load_u32(p + 60) != 0 || load_u64(p + 88) != 0) geo_fail("reserved bytes are not zero");
  for (int k = 0; k < 3; ++k) {
    g.bounds_min[k] = load_f32(p + 64 + 4 * k);
    g.bounds_max[k] = load_f32(p + 76 + 4 * k);
  }
  if (attribute_count == 0 || attribute_count > kMaxGeoAttributes)
    geo_fail("attribute count must be 1 to " + str(kMaxGeoAttributes) + ", got " +
             str(attribute_count));
  if (bytes.size() < kGeoHeaderSize + uint64_t(attribute_count) * kGeoAttributeSize)
    geo_fail(str(bytes.size()) + " bytes, too short for " + str(attribute_count) + " attributes");
  for (uint32_t a = 0; a < attribute_count; ++a) {
    const uint8_t* e = p + kGeoHeaderSize + a * kGeoAttributeSize;
    if (load_u32(e + 12) != 0) geo_fail("attribute " + str(a) + ": reserved bytes are not zero");
    g.attributes.push_back(
        {AttributeSemantic(load_u32(e)), AttributeFormat(load_u32(e + 4)), load_u32(e + 8)});
  }
  check_geo_layout(g);
  GeoSections s =
      geo_sections(attribute_count, g.stride, g.vertex_count, g.index_size, g.index_count);
  if (bytes.size() != s.total)
    geo_fail(str(bytes.size()) + " bytes, but " + str(g.vertex_count) + " vertices of " +
             str(g.stride) + " bytes and " + str(g.index_count) + " indices of " +
             str(g.index_size) + " bytes need exactly " + str(s.total));
  g.vertices = bytes.subspan(size_t(s.vertex_begin), size_t(s.vertex_bytes));
  g.indices = bytes.subspan(size_t(s.index_begin), size_t(s.index_bytes));
  check_indices(g);
  return g;
}

std::vector<uint8_t> encode_texture_chunk(const TextureChunk& t) {
  check_tex_header(t.width, t.height, t.format, t.levels.size());
  const uint32_t count = uint32_t(t.levels.size());
  uint64_t at = align_up(kTexHeaderSize + 8 * uint64_t(count), 64);
  std::vector<uint64_t> begin(count);
  for (uint32_t k = 0; k < count; ++k) {
    uint64_t want = expected_level_size(t.width, t.height, t.format, k);
    if (t.levels[k].size() != want)
      tex_fail("level " + str(k) + " is " + str(t.levels[k].size()) + " bytes, expected " +
               str(want));
    begin[k] = at;
    at += want;
    if (k + 1 < count) at = align_up(at, 64);
  }
  std::vector<uint8_t> out(at, 0);
  uint8_t* p = out.data();
  store_u32(p + 0, t.width);
  store_u32(p + 4, t.height);
  store_u32(p + 8, uint32_t(t.format));
  store_u32(p + 12, count);
  for (uint32_t k = 0; k < count; ++k) {
    store_u64(p + kTexHeaderSize + 8 * k, t.levels[k].size());
    std::memcpy(p + begin[k], t.levels[k].data(), t.levels[k].size());
  }
  return out;
}

TextureChunk parse_texture_chunk(std::span<const uint8_t> bytes) {
  if (bytes.size() < kTexHeaderSize)
    tex_fail(str(bytes.size()) + " bytes, shorter than the " + str(kTexHeaderSize) +
             "-byte header");
  const uint8_t* p = bytes.data();
  TextureChunk t;
  t.width = load_u32(p + 0);
  t.height = load_u32(p + 4);
  t.format = PixelFormat(load_u32(p + 8));
  uint32_t count = load_u32(p + 12);
  check_tex_header(t.width, t.height, t.format, count);  // count <= 17 from here on
  uint64_t at = align_up(kTexHeaderSize + 8 * uint64_t(count), 64);
  if (bytes.size() < kTexHeaderSize + 8 * uint64_t(count))
    tex_fail(str(bytes.size()) + " bytes, too short for " + str(count) + " level sizes");
  for (uint32_t k = 0; k < count; ++k) {
    uint64_t size = load_u64(p + kTexHeaderSize + 8 * k);
    uint64_t want = expected_level_size(t.width, t.height, t.format, k);
    if (size != want)
      tex_fail("level " + str(k) + " says " + str(size) + " bytes, expected " + str(want));
    if (at > bytes.size() || size > bytes.size() - at)
      tex_fail("level " + str(k) + " (" + str(size) + " bytes at " + str(at) +
               ") runs past the end of the chunk (" + str(bytes.size()) + " bytes)");
    t.levels.push_back(bytes.subspan(size_t(at), size_t(size)));
    at += size;
    if (k + 1 < count) at = align_up(at, 64);
  }
  if (at != bytes.size()) tex_fail(str(bytes.size()) + " bytes, but the levels end at " + str(at));
  return t;
}

}  // namespace kiln
