#include "packer/pack_records.h"

#include "formats/pack/pack_chunks.h"

namespace kiln {

static_assert(uint32_t(VertexFormat::Float32x2) == uint32_t(AttributeFormat::Float32x2) &&
              uint32_t(VertexFormat::Float32x3) == uint32_t(AttributeFormat::Float32x3) &&
              uint32_t(VertexFormat::Float32x4) == uint32_t(AttributeFormat::Float32x4) &&
              uint32_t(VertexFormat::Float32x1) == uint32_t(AttributeFormat::Float32x1) &&
              uint32_t(VertexFormat::Float16x2) == uint32_t(AttributeFormat::Float16x2) &&
              uint32_t(VertexFormat::Float16x4) == uint32_t(AttributeFormat::Float16x4) &&
              uint32_t(VertexFormat::Unorm16x4) == uint32_t(AttributeFormat::Unorm16x4) &&
              uint32_t(VertexFormat::Snorm16x2) == uint32_t(AttributeFormat::Snorm16x2) &&
              uint32_t(VertexFormat::Snorm8x4) == uint32_t(AttributeFormat::Snorm8x4) &&
              uint32_t(VertexFormat::Unorm8x4) == uint32_t(AttributeFormat::Unorm8x4) &&
              uint32_t(VertexFormat::Uint32x1) == uint32_t(AttributeFormat::Uint32x1) &&
              uint32_t(VertexFormat::Uint32x4) == uint32_t(AttributeFormat::Uint32x4));
static_assert(uint32_t(Primitive::Triangles) == uint32_t(PrimitiveKind::Triangles) &&
              uint32_t(Primitive::Lines) == uint32_t(PrimitiveKind::Lines) &&
              uint32_t(Primitive::Points) == uint32_t(PrimitiveKind::Points));
static_assert(uint32_t(IndexSource::Own) == uint32_t(IndexSourceKind::Own) &&
              uint32_t(IndexSource::SharedQuads) == uint32_t(IndexSourceKind::SharedQuads));

namespace {

std::vector<GeoAttributeDesc> chunk_attributes(const VertexLayout& layout) {
  std::vector<GeoAttributeDesc> out;
  for (const VertexAttribute& a : layout.attributes) {
    std::optional<AttributeSemantic> s = semantic_from_name(a.semantic);
    if (!s) throw PackError("geobuffer chunk: unknown semantic '" + a.semantic + "'");
    out.push_back({*s, AttributeFormat(uint32_t(a.format)), a.offset});
  }
  return out;
}

VertexLayout layout_of(const std::vector<GeoAttributeDesc>& attributes, uint32_t stride) {
  VertexLayout layout;
  for (const GeoAttributeDesc& a : attributes)
    layout.attributes.push_back(
        {semantic_name(a.semantic), VertexFormat(uint32_t(a.format)), a.offset});
  layout.stride = stride;
  return layout;
}

}  // namespace

std::vector<uint8_t> encode_geobuffer(const GeoBuffer& geo) {
  GeoBufferChunk c;
  c.program = geo.program;
  c.material = geo.material;
  c.primitive = PrimitiveKind(uint32_t(geo.primitive));
  c.flags = geo.dynamic ? kGeoFlagDynamic : 0;
  c.attributes = chunk_attributes(geo.layout);
  c.stride = geo.layout.stride;
  c.vertex_count = geo.vertex_count;
  c.index_source = IndexSourceKind(uint32_t(geo.index_source));
  c.index_size = geo.index_size;
  c.index_count = geo.index_count;
  for (int k = 0; k < 3; ++k) {
    c.bounds_min[k] = geo.bounds_min[k];
    c.bounds_max[k] = geo.bounds_max[k];
    c.position_offset[k] = geo.position_decode.offset[k];
    c.position_scale[k] = geo.position_decode.scale[k];
  }
  c.vertices = geo.vertices;
  c.indices = geo.indices;
  for (const GeoStream& st : geo.streams)
    c.streams.push_back(
        {st.name, chunk_attributes(st.layout), st.layout.stride, st.count, st.bytes});
  return encode_geobuffer_chunk(c);
}

GeoBuffer decode_geobuffer(std::span<const uint8_t> bytes) {
  GeoBufferChunk c = parse_geobuffer_chunk(bytes);
  GeoBuffer geo;
  geo.program = c.program;
  geo.material = c.material;
  geo.primitive = Primitive(uint32_t(c.primitive));
  geo.dynamic = (c.flags & kGeoFlagDynamic) != 0;
  geo.layout = layout_of(c.attributes, c.stride);
  geo.vertex_count = c.vertex_count;
  geo.vertices.assign(c.vertices.begin(), c.vertices.end());
  geo.index_source = IndexSource(uint32_t(c.index_source));
  geo.index_size = c.index_size;
  geo.index_count = c.index_count;
  geo.indices.assign(c.indices.begin(), c.indices.end());
  for (const GeoStreamDesc& st : c.streams)
    geo.streams.push_back({st.name, layout_of(st.attributes, st.stride), st.count,
                           std::vector<uint8_t>(st.bytes.begin(), st.bytes.end())});
  geo.bounds_min = glm::vec3(c.bounds_min[0], c.bounds_min[1], c.bounds_min[2]);
  geo.bounds_max = glm::vec3(c.bounds_max[0], c.bounds_max[1], c.bounds_max[2]);
  geo.position_decode.offset =
      glm::vec3(c.position_offset[0], c.position_offset[1], c.position_offset[2]);
  geo.position_decode.scale =
      glm::vec3(c.position_scale[0], c.position_scale[1], c.position_scale[2]);
  return geo;
}

std::vector<uint8_t> encode_texture_rgba8(const uint16_t* rgba16, int w, int h, bool srgb) {
  if (w <= 0 || h <= 0 || uint32_t(w) > kMaxTextureChunkSide || uint32_t(h) > kMaxTextureChunkSide)
    throw PackError("texture chunk: size " + std::to_string(w) + "x" + std::to_string(h) +
                    " is outside 1.." + std::to_string(kMaxTextureChunkSide));
  const size_t n = size_t(w) * size_t(h) * 4;
  std::vector<uint8_t> pixels(n);
  // Nearest 8-bit value: round(v * 255 / 65535), in integers so it is exact.
  for (size_t i = 0; i < n; ++i)
    pixels[i] = uint8_t((uint32_t(rgba16[i]) * 255u + 32767u) / 65535u);
  TextureChunk t;
  t.width = uint32_t(w);
  t.height = uint32_t(h);
  t.format = srgb ? PixelFormat::RGBA8_SRGB : PixelFormat::RGBA8_UNORM;
  t.levels.push_back(pixels);
  return encode_texture_chunk(t);
}

DecodedTexture decode_texture(std::span<const uint8_t> bytes) {
  TextureChunk t = parse_texture_chunk(bytes);
  DecodedTexture out;
  out.width = int(t.width);
  out.height = int(t.height);
  out.format = t.format;
  for (std::span<const uint8_t> level : t.levels)
    out.levels.emplace_back(level.begin(), level.end());
  return out;
}

}  // namespace kiln
