#include "packer/vertex_layout.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>

// Imath's half without its float lookup table, so that nothing beyond the
// header is needed.
#define IMATH_HALF_NO_LOOKUP_TABLE
#include <Imath/half.h>

#include "packer/surface_attributes.h"

namespace kiln {

// Vertex bytes are little-endian in a GeoBuffer; they are written here by
// copying host values.
static_assert(std::endian::native == std::endian::little);

namespace {

// Adding +0 turns -0 into +0, so that corners differing only in the sign of a
// zero deduplicate (deduplication compares bytes).
float canonical(float v) {
  return v + 0.0f;
}

float sign_not_zero(float v) {
  return v < 0.0f ? -1.0f : 1.0f;
}

const SurfaceAttribute& surface_attribute(const std::string& semantic) {
  const SurfaceAttribute* a = find_surface_attribute(semantic);
  if (!a)
    throw std::runtime_error("unknown vertex attribute '" + semantic + "' (expected one of " +
                             surface_attribute_names() + ")");
  return *a;
}

VertexFormat format_of(Surface id, const ProgramOptions& o) {
  switch (id) {
    case Surface::position:
      return o.position == PositionStorage::float32 ? VertexFormat::Float32x3
                                                    : VertexFormat::Unorm16x4;
    case Surface::normal:
      return o.normal == NormalStorage::float32 ? VertexFormat::Float32x3
             : o.normal == NormalStorage::oct16 ? VertexFormat::Snorm16x2
                                                : VertexFormat::Snorm8x4;
    case Surface::tangent:
      return o.normal == NormalStorage::float32 ? VertexFormat::Float32x4 : VertexFormat::Snorm8x4;
    case Surface::uv0:
    case Surface::uv1:
      return o.uv == UvStorage::float32 ? VertexFormat::Float32x2 : VertexFormat::Float16x2;
    case Surface::color0:
      break;
  }
  return o.color == ColorStorage::float32 ? VertexFormat::Float32x4 : VertexFormat::Unorm8x4;
}

void put_floats(uint8_t* out, const float* v, int n) {
  float c[4];
  for (int i = 0; i < n; ++i) c[i] = canonical(v[i]);
  std::memcpy(out, c, sizeof(float) * size_t(n));
}

template <typename T>
void put(uint8_t* out, const T* v, int n) {
  std::memcpy(out, v, sizeof(T) * size_t(n));
}

template <typename T>
void get(const uint8_t* in, T* v, int n) {
  std::memcpy(v, in, sizeof(T) * size_t(n));
}

glm::vec4 values_of(const CornerValues& v, Surface id) {
  switch (id) {
    case Surface::position:
      return glm::vec4(v.position, 0.0f);
    case Surface::normal:
      return glm::vec4(v.normal, 0.0f);
    case Surface::tangent:
      return v.tangent;
    case Surface::uv0:
      return glm::vec4(v.uv0, 0.0f, 0.0f);
    case Surface::uv1:
      return glm::vec4(v.uv1, 0.0f, 0.0f);
    case Surface::color0:
      break;
  }
  return v.color0;
}

}  // namespace

VertexLayout make_vertex_layout(const std::vector<std::string>& attributes,
                                const ProgramOptions& options) {
  VertexLayout layout;
  uint32_t at = 0;
  for (const std::string& s : attributes) {
    if (layout.find(s)) throw std::runtime_error("vertex attribute '" + s + "' is listed twice");
    const VertexFormat f = format_of(surface_attribute(s).id, options);
    layout.attributes.push_back({s, f, at});
    at += (vertex_format_size(f) + 3) / 4 * 4;
  }
  layout.stride = at;
  return layout;
}

CornerValues corner_values(const Mesh& mesh, uint32_t corner, const glm::vec3& flat_normal) {
  CornerValues v;
  v.position = mesh.positions[mesh.corner_vertex[corner]];
  v.normal = mesh.corner_normal.empty() ? flat_normal : mesh.corner_normal[corner];
  if (!mesh.corner_tangent.empty()) v.tangent = mesh.corner_tangent[corner];
  if (!mesh.corner_uv0.empty()) v.uv0 = mesh.corner_uv0[corner];
  if (!mesh.corner_uv1.empty()) v.uv1 = mesh.corner_uv1[corner];
  if (!mesh.corner_color.empty()) v.color0 = mesh.corner_color[corner];
  return v;
}

PositionDecode position_decode_for(const glm::vec3& min, const glm::vec3& max) {
  PositionDecode d;
  d.offset = min;
  for (int k = 0; k < 3; ++k) d.scale[k] = max[k] > min[k] ? max[k] - min[k] : 1.0f;
  return d;
}

// The octahedral mapping of Cigolle et al. 2014 ("A Survey of Efficient
// Representations for Independent Unit Vectors"), rounded to nearest.
// meshoptimizer 0.18 has no two-component encoder: meshopt_encodeFilterOct
// writes four components with its own scaling for its filter pipeline.
void encode_oct16(const glm::vec3& n, int16_t out[2]) {
  const float l1 = std::fabs(n.x) + std::fabs(n.y) + std::fabs(n.z);
  float x = l1 > 0.0f ? n.x / l1 : 0.0f;
  float y = l1 > 0.0f ? n.y / l1 : 0.0f;
  if (l1 > 0.0f && n.z < 0.0f) {
    const float ox = x;
    x = (1.0f - std::fabs(y)) * sign_not_zero(ox);
    y = (1.0f - std::fabs(ox)) * sign_not_zero(y);
  }
  out[0] = encode_snorm16(x);
  out[1] = encode_snorm16(y);
}

glm::vec3 decode_oct16(const int16_t in[2]) {
  float x = std::max(float(in[0]) / 32767.0f, -1.0f);
  float y = std::max(float(in[1]) / 32767.0f, -1.0f);
  const float z = 1.0f - std::fabs(x) - std::fabs(y);
  if (z < 0.0f) {
    const float ox = x;
    x = (1.0f - std::fabs(y)) * sign_not_zero(ox);
    y = (1.0f - std::fabs(ox)) * sign_not_zero(y);
  }
  glm::vec3 v(x, y, z);
  const float len = glm::length(v);
  return len > 0.0f ? v / len : glm::vec3(0.0f, 0.0f, 1.0f);
}

int8_t encode_snorm8(float v) {
  return int8_t(std::lround(std::clamp(v, -1.0f, 1.0f) * 127.0f));
}

int16_t encode_snorm16(float v) {
  return int16_t(std::lround(std::clamp(v, -1.0f, 1.0f) * 32767.0f));
}

uint16_t encode_unorm16(float v) {
  return uint16_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 65535.0f));
}

uint8_t encode_unorm8(float v) {
  return uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
}

uint16_t encode_half(float v) {
  return Imath::half(canonical(v)).bits();
}

float decode_half(uint16_t bits) {
  Imath::half h;
  h.setBits(bits);
  return float(h);
}

void write_vertex(const VertexLayout& layout, const CornerValues& v, const PositionDecode& decode,
                  uint8_t* out) {
  std::memset(out, 0, layout.stride);
  for (const VertexAttribute& a : layout.attributes) {
    uint8_t* p = out + a.offset;
    const Surface id = surface_attribute(a.semantic).id;
    const glm::vec4 x = values_of(v, id);
    switch (a.format) {
      case VertexFormat::Float32x2:
      case VertexFormat::Float32x3:
      case VertexFormat::Float32x4:
      case VertexFormat::Float32x1:
        put_floats(p, &x[0], int(vertex_format_size(a.format) / 4));
        break;
      case VertexFormat::Float16x2:
      case VertexFormat::Float16x4: {
        uint16_t h[4];
        const int n = a.format == VertexFormat::Float16x2 ? 2 : 4;
        for (int i = 0; i < n; ++i) {
          h[i] = encode_half(x[i]);
          // Exponent all ones: a finite value beyond the half range (65504).
          if ((h[i] & 0x7c00) == 0x7c00 && std::isfinite(x[i]))
            throw std::runtime_error(fmt::format(
                "{} value {} is beyond the range of half floats (65504); store it as float32 "
                "(\"vertex\": {{\"uv\": \"float32\"}})",
                a.semantic, x[i]));
        }
        put(p, h, n);
        break;
      }
      case VertexFormat::Unorm16x4: {
        uint16_t q[4] = {0, 0, 0, 0};
        for (int k = 0; k < 3; ++k)
          q[k] = encode_unorm16((x[k] - decode.offset[k]) / decode.scale[k]);
        put(p, q, 4);
        break;
      }
      case VertexFormat::Snorm16x2: {
        int16_t q[2];
        encode_oct16(glm::vec3(x), q);
        put(p, q, 2);
        break;
      }
      case VertexFormat::Snorm8x4: {
        int8_t q[4] = {encode_snorm8(x.x), encode_snorm8(x.y), encode_snorm8(x.z), 0};
        if (id == Surface::tangent) q[3] = x.w < 0.0f ? -127 : 127;
        put(p, q, 4);
        break;
      }
      case VertexFormat::Unorm8x4: {
        uint8_t q[4];
        for (int i = 0; i < 4; ++i) q[i] = encode_unorm8(x[i]);
        put(p, q, 4);
        break;
      }
      case VertexFormat::Uint32x1:
      case VertexFormat::Uint32x4:
        throw std::runtime_error("vertex attribute '" + a.semantic +
                                 "' has an integer format, which corners do not fill");
    }
  }
}

glm::vec4 read_attribute(const VertexLayout& layout, const uint8_t* element,
                         const std::string& semantic, const PositionDecode& decode) {
  const VertexAttribute* a = layout.find(semantic);
  if (!a) throw std::runtime_error("layout has no '" + semantic + "' attribute");
  return read_attribute(*a, element, decode);
}

glm::vec4 read_attribute(const VertexAttribute& attribute, const uint8_t* element,
                         const PositionDecode& decode) {
  const VertexAttribute* a = &attribute;
  const uint8_t* p = element + a->offset;
  glm::vec4 out(0.0f);
  switch (a->format) {
    case VertexFormat::Float32x2:
    case VertexFormat::Float32x3:
    case VertexFormat::Float32x4:
    case VertexFormat::Float32x1:
      get(p, &out[0], int(vertex_format_size(a->format) / 4));
      break;
    case VertexFormat::Float16x2:
    case VertexFormat::Float16x4: {
      uint16_t h[4];
      const int n = a->format == VertexFormat::Float16x2 ? 2 : 4;
      get(p, h, n);
      for (int i = 0; i < n; ++i) out[i] = decode_half(h[i]);
      break;
    }
    case VertexFormat::Unorm16x4: {
      uint16_t q[4];
      get(p, q, 4);
      for (int k = 0; k < 3; ++k)
        out[k] = decode.offset[k] + decode.scale[k] * (float(q[k]) / 65535.0f);
      break;
    }
    case VertexFormat::Snorm16x2: {
      int16_t q[2];
      get(p, q, 2);
      out = glm::vec4(decode_oct16(q), 0.0f);
      break;
    }
    case VertexFormat::Snorm8x4: {
      int8_t q[4];
      get(p, q, 4);
      for (int i = 0; i < 4; ++i) out[i] = std::max(float(q[i]) / 127.0f, -1.0f);
      break;
    }
    case VertexFormat::Unorm8x4: {
      uint8_t q[4];
      get(p, q, 4);
      for (int i = 0; i < 4; ++i) out[i] = float(q[i]) / 255.0f;
      break;
    }
    case VertexFormat::Uint32x1:
    case VertexFormat::Uint32x4: {
      uint32_t q[4] = {0, 0, 0, 0};
      get(p, q, a->format == VertexFormat::Uint32x1 ? 1 : 4);
      for (int i = 0; i < 4; ++i) out[i] = float(q[i]);
      break;
    }
  }
  return out;
}

}  // namespace kiln
