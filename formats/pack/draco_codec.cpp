#include "formats/pack/draco_codec.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <memory>

#include <draco/compression/decode.h>
#include <draco/compression/expert_encode.h>
#include <draco/core/draco_version.h>
#include <draco/mesh/mesh.h>

#include "formats/pack/pack_bytes.h"

namespace kiln {

namespace {

using namespace pack_bytes;

[[noreturn]] void fail(const std::string& why) {
  throw PackError("draco: " + why);
}

std::string str(uint64_t v) {
  return std::to_string(v);
}

// Draco's speed settings: 0 is its best compression (valence edgebreaker,
// constrained multi-parallelogram prediction).
constexpr int kEncodingSpeed = 0;
constexpr int kDecodingSpeed = 0;

// How one vertex attribute goes through Draco (SPEC.md, "Draco codec").
struct AttributePlan {
  GeoAttributeDesc desc;
  draco::GeometryAttribute::Type type = draco::GeometryAttribute::GENERIC;
  draco::DataType data_type = draco::DT_FLOAT32;
  uint32_t components = 0;      // passed to Draco
  uint32_t component_size = 0;  // bytes of one component, in the chunk and in Draco
  int quantization_bits = 0;    // float32 only; 0: the integers are kept exactly
};

bool is_float32(AttributeFormat f) {
  return f == AttributeFormat::Float32x1 || f == AttributeFormat::Float32x2 ||
         f == AttributeFormat::Float32x3 || f == AttributeFormat::Float32x4;
}

// Quantisation of float32 attributes, per semantic (the reasons are in SPEC.md).
int float_bits(AttributeSemantic s) {
  switch (s) {
    case AttributeSemantic::Position:
      return 16;
    case AttributeSemantic::Uv0:
    case AttributeSemantic::Uv1:
      return 14;
    default:  // normal, tangent, color0
      return 12;
  }
}

bool draco_semantic(AttributeSemantic s) {
  return s == AttributeSemantic::Position || s == AttributeSemantic::Normal ||
         s == AttributeSemantic::Tangent || s == AttributeSemantic::Uv0 ||
         s == AttributeSemantic::Uv1 || s == AttributeSemantic::Color0;
}

AttributePlan plan_of(const GeoAttributeDesc& a) {
  AttributePlan p;
  p.desc = a;
  const uint32_t size = attribute_format_size(a.format);
  p.component_size = attribute_component_size(a.format);
  p.components = size / p.component_size;
  if (is_float32(a.format)) {
    p.data_type = draco::DT_FLOAT32;
    p.quantization_bits = float_bits(a.semantic);
    switch (a.semantic) {
      case AttributeSemantic::Position:
        p.type = draco::GeometryAttribute::POSITION;
        break;
      case AttributeSemantic::Normal:
        if (p.components == 3) p.type = draco::GeometryAttribute::NORMAL;
        break;
      case AttributeSemantic::Uv0:
      case AttributeSemantic::Uv1:
        if (p.components == 2) p.type = draco::GeometryAttribute::TEX_COORD;
        break;
      case AttributeSemantic::Color0:
        p.type = draco::GeometryAttribute::COLOR;
        break;
      default:
        break;
    }
    return p;
  }
  // Integer and half formats: their bit patterns as integers, kept exactly.
  switch (a.format) {
    case AttributeFormat::Float16x2:
    case AttributeFormat::Float16x4:
    case AttributeFormat::Unorm16x4:
      p.data_type = draco::DT_UINT16;
      break;
    case AttributeFormat::Snorm16x2:
      p.data_type = draco::DT_INT16;
      break;
    case AttributeFormat::Snorm8x4:
      p.data_type = draco::DT_INT8;
      break;
    case AttributeFormat::Unorm8x4:
      p.data_type = draco::DT_UINT8;
      break;
    default:  // Uint32x1, Uint32x4
      p.data_type = draco::DT_UINT32;
      break;
  }
  if (a.semantic == AttributeSemantic::Position) {
    p.type = draco::GeometryAttribute::POSITION;
    if (a.format == AttributeFormat::Unorm16x4) p.components = 3;  // w is 0
  }
  return p;
}

std::vector<AttributePlan> plans_of(const GeoBufferChunk& g) {
  if (std::string why = draco_unsupported_reason(g); !why.empty()) fail(why);
  std::vector<AttributePlan> plans;
  for (const GeoAttributeDesc& a : g.attributes) plans.push_back(plan_of(a));
  return plans;
}

// One component as unsigned bits, from little-endian bytes.
uint32_t load_bits(const uint8_t* p, uint32_t size) {
  uint32_t v = 0;
  for (uint32_t i = 0; i < size; ++i) v |= uint32_t(p[i]) << (8 * i);
  return v;
}

float half_to_float(uint16_t h) {
  const uint32_t sign = uint32_t(h >> 15) << 31;
  const uint32_t exp = (h >> 10) & 31;
  const uint32_t man = h & 1023;
  if (exp == 31) return std::bit_cast<float>(sign | 0x7f800000u | man << 13);
  if (exp == 0) {
    const float f = std::ldexp(float(man), -24);
    return sign ? -f : f;
  }
  return std::bit_cast<float>(sign | (exp + 112) << 23 | man << 13);
}

// Component c of a position as a GPU decodes it (SPEC.md, format table).
float position_component(const GeoBufferChunk& g, const GeoAttributeDesc& a, const uint8_t* v,
                         uint32_t c) {
  const uint32_t cs = attribute_component_size(a.format);
  const uint32_t n = attribute_format_size(a.format) / cs;
  if (c >= n) return 0.0f;
  const uint32_t q = load_bits(v + a.offset + c * cs, cs);
  switch (a.format) {
    case AttributeFormat::Float32x1:
    case AttributeFormat::Float32x2:
    case AttributeFormat::Float32x3:
    case AttributeFormat::Float32x4:
      return std::bit_cast<float>(q);
    case AttributeFormat::Float16x2:
    case AttributeFormat::Float16x4:
      return half_to_float(uint16_t(q));
    case AttributeFormat::Unorm16x4:
      return g.position_offset[c] + g.position_scale[c] * (float(q) / 65535.0f);
    case AttributeFormat::Snorm16x2:
      return std::max(float(int16_t(q)) / 32767.0f, -1.0f);
    case AttributeFormat::Snorm8x4:
      return std::max(float(int8_t(q)) / 127.0f, -1.0f);
    case AttributeFormat::Unorm8x4:
      return float(q) / 255.0f;
    default:
      return float(q);
  }
}

// The GeoBuffer chunk of a decoded Draco mesh: `header`'s fields, layouts and
// streams with the mesh's vertices and triangles, bounds recomputed. The mesh
// must already have been checked against the plans (check_mesh).
std::vector<uint8_t> assemble(GeoBufferChunk header, const std::vector<AttributePlan>& plans,
                              const draco::Mesh& mesh) {
  const uint32_t vertex_count = header.vertex_count;
  const uint32_t index_count = header.index_count;
  std::vector<uint8_t> vertices(size_t(vertex_count) * header.stride, 0);
  uint8_t value[16];
  for (uint32_t v = 0; v < vertex_count; ++v) {
    uint8_t* dst = vertices.data() + size_t(v) * header.stride;
    for (size_t k = 0; k < plans.size(); ++k) {
      const AttributePlan& p = plans[k];
      const draco::PointAttribute* att = mesh.attribute(int32_t(k));
      att->GetValue(att->mapped_index(draco::PointIndex(v)), value);
      uint8_t* out = dst + p.desc.offset;
      for (uint32_t c = 0; c < p.components; ++c) {
        uint32_t bits = 0;
        std::memcpy(&bits, value + c * p.component_size, p.component_size);  // host order
        if constexpr (std::endian::native == std::endian::big) bits >>= 8 * (4 - p.component_size);
        if (p.data_type == draco::DT_FLOAT32 && p.desc.semantic == AttributeSemantic::Tangent &&
            c == 3)
          bits = std::bit_cast<uint32_t>(std::bit_cast<float>(bits) < 0.0f ? -1.0f : 1.0f);
        for (uint32_t i = 0; i < p.component_size; ++i)
          out[c * p.component_size + i] = uint8_t(bits >> (8 * i));
      }
    }
  }
  const uint32_t index_size = header.index_size;
  std::vector<uint8_t> indices(size_t(index_count) * index_size);
  for (uint32_t f = 0; f < index_count / 3; ++f) {
    const draco::Mesh::Face& face = mesh.face(draco::FaceIndex(f));
    for (int c = 0; c < 3; ++c) {
      const uint32_t i = face[c].value();
      uint8_t* out = indices.data() + (size_t(f) * 3 + c) * index_size;
      for (uint32_t b = 0; b < index_size; ++b) out[b] = uint8_t(i >> (8 * b));
    }
  }

  const GeoAttributeDesc* position = nullptr;
  for (const GeoAttributeDesc& a : header.attributes)
    if (a.semantic == AttributeSemantic::Position) position = &a;
  for (int c = 0; c < 3; ++c) header.bounds_min[c] = header.bounds_max[c] = 0.0f;
  for (uint32_t v = 0; v < vertex_count; ++v)
    for (uint32_t c = 0; c < 3; ++c) {
      const float x =
          position_component(header, *position, vertices.data() + size_t(v) * header.stride, c);
      header.bounds_min[c] = v == 0 ? x : std::min(header.bounds_min[c], x);
      header.bounds_max[c] = v == 0 ? x : std::max(header.bounds_max[c], x);
    }
  header.vertices = vertices;
  header.indices = indices;
  return encode_geobuffer_chunk(header);
}

// Checks a decoded mesh against the plans and the expected counts, so that
// assemble() reads only values that exist.
void check_mesh(const draco::Mesh& mesh, const std::vector<AttributePlan>& plans,
                uint32_t vertex_count, uint32_t index_count) {
  if (mesh.num_points() != vertex_count)
    fail("the mesh has " + str(mesh.num_points()) + " vertices, the header says " +
         str(vertex_count));
  if (uint64_t(mesh.num_faces()) * 3 != index_count)
    fail("the mesh has " + str(mesh.num_faces()) + " triangles, the header says " +
         str(index_count) + " indices");
  if (size_t(mesh.num_attributes()) != plans.size())
    fail("the mesh has " + str(mesh.num_attributes()) + " attributes, the layout " +
         str(plans.size()));
  for (size_t k = 0; k < plans.size(); ++k) {
    const AttributePlan& p = plans[k];
    const draco::PointAttribute* att = mesh.attribute(int32_t(k));
    const std::string which =
        std::string("attribute ") + str(k) + " (" + semantic_name(p.desc.semantic) + "): ";
    if (!att || att->attribute_type() != p.type || att->data_type() != p.data_type ||
        att->num_components() != p.components ||
        att->byte_stride() != int64_t(p.components) * p.component_size)
      fail(which + "type, data type or component count does not match the layout");
    if (!att->buffer() ||
        att->buffer()->data_size() < uint64_t(att->size()) * uint64_t(att->byte_stride()))
      fail(which + "value buffer too small");
    if (!att->is_mapping_identity() && att->indices_map_size() < vertex_count)
      fail(which + "point map too small");
    for (uint32_t v = 0; v < vertex_count; ++v)
      if (att->mapped_index(draco::PointIndex(v)).value() >= att->size())
        fail(which + "vertex " + str(v) + " maps outside the attribute's values");
  }
  for (uint32_t f = 0; f < index_count / 3; ++f) {
    const draco::Mesh::Face& face = mesh.face(draco::FaceIndex(f));
    for (int c = 0; c < 3; ++c)
      if (face[c].value() >= vertex_count)
        fail("triangle " + str(f) + " refers to vertex " + str(face[c].value()) + " of " +
             str(vertex_count));
  }
}

std::unique_ptr<draco::Mesh> decode_blob(const uint8_t* data, size_t size) {
  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(data), size);
  draco::Decoder decoder;
  auto result = decoder.DecodeMeshFromBuffer(&buffer);
  if (!result.ok()) fail("cannot decode the mesh: " + result.status().error_msg_string());
  std::unique_ptr<draco::Mesh> mesh = std::move(result).value();
  if (!mesh) fail("cannot decode the mesh");
  return mesh;
}

uint64_t stream_bytes(const GeoChunkLayout& l) {
  uint64_t sum = 0;
  for (size_t k = 2; k < l.sections.size(); ++k) sum += l.sections[k].size;
  return sum;
}

}  // namespace

std::string draco_unsupported_reason(const GeoBufferChunk& g) {
  if (g.primitive != PrimitiveKind::Triangles) return "Draco takes triangles only";
  if (g.index_source != IndexSourceKind::Own)
    return "Draco needs the GeoBuffer's own indices, not the shared quad indices";
  if (g.flags & kGeoFlagDynamic)
    return "a dynamic GeoBuffer keeps per-vertex attributes in a stream, which Draco's vertex "
           "reordering would no longer match";
  bool position = false;
  for (const GeoAttributeDesc& a : g.attributes) {
    if (!draco_semantic(a.semantic))
      return std::string("Draco takes position, normal, tangent, uv0, uv1 and color0, not ") +
             (semantic_name(a.semantic) ? semantic_name(a.semantic) : "?");
    if (a.semantic == AttributeSemantic::Position) position = true;
  }
  if (!position) return "Draco needs a position attribute";
  for (const GeoStreamDesc& s : g.streams)
    for (const GeoAttributeDesc& a : s.attributes)
      if (a.semantic == AttributeSemantic::Edge)
        return "stream '" + s.name + "' refers to vertices, which Draco reorders";
  if (g.vertex_count > kMaxDracoVertexCount || g.index_count > kMaxDracoIndexCount)
    return "more than " + str(kMaxDracoVertexCount) + " vertices or " + str(kMaxDracoIndexCount) +
           " indices";
  return "";
}

DracoEncoded encode_geobuffer_draco(std::span<const uint8_t> chunk) {
  const GeoBufferChunk g = parse_geobuffer_chunk(chunk);
  const std::vector<AttributePlan> plans = plans_of(g);
  if (g.index_count == 0) fail("an empty GeoBuffer has nothing to compress");

  draco::Mesh mesh;
  mesh.set_num_points(g.vertex_count);
  mesh.SetNumFaces(g.index_count / 3);
  for (uint32_t f = 0; f < g.index_count / 3; ++f) {
    draco::Mesh::Face face;
    for (int c = 0; c < 3; ++c)
      face[c] = draco::PointIndex(
          load_bits(g.indices.data() + (size_t(f) * 3 + c) * g.index_size, g.index_size));
    mesh.SetFace(draco::FaceIndex(f), face);
  }
  uint8_t value[16];
  for (const AttributePlan& p : plans) {
    draco::GeometryAttribute ga;
    ga.Init(p.type, nullptr, uint8_t(p.components), p.data_type, false,
            int64_t(p.components) * p.component_size, 0);
    const int id = mesh.AddAttribute(ga, true, g.vertex_count);
    draco::PointAttribute* att = mesh.attribute(id);
    for (uint32_t v = 0; v < g.vertex_count; ++v) {
      const uint8_t* src = g.vertices.data() + size_t(v) * g.stride + p.desc.offset;
      for (uint32_t c = 0; c < p.components; ++c) {
        uint32_t bits = load_bits(src + c * p.component_size, p.component_size);
        if (p.data_type == draco::DT_FLOAT32 && !std::isfinite(std::bit_cast<float>(bits)))
          fail(std::string(semantic_name(p.desc.semantic)) + " of vertex " + str(v) +
               " is not finite");
        if constexpr (std::endian::native == std::endian::big) bits <<= 8 * (4 - p.component_size);
        std::memcpy(value + c * p.component_size, &bits, p.component_size);
      }
      att->SetAttributeValue(draco::AttributeValueIndex(v), value);
    }
  }

  draco::ExpertEncoder encoder(mesh);
  encoder.SetEncodingMethod(draco::MESH_EDGEBREAKER_ENCODING);
  encoder.SetSpeedOptions(kEncodingSpeed, kDecodingSpeed);
  for (size_t k = 0; k < plans.size(); ++k)
    if (plans[k].quantization_bits > 0)
      encoder.SetAttributeQuantization(int32_t(k), plans[k].quantization_bits);
  draco::EncoderBuffer buffer;
  const draco::Status status = encoder.EncodeToBuffer(&buffer);
  if (!status.ok()) fail("encoding failed: " + status.error_msg_string());
  const uint8_t* blob = reinterpret_cast<const uint8_t*>(buffer.data());
  const size_t blob_size = buffer.size();
  if (blob_size == 0) fail("encoding gave no bytes");

  // The decoded chunk is what the reader will build from the blob.
  std::unique_ptr<draco::Mesh> back = decode_blob(blob, blob_size);
  GeoBufferChunk header = g;
  header.vertex_count = back->num_points();
  header.index_count = uint32_t(uint64_t(back->num_faces()) * 3);
  if (header.vertex_count > 65535) header.index_size = 4;
  if (header.vertex_count > kMaxDracoVertexCount || header.index_count > kMaxDracoIndexCount)
    fail("the decoded mesh is too large");
  check_mesh(*back, plans, header.vertex_count, header.index_count);
  DracoEncoded out;
  out.decoded = assemble(header, plans, *back);

  const GeoChunkLayout l = parse_geobuffer_layout(out.decoded);
  out.stored.assign(out.decoded.begin(), out.decoded.begin() + l.descriptor_end);
  out.stored.insert(out.stored.end(), blob, blob + blob_size);
  for (const GeoStreamDesc& s : g.streams)
    out.stored.insert(out.stored.end(), s.bytes.begin(), s.bytes.end());
  return out;
}

std::vector<uint8_t> decode_geobuffer_draco(std::span<const uint8_t> stored,
                                            uint64_t decoded_size) {
  const GeoChunkLayout l = parse_geobuffer_layout(stored);
  const GeoBufferChunk& g = l.chunk;
  if (l.total != decoded_size)
    fail("the GeoBuffer header implies " + str(l.total) +
         " decoded bytes, the table of contents says " + str(decoded_size));
  const std::vector<AttributePlan> plans = plans_of(g);
  const uint64_t streams = stream_bytes(l);
  if (stored.size() <= l.descriptor_end + streams)
    fail(str(stored.size()) + " stored bytes, too short for the header, descriptors, " +
         str(streams) + " stream bytes and a mesh");
  const uint64_t blob_size = stored.size() - l.descriptor_end - streams;
  const uint8_t* blob = stored.data() + l.descriptor_end;

  std::unique_ptr<draco::Mesh> mesh = decode_blob(blob, size_t(blob_size));
  check_mesh(*mesh, plans, g.vertex_count, g.index_count);

  GeoBufferChunk header = g;
  const uint8_t* at = blob + blob_size;
  for (size_t k = 0; k < header.streams.size(); ++k) {
    header.streams[k].bytes = std::span<const uint8_t>(at, size_t(l.sections[2 + k].size));
    at += l.sections[2 + k].size;
  }
  std::vector<uint8_t> out = assemble(header, plans, *mesh);
  if (out.size() != decoded_size)
    fail("decodes to " + str(out.size()) + " bytes, the table of contents says " +
         str(decoded_size));
  return out;
}

std::string draco_library_version() {
  return draco::kDracoVersion;
}

}  // namespace kiln
