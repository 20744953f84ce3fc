#include "formats/pack/pack_chunks.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "formats/pack/pack_bytes.h"

namespace kiln {

namespace {

using namespace pack_bytes;

// GeoBuffer chunk: fixed header, 16 bytes per attribute, then per stream a
// 48-byte header and its attributes.
constexpr uint32_t kGeoHeaderSize = 128;
constexpr uint32_t kGeoAttributeSize = 16;
constexpr uint32_t kGeoStreamHeaderSize = 48;
constexpr uint32_t kProgramField = kMaxProgramName + 1;
constexpr uint32_t kStreamNameField = kMaxStreamName + 1;
// Quad index chunk: 16-byte header, then the indices.
constexpr uint32_t kQuadHeaderSize = 16;
// Texture chunk: 16 bytes, then one u64 size per level.
constexpr uint32_t kTexHeaderSize = 16;

[[noreturn]] void geo_fail(const std::string& why) {
  throw PackError("geobuffer chunk: " + why);
}
[[noreturn]] void quad_fail(const std::string& why) {
  throw PackError("quad index chunk: " + why);
}
[[noreturn]] void tex_fail(const std::string& why) {
  throw PackError("texture chunk: " + why);
}

std::string str(uint64_t v) {
  return std::to_string(v);
}

uint64_t descriptor_size(const GeoBufferChunk& g) {
  uint64_t n = kGeoHeaderSize + uint64_t(g.attributes.size()) * kGeoAttributeSize;
  for (const GeoStreamDesc& st : g.streams)
    n += kGeoStreamHeaderSize + uint64_t(st.attributes.size()) * kGeoAttributeSize;
  return n;
}

// Where the sections start, from the counts alone: readers compute them rather
// than trusting stored offsets. Each section starts 64-byte aligned.
void compute_sections(GeoChunkLayout& l) {
  const GeoBufferChunk& g = l.chunk;
  std::vector<uint64_t> sizes;
  sizes.push_back(uint64_t(g.vertex_count) * g.stride);  // < 2^40, no overflow
  sizes.push_back(g.index_source == IndexSourceKind::Own ? uint64_t(g.index_count) * g.index_size
                                                         : 0);
  for (const GeoStreamDesc& st : g.streams) sizes.push_back(uint64_t(st.count) * st.stride);
  uint64_t at = l.descriptor_end;
  l.sections.clear();
  for (uint64_t size : sizes) {
    at = align_up(at, 64);
    l.sections.push_back({at, size});
    at += size;
  }
  l.total = at;
}

bool finite3(const float* v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

void check_name(const std::string& name, uint32_t max, const std::string& what) {
  if (name.empty() || name.size() > max)
    geo_fail(what + " must be 1 to " + str(max) + " bytes, got " + str(name.size()));
  if (name.find('\0') != std::string::npos) geo_fail(what + " contains a NUL");
}

void check_attribute_layout(const std::vector<GeoAttributeDesc>& attributes, uint32_t stride,
                            const std::string& where) {
  if (attributes.empty() || attributes.size() > kMaxGeoAttributes)
    geo_fail(where + "attribute count must be 1 to " + str(kMaxGeoAttributes) + ", got " +
             str(attributes.size()));
  if (stride == 0 || stride > kMaxGeoStride || stride % 4 != 0)
    geo_fail(where + "stride " + str(stride) + " is not a multiple of 4 in [4, " +
             str(kMaxGeoStride) + "]");
  for (size_t a = 0; a < attributes.size(); ++a) {
    const GeoAttributeDesc& at = attributes[a];
    std::string which = where + "attribute " + str(a) + ": ";
    if (!semantic_name(at.semantic))
      geo_fail(which + "unknown semantic " + str(uint32_t(at.semantic)));
    uint32_t size = attribute_format_size(at.format);
    if (size == 0) geo_fail(which + "unknown format " + str(uint32_t(at.format)));
    uint32_t align = attribute_component_size(at.format);
    if (at.offset % align != 0)
      geo_fail(which + "offset " + str(at.offset) + " is not a multiple of its " + str(align) +
               "-byte component size");
    if (uint64_t(at.offset) + size > stride)
      geo_fail(which + "offset " + str(at.offset) + " puts its " + str(size) +
               "-byte value outside the " + str(stride) + "-byte stride");
    for (size_t b = 0; b < a; ++b)
      if (attributes[b].semantic == at.semantic)
        geo_fail(which + "semantic " + semantic_name(at.semantic) + " appears twice");
  }
}

// The checks shared by encode and parse, on everything but the byte spans.
void check_geo_layout(const GeoBufferChunk& g) {
  check_name(g.program, kMaxProgramName, "program name");
  if (g.primitive != PrimitiveKind::Triangles && g.primitive != PrimitiveKind::Lines &&
      g.primitive != PrimitiveKind::Points)
    geo_fail("unknown primitive " + str(uint32_t(g.primitive)));
  if ((g.flags & ~kGeoFlagDynamic) != 0) geo_fail("unknown flags " + str(g.flags));
  check_attribute_layout(g.attributes, g.stride, "");
  if (!finite3(g.position_offset) || !finite3(g.position_scale))
    geo_fail("position decode offset or scale is not finite");
  if (g.index_size != 2 && g.index_size != 4)
    geo_fail("index size " + str(g.index_size) + " is neither 2 nor 4");
  uint32_t per = g.primitive == PrimitiveKind::Triangles ? 3
                 : g.primitive == PrimitiveKind::Lines   ? 2
                                                         : 1;
  if (g.index_count % per != 0)
    geo_fail("index count " + str(g.index_count) + " is not a multiple of " + str(per));
  if (g.index_source == IndexSourceKind::SharedQuads) {
    if (g.primitive != PrimitiveKind::Triangles) geo_fail("shared quad indices need triangles");
    if (g.vertex_count % 4 != 0)
      geo_fail("shared quad indices need a vertex count that is a multiple of 4, got " +
               str(g.vertex_count));
    if (uint64_t(g.index_count) != uint64_t(g.vertex_count) / 4 * 6)
      geo_fail("shared quad indices: index count " + str(g.index_count) + " is not 6 * " +
               str(g.vertex_count / 4) + " quads");
  } else if (g.index_source != IndexSourceKind::Own) {
    geo_fail("unknown index source " + str(uint32_t(g.index_source)));
  }
  if (g.streams.size() > kMaxGeoStreams)
    geo_fail("stream count must be at most " + str(kMaxGeoStreams) + ", got " +
             str(g.streams.size()));
  for (size_t k = 0; k < g.streams.size(); ++k) {
    const GeoStreamDesc& st = g.streams[k];
    std::string where = "stream " + str(k) + ": ";
    check_name(st.name, kMaxStreamName, where + "name");
    for (size_t j = 0; j < k; ++j)
      if (g.streams[j].name == st.name) geo_fail(where + "name '" + st.name + "' appears twice");
    check_attribute_layout(st.attributes, st.stride, where + "'" + st.name + "' ");
  }
}

void check_indices(const GeoBufferChunk& g) {
  const uint8_t* p = g.indices.data();
  for (uint32_t i = 0; i < uint32_t(g.indices.size() / g.index_size); ++i) {
    uint32_t v = g.index_size == 2
                     ? uint32_t(p[2 * size_t(i)]) | uint32_t(p[2 * size_t(i) + 1]) << 8
                     : load_u32(p + 4 * size_t(i));
    if (v >= g.vertex_count)
      geo_fail("index " + str(i) + " is " + str(v) + ", not below the vertex count " +
               str(g.vertex_count));
  }
}

void store_attributes(uint8_t* e, const std::vector<GeoAttributeDesc>& attributes) {
  for (const GeoAttributeDesc& a : attributes) {
    store_u32(e + 0, uint32_t(a.semantic));
    store_u32(e + 4, uint32_t(a.format));
    store_u32(e + 8, a.offset);
    e += kGeoAttributeSize;
  }
}

// Reads a NUL-padded name field of `field` bytes.
std::string load_name(const uint8_t* p, uint32_t field, const std::string& what) {
  const void* nul = std::memchr(p, 0, field);
  if (!nul) geo_fail(what + " is not NUL-terminated");
  size_t len = size_t(static_cast<const uint8_t*>(nul) - p);
  for (size_t k = len; k < field; ++k)
    if (p[k] != 0) geo_fail(what + " padding is not zero");
  return std::string(reinterpret_cast<const char*>(p), len);
}

// Reads `count` attribute entries at `at`, checking they lie inside `bytes`.
std::vector<GeoAttributeDesc> load_attributes(std::span<const uint8_t> bytes, uint64_t& at,
                                              uint32_t count, const std::string& where) {
  if (count == 0 || count > kMaxGeoAttributes)
    geo_fail(where + "attribute count must be 1 to " + str(kMaxGeoAttributes) + ", got " +
             str(count));
  if (bytes.size() < at + uint64_t(count) * kGeoAttributeSize)
    geo_fail(where + str(bytes.size()) + " bytes, too short for " + str(count) + " attributes");
  std::vector<GeoAttributeDesc> out;
  for (uint32_t a = 0; a < count; ++a) {
    const uint8_t* e = bytes.data() + at;
    if (load_u32(e + 12) != 0)
      geo_fail(where + "attribute " + str(a) + ": reserved bytes are not zero");
    out.push_back(
        {AttributeSemantic(load_u32(e)), AttributeFormat(load_u32(e + 4)), load_u32(e + 8)});
    at += kGeoAttributeSize;
  }
  return out;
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
  static const char* const names[kMaxAttributeSemantic + 1] = {
      nullptr,        "position",     "normal",     "tangent",       "uv0",       "uv1",
      "color0",       "center",       "corner",     "size",          "other_end", "side",
      "face_normal0", "face_normal1", "edge_flags", "vertex_normal", "plane",     "edge"};
  uint32_t id = uint32_t(semantic);
  return id <= kMaxAttributeSemantic ? names[id] : nullptr;
}

std::optional<AttributeSemantic> semantic_from_name(std::string_view name) {
  for (uint32_t id = 1; id <= kMaxAttributeSemantic; ++id)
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
    case AttributeFormat::Float32x1:
      return 4;
    case AttributeFormat::Float16x2:
      return 4;
    case AttributeFormat::Float16x4:
      return 8;
    case AttributeFormat::Unorm16x4:
      return 8;
    case AttributeFormat::Snorm16x2:
      return 4;
    case AttributeFormat::Snorm8x4:
      return 4;
    case AttributeFormat::Unorm8x4:
      return 4;
    case AttributeFormat::Uint32x1:
      return 4;
    case AttributeFormat::Uint32x4:
      return 16;
  }
  return 0;
}

uint32_t attribute_component_size(AttributeFormat format) {
  switch (format) {
    case AttributeFormat::Float32x2:
    case AttributeFormat::Float32x3:
    case AttributeFormat::Float32x4:
    case AttributeFormat::Float32x1:
    case AttributeFormat::Uint32x1:
    case AttributeFormat::Uint32x4:
      return 4;
    case AttributeFormat::Float16x2:
    case AttributeFormat::Float16x4:
    case AttributeFormat::Unorm16x4:
    case AttributeFormat::Snorm16x2:
      return 2;
    case AttributeFormat::Snorm8x4:
    case AttributeFormat::Unorm8x4:
      return 1;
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
  GeoChunkLayout l;
  l.chunk = g;
  l.descriptor_end = descriptor_size(g);
  compute_sections(l);
  if (g.vertices.size() != l.sections[0].size)
    geo_fail("vertex bytes are " + str(g.vertices.size()) + ", expected " +
             str(l.sections[0].size));
  if (g.indices.size() != l.sections[1].size)
    geo_fail("index bytes are " + str(g.indices.size()) + ", expected " + str(l.sections[1].size));
  for (size_t k = 0; k < g.streams.size(); ++k)
    if (g.streams[k].bytes.size() != l.sections[2 + k].size)
      geo_fail("stream " + str(k) + " '" + g.streams[k].name +
               "': " + str(g.streams[k].bytes.size()) + " bytes, expected " +
               str(l.sections[2 + k].size) + " (" + str(g.streams[k].count) + " elements of " +
               str(g.streams[k].stride) + " bytes)");
  check_indices(g);

  std::vector<uint8_t> out(l.total, 0);
  uint8_t* p = out.data();
  std::memcpy(p, g.program.data(), g.program.size());
  store_u32(p + 32, g.material);
  store_u32(p + 36, uint32_t(g.primitive));
  store_u32(p + 40, uint32_t(g.attributes.size()));
  store_u32(p + 44, g.stride);
  store_u32(p + 48, g.vertex_count);
  store_u32(p + 52, g.index_size);
  store_u32(p + 56, g.index_count);
  store_u32(p + 60, g.flags);
  for (int k = 0; k < 3; ++k) {
    store_f32(p + 64 + 4 * k, g.bounds_min[k]);
    store_f32(p + 76 + 4 * k, g.bounds_max[k]);
    store_f32(p + 88 + 4 * k, g.position_offset[k]);
    store_f32(p + 100 + 4 * k, g.position_scale[k]);
  }
  store_u32(p + 112, uint32_t(g.index_source));
  store_u32(p + 116, uint32_t(g.streams.size()));
  uint8_t* e = p + kGeoHeaderSize;
  store_attributes(e, g.attributes);
  e += g.attributes.size() * kGeoAttributeSize;
  for (const GeoStreamDesc& st : g.streams) {
    std::memcpy(e, st.name.data(), st.name.size());
    store_u32(e + 32, uint32_t(st.attributes.size()));
    store_u32(e + 36, st.stride);
    store_u32(e + 40, st.count);
    store_attributes(e + kGeoStreamHeaderSize, st.attributes);
    e += kGeoStreamHeaderSize + st.attributes.size() * kGeoAttributeSize;
  }
  auto put = [&](const GeoSection& sec, std::span<const uint8_t> b) {
    if (!b.empty()) std::memcpy(p + sec.begin, b.data(), b.size());
  };
  put(l.sections[0], g.vertices);
  put(l.sections[1], g.indices);
  for (size_t k = 0; k < g.streams.size(); ++k) put(l.sections[2 + k], g.streams[k].bytes);
  return out;
}

GeoChunkLayout parse_geobuffer_layout(std::span<const uint8_t> bytes) {
  if (bytes.size() < kGeoHeaderSize)
    geo_fail(str(bytes.size()) + " bytes, shorter than the " + str(kGeoHeaderSize) +
             "-byte header");
  const uint8_t* p = bytes.data();
  GeoChunkLayout l;
  GeoBufferChunk& g = l.chunk;
  g.program = load_name(p, kProgramField, "program name");
  g.material = load_u32(p + 32);
  g.primitive = PrimitiveKind(load_u32(p + 36));
  uint32_t attribute_count = load_u32(p + 40);
  g.stride = load_u32(p + 44);
  g.vertex_count = load_u32(p + 48);
  g.index_size = load_u32(p + 52);
  g.index_count = load_u32(p + 56);
  g.flags = load_u32(p + 60);
  for (int k = 0; k < 3; ++k) {
    g.bounds_min[k] = load_f32(p + 64 + 4 * k);
    g.bounds_max[k] = load_f32(p + 76 + 4 * k);
    g.position_offset[k] = load_f32(p + 88 + 4 * k);
    g.position_scale[k] = load_f32(p + 100 + 4 * k);
  }
  g.index_source = IndexSourceKind(load_u32(p + 112));
  uint32_t stream_count = load_u32(p + 116);
  if (load_u64(p + 120) != 0) geo_fail("reserved bytes are not zero");
  if (stream_count > kMaxGeoStreams)
    geo_fail("stream count must be at most " + str(kMaxGeoStreams) + ", got " + str(stream_count));
  uint64_t at = kGeoHeaderSize;
  g.attributes = load_attributes(bytes, at, attribute_count, "");
  for (uint32_t k = 0; k < stream_count; ++k) {
    std::string where = "stream " + str(k) + ": ";
    if (bytes.size() < at + kGeoStreamHeaderSize)
      geo_fail(where + str(bytes.size()) + " bytes, too short for its header");
    const uint8_t* e = p + at;
    GeoStreamDesc st;
    st.name = load_name(e, kStreamNameField, where + "name");
    uint32_t count = load_u32(e + 32);
    st.stride = load_u32(e + 36);
    st.count = load_u32(e + 40);
    if (load_u32(e + 44) != 0) geo_fail(where + "reserved bytes are not zero");
    at += kGeoStreamHeaderSize;
    st.attributes = load_attributes(bytes, at, count, where);
    g.streams.push_back(std::move(st));
  }
  check_geo_layout(g);
  l.descriptor_end = at;
  compute_sections(l);
  return l;
}

GeoBufferChunk parse_geobuffer_chunk(std::span<const uint8_t> bytes) {
  GeoChunkLayout l = parse_geobuffer_layout(bytes);
  GeoBufferChunk& g = l.chunk;
  if (bytes.size() != l.total)
    geo_fail(str(bytes.size()) + " bytes, but " + str(g.vertex_count) + " vertices of " +
             str(g.stride) + " bytes, " + str(l.sections[1].size / g.index_size) + " indices of " +
             str(g.index_size) + " bytes and " + str(g.streams.size()) + " streams need exactly " +
             str(l.total));
  uint64_t gap = l.descriptor_end;
  for (const GeoSection& sec : l.sections) {
    for (uint64_t k = gap; k < sec.begin; ++k)
      if (bytes[size_t(k)] != 0) geo_fail("padding byte " + str(k) + " is not zero");
    gap = sec.begin + sec.size;
  }
  auto section = [&](size_t k) {
    return bytes.subspan(size_t(l.sections[k].begin), size_t(l.sections[k].size));
  };
  g.vertices = section(0);
  g.indices = section(1);
  for (size_t k = 0; k < g.streams.size(); ++k) g.streams[k].bytes = section(2 + k);
  check_indices(g);
  return g;
}

std::vector<uint8_t> encode_quad_index_chunk(uint32_t quad_count, uint32_t index_size) {
  if (index_size != 2 && index_size != 4)
    quad_fail("index size " + str(index_size) + " is neither 2 nor 4");
  const uint64_t vertices = uint64_t(quad_count) * 4;
  if (vertices > (index_size == 2 ? 65536u : uint64_t(UINT32_MAX) + 1) ||
      uint64_t(quad_count) * 6 > UINT32_MAX)
    quad_fail(str(quad_count) + " quads do not fit " + str(index_size) + "-byte indices");
  const uint64_t count = uint64_t(quad_count) * 6;
  std::vector<uint8_t> out(kQuadHeaderSize + count * index_size, 0);
  uint8_t* p = out.data();
  store_u32(p + 0, index_size);
  store_u32(p + 4, quad_count);
  store_u32(p + 8, uint32_t(count));
  uint8_t* at = p + kQuadHeaderSize;
  static const uint32_t corner[6] = {0, 1, 2, 0, 2, 3};
  for (uint32_t q = 0; q < quad_count; ++q)
    for (uint32_t c : corner) {
      uint32_t v = 4 * q + c;
      if (index_size == 2) {
        at[0] = uint8_t(v);
        at[1] = uint8_t(v >> 8);
      } else {
        store_u32(at, v);
      }
      at += index_size;
    }
  return out;
}

QuadIndexChunk parse_quad_index_chunk(std::span<const uint8_t> bytes) {
  if (bytes.size() < kQuadHeaderSize)
    quad_fail(str(bytes.size()) + " bytes, shorter than the " + str(kQuadHeaderSize) +
              "-byte header");
  const uint8_t* p = bytes.data();
  QuadIndexChunk q;
  q.index_size = load_u32(p);
  q.quad_count = load_u32(p + 4);
  if (q.index_size != 2 && q.index_size != 4)
    quad_fail("index size " + str(q.index_size) + " is neither 2 nor 4");
  if (uint64_t(load_u32(p + 8)) != uint64_t(q.quad_count) * 6)
    quad_fail("index count " + str(load_u32(p + 8)) + " is not 6 * " + str(q.quad_count) +
              " quads");
  if (load_u32(p + 12) != 0) quad_fail("reserved bytes are not zero");
  std::vector<uint8_t> want = encode_quad_index_chunk(q.quad_count, q.index_size);
  if (bytes.size() != want.size())
    quad_fail(str(bytes.size()) + " bytes, expected " + str(want.size()));
  if (std::memcmp(bytes.data(), want.data(), want.size()) != 0)
    quad_fail("indices do not follow the quad pattern");
  q.indices = bytes.subspan(kQuadHeaderSize);
  return q;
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

const char* codec_name(Codec c) {
  switch (c) {
    case Codec::None:
      return "none";
    case Codec::Zstd:
      return "zstd";
    case Codec::MeshoptVertexIndex:
      return "meshopt";
    case Codec::MeshoptZstd:
      return "meshopt_zstd";
    case Codec::Draco:
      return "draco";
  }
  return "?";
}

const char* attribute_format_name(AttributeFormat f) {
  switch (f) {
    case AttributeFormat::Float32x2:
      return "float32x2";
    case AttributeFormat::Float32x3:
      return "float32x3";
    case AttributeFormat::Float32x4:
      return "float32x4";
    case AttributeFormat::Float32x1:
      return "float32";
    case AttributeFormat::Float16x2:
      return "float16x2";
    case AttributeFormat::Float16x4:
      return "float16x4";
    case AttributeFormat::Unorm16x4:
      return "unorm16x4";
    case AttributeFormat::Snorm16x2:
      return "snorm16x2";
    case AttributeFormat::Snorm8x4:
      return "snorm8x4";
    case AttributeFormat::Unorm8x4:
      return "unorm8x4";
    case AttributeFormat::Uint32x1:
      return "uint32";
    case AttributeFormat::Uint32x4:
      return "uint32x4";
  }
  return "?";
}

}  // namespace kiln
