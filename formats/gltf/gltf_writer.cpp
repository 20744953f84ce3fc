#include "formats/gltf/gltf_writer.h"

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <stdexcept>

#include <draco/compression/decode.h>
#include <draco/compression/expert_encode.h>
#include <draco/mesh/mesh.h>

// The JSON is built here with nlohmann::json rather than through tinygltf's
// writer: one model has to come out both as GLB and as .gltf + .bin + PNGs,
// with extension objects (KHR_draco_mesh_compression) and extras, and
// tinygltf 2.7 writes an object whose members all have default values as
// `null` (a bare node, an all-default material), which glTF forbids.
// nlohmann's objects are sorted maps, so the output is a pure function of
// the document.

namespace kiln {

namespace {

using json = nlohmann::json;

// Vertex and index bytes are copied from host memory as they are; glTF's are
// little-endian.
static_assert(std::endian::native == std::endian::little);
static_assert(sizeof(glm::vec2) == 8 && sizeof(glm::vec3) == 12 && sizeof(glm::vec4) == 16);

constexpr int kUnsignedByte = 5121;
constexpr int kShort = 5122;
constexpr int kUnsignedShort = 5123;
constexpr int kUnsignedInt = 5125;
constexpr int kFloat = 5126;
constexpr int kArrayBuffer = 34962;
constexpr int kElementArrayBuffer = 34963;
constexpr int kModeLines = 1;
constexpr int kModeTriangles = 4;

constexpr const char* kDracoExtension = "KHR_draco_mesh_compression";
constexpr const char* kQuantizationExtension = "KHR_mesh_quantization";

// Draco's own default balance of encoder and decoder speed; any fixed value
// keeps the output deterministic.
constexpr int kDracoSpeed = 5;
constexpr int kDracoPositionBits = 14;
constexpr int kDracoNormalBits = 10;
constexpr int kDracoUvBits = 12;
constexpr int kDracoColorBits = 8;

[[noreturn]] void fail(const std::string& why) {
  throw std::runtime_error("glTF: " + why);
}

std::string str(uint64_t v) {
  return std::to_string(v);
}

std::string label(const char* kind, const std::string& name, size_t index) {
  return name.empty() ? std::string(kind) + " " + str(index)
                      : std::string(kind) + " '" + name + "'";
}

// The shortest decimal that reads back as `f`, as a double: 0.8f is written
// as 0.8 rather than 0.800000011920929. Used for material factors, where the
// JSON is read by people; accessor bounds and node transforms keep the exact
// float value (a float widened to double, which nlohmann dumps so that it
// reads back bit for bit).
double short_double(float f) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, f);
  double d = 0.0;
  std::from_chars(buf, res.ptr, d);
  return d;
}

json short_array(std::initializer_list<float> values) {
  json out = json::array();
  for (float v : values) out.push_back(short_double(v));
  return out;
}

json exact_array(const glm::vec3& v) {
  return json::array({double(v.x), double(v.y), double(v.z)});
}

const char* type_name(size_t components) {
  switch (components) {
    case 1:
      return "SCALAR";
    case 2:
      return "VEC2";
    case 3:
      return "VEC3";
    default:
      return "VEC4";
  }
}

// All binary data of the model: one buffer whose bufferViews each start on a
// 4-byte boundary, which satisfies the alignment of every component type.
struct Binary {
  json views = json::array();
  json accessors = json::array();
  std::vector<uint8_t> bytes;

  // `target` is 0 for data that is neither vertex nor index data (images,
  // Draco blobs); `stride` 0 leaves byteStride out (tightly packed).
  int add_view(const void* data, size_t size, int target, size_t stride) {
    while (bytes.size() % 4 != 0) bytes.push_back(0);
    json view = {{"buffer", 0}, {"byteOffset", bytes.size()}, {"byteLength", size}};
    if (target != 0) view["target"] = target;
    if (stride != 0) view["byteStride"] = stride;
    const auto* p = static_cast<const uint8_t*>(data);
    bytes.insert(bytes.end(), p, p + size);
    views.push_back(std::move(view));
    return int(views.size() - 1);
  }

  int add_accessor(json accessor) {
    accessors.push_back(std::move(accessor));
    return int(accessors.size() - 1);
  }

  // A vertex attribute of `rows.size()` elements. glTF requires the stride of
  // vertex attributes to be a multiple of 4, so rows of 6 bytes (three
  // 16-bit components) are padded to 8 and the view gets a byteStride.
  template <class T, size_t N>
  int add_attribute(const std::vector<std::array<T, N>>& rows, int component_type, bool normalized,
                    json min = nullptr, json max = nullptr) {
    constexpr size_t element = sizeof(T) * N;
    constexpr size_t stride = (element + 3) / 4 * 4;
    std::vector<uint8_t> data(rows.size() * stride, 0);
    for (size_t i = 0; i < rows.size(); ++i)
      std::memcpy(data.data() + i * stride, rows[i].data(), element);
    const int view =
        add_view(data.data(), data.size(), kArrayBuffer, stride != element ? stride : 0);
    json a = {{"bufferView", view},
              {"componentType", component_type},
              {"count", rows.size()},
              {"type", type_name(N)}};
    if (normalized) a["normalized"] = true;
    if (!min.is_null()) {
      a["min"] = std::move(min);
      a["max"] = std::move(max);
    }
    return add_accessor(std::move(a));
  }
};

template <size_t N, class V>
std::vector<std::array<float, N>> float_rows(const std::vector<V>& values) {
  static_assert(sizeof(V) == N * sizeof(float));
  std::vector<std::array<float, N>> rows(values.size());
  if (!values.empty()) std::memcpy(rows.data(), values.data(), values.size() * sizeof(V));
  return rows;
}

int16_t snorm16(float v) {
  return int16_t(std::lround(std::clamp(v, -1.0f, 1.0f) * 32767.0f));
}

uint16_t unorm16(float v) {
  return uint16_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 65535.0f));
}

uint8_t unorm8(float v) {
  return uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
}

// One mesh's quantisation grid (KHR_mesh_quantization): a position p is
// stored as q = round((p - offset) / scale) in [0, 65535] on every axis and
// the node that uses the mesh scales by `scale` and translates by `offset`.
// The scale is uniform so that the node's transform leaves normals alone.
struct Grid {
  glm::vec3 offset{0.0f};
  float scale = 1.0f;

  static Grid of(const glm::vec3& lo, const glm::vec3& hi) {
    Grid g;
    g.offset = lo;
    double extent = 0.0;
    for (int c = 0; c < 3; ++c) extent = std::max(extent, double(hi[c]) - double(lo[c]));
    float s = float(extent / 65535.0);
    // Rounded up, so that the largest position maps to at most 65535.
    if (double(s) * 65535.0 < extent) s = std::nextafter(s, std::numeric_limits<float>::max());
    if (!(s >= std::numeric_limits<float>::min()) || !std::isfinite(s)) s = 1.0f;
    g.scale = s;
    return g;
  }

  double grid_coordinate(float p, int axis) const {
    return (double(p) - double(offset[axis])) / double(scale);
  }
};

// A checked primitive with its normals and tangents made unit length.
struct Prepared {
  const GltfPrimitive* source = nullptr;
  std::string where;  // "mesh 'ball' primitive 2: "
  std::vector<glm::vec3> normals;
  std::vector<glm::vec4> tangents;
  uint32_t max_index = 0;
};

void check_count(const std::string& where, size_t count, size_t positions, const char* what) {
  if (count != 0 && count != positions)
    fail(where + str(count) + " " + what + " for " + str(positions) + " positions");
}

template <class V>
void check_finite(const std::string& where, const std::vector<V>& values, const char* what) {
  for (size_t i = 0; i < values.size(); ++i)
    for (int c = 0; c < V::length(); ++c)
      if (!std::isfinite(values[i][c]))
        fail(where + what + " of vertex " + str(i) + " is not finite");
}

Prepared prepare(size_t material_count, const GltfPrimitive& p, const std::string& where) {
  Prepared out;
  out.source = &p;
  out.where = where;
  const size_t n = p.positions.size();
  check_count(where, p.normals.size(), n, "normals");
  check_count(where, p.tangents.size(), n, "tangents");
  check_count(where, p.uv0.size(), n, "uv0 values");
  check_count(where, p.uv1.size(), n, "uv1 values");
  check_count(where, p.colors.size(), n, "colors");
  // TEXCOORD_1 without TEXCOORD_0 breaks glTF's rule that semantic indices
  // are consecutive from 0.
  if (!p.uv1.empty() && p.uv0.empty()) fail(where + "uv1 without uv0");
  const bool lines = p.mode == GltfMode::lines;
  if (p.indices.size() % (lines ? 2 : 3) != 0)
    fail(where + str(p.indices.size()) + " indices is not a whole number of " +
         (lines ? "lines" : "triangles"));
  if (p.material < -1 || p.material >= int(material_count))
    fail(where + "material " + std::to_string(p.material) + " does not exist");
  for (uint32_t v : p.indices) out.max_index = std::max(out.max_index, v);
  if (!p.indices.empty() && out.max_index >= n)
    fail(where + "index " + str(out.max_index) + " out of range for " + str(n) + " positions");
  check_finite(where, p.positions, "position");
  check_finite(where, p.uv0, "uv0");
  check_finite(where, p.uv1, "uv1");
  check_finite(where, p.colors, "color");

  // glTF requires unit normals and tangents. A zero or non-finite vector has
  // no direction; +Z (normals) or +X (tangents) stands in so the file stays
  // valid, and a tangent's w is its sign.
  out.normals.resize(p.normals.size());
  for (size_t i = 0; i < p.normals.size(); ++i) {
    const float len = glm::length(p.normals[i]);
    out.normals[i] =
        (std::isfinite(len) && len > 0.0f) ? p.normals[i] / len : glm::vec3(0.0f, 0.0f, 1.0f);
  }
  out.tangents.resize(p.tangents.size());
  for (size_t i = 0; i < p.tangents.size(); ++i) {
    const glm::vec3 t(p.tangents[i]);
    const float len = glm::length(t);
    const glm::vec3 unit = (std::isfinite(len) && len > 0.0f) ? t / len : glm::vec3(1, 0, 0);
    out.tangents[i] = glm::vec4(unit, p.tangents[i].w < 0.0f ? -1.0f : 1.0f);
  }
  return out;
}

struct DracoAttribute {
  const char* semantic;
  draco::GeometryAttribute::Type type;
  int components;
  const float* values;  // components per vertex
  int bits;
};

// Encodes one triangle primitive as a Draco mesh and decodes the result, since
// the accessors must describe the decoded data: edgebreaker drops unused
// vertices and degenerate triangles and may split vertices, and positions
// come back quantised.
json draco_primitive(Binary& bin, const Prepared& p, const std::vector<glm::vec3>& positions) {
  const GltfPrimitive& src = *p.source;
  const uint32_t vertex_count = uint32_t(positions.size());
  std::vector<DracoAttribute> attributes;
  attributes.push_back(
      {"POSITION", draco::GeometryAttribute::POSITION, 3, &positions[0].x, kDracoPositionBits});
  if (!p.normals.empty())
    attributes.push_back(
        {"NORMAL", draco::GeometryAttribute::NORMAL, 3, &p.normals[0].x, kDracoNormalBits});
  if (!src.uv0.empty())
    attributes.push_back(
        {"TEXCOORD_0", draco::GeometryAttribute::TEX_COORD, 2, &src.uv0[0].x, kDracoUvBits});
  if (!src.uv1.empty())
    attributes.push_back(
        {"TEXCOORD_1", draco::GeometryAttribute::TEX_COORD, 2, &src.uv1[0].x, kDracoUvBits});
  if (!src.colors.empty())
    attributes.push_back(
        {"COLOR_0", draco::GeometryAttribute::COLOR, 4, &src.colors[0].x, kDracoColorBits});
  if (!p.tangents.empty())
    attributes.push_back(
        {"TANGENT", draco::GeometryAttribute::GENERIC, 4, &p.tangents[0].x, kDracoNormalBits});

  draco::Mesh mesh;
  mesh.set_num_points(vertex_count);
  const uint32_t face_count = uint32_t(src.indices.size() / 3);
  mesh.SetNumFaces(face_count);
  for (uint32_t f = 0; f < face_count; ++f) {
    draco::Mesh::Face face;
    for (int c = 0; c < 3; ++c) face[c] = draco::PointIndex(src.indices[size_t(f) * 3 + c]);
    mesh.SetFace(draco::FaceIndex(f), face);
  }
  std::vector<int> ids;
  for (const DracoAttribute& a : attributes) {
    draco::GeometryAttribute ga;
    ga.Init(a.type, nullptr, uint8_t(a.components), draco::DT_FLOAT32, false,
            int64_t(sizeof(float)) * a.components, 0);
    const int id = mesh.AddAttribute(ga, true, vertex_count);
    if (id < 0) fail(p.where + "Draco did not take the " + a.semantic + " attribute");
    draco::PointAttribute* att = mesh.attribute(id);
    for (uint32_t v = 0; v < vertex_count; ++v)
      att->SetAttributeValue(draco::AttributeValueIndex(v), a.values + size_t(v) * a.components);
    ids.push_back(id);
  }

  draco::ExpertEncoder encoder(mesh);
  encoder.SetEncodingMethod(draco::MESH_EDGEBREAKER_ENCODING);
  encoder.SetSpeedOptions(kDracoSpeed, kDracoSpeed);
  for (size_t k = 0; k < attributes.size(); ++k)
    encoder.SetAttributeQuantization(ids[k], attributes[k].bits);
  draco::EncoderBuffer buffer;
  const draco::Status status = encoder.EncodeToBuffer(&buffer);
  if (!status.ok()) fail(p.where + "Draco could not encode: " + status.error_msg_string());

  draco::DecoderBuffer in;
  in.Init(buffer.data(), buffer.size());
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&in);
  if (!decoded.ok() || !decoded.value())
    fail(p.where + "Draco could not decode its own output: " + decoded.status().error_msg_string());
  const std::unique_ptr<draco::Mesh> back = std::move(decoded).value();
  const uint32_t points = back->num_points();
  const uint64_t faces = back->num_faces();
  if (faces == 0 || points == 0) fail(p.where + "Draco's decoded mesh has no triangle");

  json primitive_attributes = json::object();
  json draco_attributes = json::object();
  for (size_t k = 0; k < attributes.size(); ++k) {
    const DracoAttribute& a = attributes[k];
    const uint32_t uid = mesh.attribute(ids[k])->unique_id();
    const draco::PointAttribute* att = back->GetAttributeByUniqueId(uid);
    if (!att || att->num_components() != a.components)
      fail(p.where + "Draco's decoded mesh lacks the " + a.semantic + " attribute");
    json accessor = {
        {"componentType", kFloat}, {"count", points}, {"type", type_name(a.components)}};
    if (a.type == draco::GeometryAttribute::POSITION) {
      glm::vec3 lo(std::numeric_limits<float>::max()), hi(std::numeric_limits<float>::lowest());
      for (uint32_t i = 0; i < points; ++i) {
        glm::vec3 v;
        if (!att->ConvertValue<float>(att->mapped_index(draco::PointIndex(i)), 3, &v.x))
          fail(p.where + "Draco's decoded positions are not readable");
        lo = glm::min(lo, v);
        hi = glm::max(hi, v);
      }
      accessor["min"] = exact_array(lo);
      accessor["max"] = exact_array(hi);
    }
    primitive_attributes[a.semantic] = bin.add_accessor(std::move(accessor));
    draco_attributes[a.semantic] = uid;
  }
  const int indices =
      bin.add_accessor({{"componentType", points - 1 < 0xffffu ? kUnsignedShort : kUnsignedInt},
                        {"count", faces * 3},
                        {"type", "SCALAR"}});
  const int view = bin.add_view(buffer.data(), buffer.size(), 0, 0);
  return {
      {"attributes", std::move(primitive_attributes)},
      {"indices", indices},
      {"mode", kModeTriangles},
      {"extensions",
       {{kDracoExtension, {{"bufferView", view}, {"attributes", std::move(draco_attributes)}}}}}};
}

int add_indices(Binary& bin, const std::vector<uint32_t>& idx, uint32_t max_index) {
  // 65535 is the primitive-restart value of 16-bit indices and may not occur
  // as an index, so 16 bits are used only up to 65534.
  int type = kUnsignedInt;
  int view;
  if (max_index < 0xffffu) {
    std::vector<uint16_t> narrow(idx.begin(), idx.end());
    type = kUnsignedShort;
    view = bin.add_view(narrow.data(), narrow.size() * sizeof(uint16_t), kElementArrayBuffer, 0);
  } else {
    view = bin.add_view(idx.data(), idx.size() * sizeof(uint32_t), kElementArrayBuffer, 0);
  }
  return bin.add_accessor(
      {{"bufferView", view}, {"componentType", type}, {"count", idx.size()}, {"type", "SCALAR"}});
}

// A primitive without Draco: float attributes, or with `grid` the
// KHR_mesh_quantization forms.
json plain_primitive(Binary& bin, const Prepared& p, const Grid* grid) {
  const GltfPrimitive& src = *p.source;
  const size_t n = src.positions.size();
  json attributes = json::object();
  if (grid) {
    std::vector<std::array<uint16_t, 3>> q(n);
    std::array<uint16_t, 3> lo{65535, 65535, 65535}, hi{0, 0, 0};
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) {
        const double g = std::round(grid->grid_coordinate(src.positions[i][c], c));
        q[i][c] = uint16_t(std::clamp(g, 0.0, 65535.0));
        lo[c] = std::min(lo[c], q[i][c]);
        hi[c] = std::max(hi[c], q[i][c]);
      }
    // min and max are the stored integers, as for any accessor.
    attributes["POSITION"] = bin.add_attribute(q, kUnsignedShort, false, lo, hi);
  } else {
    // min/max are required on POSITION; they are the exact float values, since
    // validators compare them with the data bit for bit.
    glm::vec3 lo(std::numeric_limits<float>::max()), hi(std::numeric_limits<float>::lowest());
    for (const glm::vec3& v : src.positions) {
      lo = glm::min(lo, v);
      hi = glm::max(hi, v);
    }
    attributes["POSITION"] = bin.add_attribute(float_rows<3>(src.positions), kFloat, false,
                                               exact_array(lo), exact_array(hi));
  }

  if (!p.normals.empty()) {
    if (grid) {
      std::vector<std::array<int16_t, 3>> q(n);
      for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) q[i][c] = snorm16(p.normals[i][c]);
      attributes["NORMAL"] = bin.add_attribute(q, kShort, true);
    } else {
      attributes["NORMAL"] = bin.add_attribute(float_rows<3>(p.normals), kFloat, false);
    }
  }
  if (!p.tangents.empty()) {
    if (grid) {
      std::vector<std::array<int16_t, 4>> q(n);
      for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < 4; ++c) q[i][c] = snorm16(p.tangents[i][c]);
      attributes["TANGENT"] = bin.add_attribute(q, kShort, true);
    } else {
      attributes["TANGENT"] = bin.add_attribute(float_rows<4>(p.tangents), kFloat, false);
    }
  }
  auto add_uv = [&](const std::vector<glm::vec2>& uv, const char* semantic) {
    if (uv.empty()) return;
    const bool unit = std::all_of(uv.begin(), uv.end(), [](const glm::vec2& v) {
      return v.x >= 0.0f && v.x <= 1.0f && v.y >= 0.0f && v.y <= 1.0f;
    });
    if (grid && unit) {
      std::vector<std::array<uint16_t, 2>> q(n);
      for (size_t i = 0; i < n; ++i) q[i] = {unorm16(uv[i].x), unorm16(uv[i].y)};
      attributes[semantic] = bin.add_attribute(q, kUnsignedShort, true);
    } else {
      attributes[semantic] = bin.add_attribute(float_rows<2>(uv), kFloat, false);
    }
  };
  add_uv(src.uv0, "TEXCOORD_0");
  add_uv(src.uv1, "TEXCOORD_1");
  if (!src.colors.empty()) {
    if (grid) {
      std::vector<std::array<uint8_t, 4>> q(n);
      for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < 4; ++c) q[i][c] = unorm8(src.colors[i][c]);
      attributes["COLOR_0"] = bin.add_attribute(q, kUnsignedByte, true);
    } else {
      attributes["COLOR_0"] = bin.add_attribute(float_rows<4>(src.colors), kFloat, false);
    }
  }
  const int indices = add_indices(bin, src.indices, p.max_index);
  return {{"attributes", std::move(attributes)},
          {"indices", indices},
          {"mode", src.mode == GltfMode::lines ? kModeLines : kModeTriangles}};
}

// The primitives of `mesh` encoded on their own (see GltfEncodedMesh);
// `name` labels errors.
GltfEncodedMesh encode_mesh(const GltfMesh& mesh, const std::string& name, size_t material_count,
                            const GltfWriteOptions& options) {
  GltfEncodedMesh out;
  std::vector<Prepared> prims;
  for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
    Prepared p =
        prepare(material_count, mesh.primitives[pi], name + " primitive " + str(pi) + ": ");
    if (!mesh.primitives[pi].indices.empty()) prims.push_back(std::move(p));
  }
  if (prims.empty()) return out;

  auto compressed = [&](const Prepared& p) {
    return options.draco && p.source->mode == GltfMode::triangles;
  };
  // The grid covers every primitive of the mesh, since the node's transform
  // applies to all of them: Draco primitives of a mesh that has a grid get
  // their positions in grid units too.
  std::optional<Grid> grid;
  if (options.quantize && !std::all_of(prims.begin(), prims.end(), compressed)) {
    glm::vec3 lo(std::numeric_limits<float>::max()), hi(std::numeric_limits<float>::lowest());
    for (const Prepared& p : prims)
      for (const glm::vec3& v : p.source->positions) {
        lo = glm::min(lo, v);
        hi = glm::max(hi, v);
      }
    grid = Grid::of(lo, hi);
    out.node_translation = exact_array(grid->offset);
    out.node_scale = exact_array(glm::vec3(grid->scale));
  }

  Binary bin;
  for (const Prepared& p : prims) {
    if (compressed(p)) {
      out.draco = true;
      if (grid) {
        std::vector<glm::vec3> local(p.source->positions.size());
        for (size_t i = 0; i < local.size(); ++i)
          for (int c = 0; c < 3; ++c)
            local[i][c] = float(grid->grid_coordinate(p.source->positions[i][c], c));
        out.primitives.push_back(draco_primitive(bin, p, local));
      } else {
        out.primitives.push_back(draco_primitive(bin, p, p.source->positions));
      }
    } else {
      out.primitives.push_back(plain_primitive(bin, p, grid ? &*grid : nullptr));
    }
    out.materials.push_back(p.source->material);
  }
  out.accessors = std::move(bin.accessors);
  out.views = std::move(bin.views);
  out.bytes = std::move(bin.bytes);
  return out;
}

// The buffer of one file: its views and accessors, and its bytes as pieces
// in order, each where it already lies (an encoded mesh's bytes, an image's
// PNG), so that nothing is copied before the file itself is written. Views
// start on 4-byte boundaries, as in Binary.
struct Buffer {
  json views = json::array();
  json accessors = json::array();
  std::vector<std::span<const uint8_t>> pieces;
  size_t size = 0;

  // Appends `bytes` after zero padding to a multiple of 4; returns their offset.
  size_t append(std::span<const uint8_t> bytes) {
    static const uint8_t kZeros[3] = {0, 0, 0};
    if (size % 4 != 0) {
      const size_t n = 4 - size % 4;
      pieces.push_back({kZeros, n});
      size += n;
    }
    const size_t at = size;
    pieces.push_back(bytes);
    size += bytes.size();
    return at;
  }

  // A view of `bytes` that is neither vertex nor index data (images).
  int add_view(std::span<const uint8_t> bytes) {
    const size_t at = append(bytes);
    views.push_back({{"buffer", 0}, {"byteOffset", at}, {"byteLength", bytes.size()}});
    return int(views.size() - 1);
  }

  void write_to(std::vector<uint8_t>& out) const {
    for (std::span<const uint8_t> p : pieces) out.insert(out.end(), p.begin(), p.end());
  }
};

// Appends an encoded mesh's views, accessors and bytes (by reference: `e`
// must outlive `bin`) to `bin` and returns its primitives with their indices
// moved to where they went.
json place_primitives(Buffer& bin, const GltfEncodedMesh& e) {
  const size_t byte_base = bin.append(e.bytes);
  const int view_base = int(bin.views.size());
  const int accessor_base = int(bin.accessors.size());
  for (json view : e.views) {
    view["byteOffset"] = view["byteOffset"].get<size_t>() + byte_base;
    bin.views.push_back(std::move(view));
  }
  for (json accessor : e.accessors) {
    if (accessor.contains("bufferView"))
      accessor["bufferView"] = accessor["bufferView"].get<int>() + view_base;
    bin.accessors.push_back(std::move(accessor));
  }
  json primitives = e.primitives;
  for (json& p : primitives) {
    for (auto& [semantic, index] : p["attributes"].items())
      index = index.get<int>() + accessor_base;
    p["indices"] = p["indices"].get<int>() + accessor_base;
    if (p.contains("extensions") && p["extensions"].contains(kDracoExtension)) {
      json& view = p["extensions"][kDracoExtension]["bufferView"];
      view = view.get<int>() + view_base;
    }
  }
  return primitives;
}

// Everything but the buffer and the images' sources, which differ between
// GLB and .gltf. Image data is not in `bin`: GLB output appends it after the
// geometry, so that every index here holds for both outputs.
struct Model {
  json root = json::object();
  json images = json::array();
  Buffer bin;
  // The meshes `bin` refers to, kept alive with it.
  std::vector<std::shared_ptr<const GltfEncodedMesh>> meshes;
};

Model build_model(const GltfDocument& doc, const GltfWriteOptions& options) {
  Model model;
  json& root = model.root;
  root["asset"] = {{"generator", "kiln"}, {"version", "2.0"}};

  for (size_t i = 0; i < doc.images.size(); ++i) {
    const GltfImage& img = doc.images[i];
    if (img.png.empty()) fail(label("image", img.name, i) + " has no data");
    json image = {{"mimeType", "image/png"}};
    if (!img.name.empty()) image["name"] = img.name;
    model.images.push_back(std::move(image));
  }

  // Textures: one per used image, numbered in order of first use, all
  // sharing one sampler.
  json textures = json::array();
  std::map<int, int> texture_of_image;
  json materials = json::array();
  for (size_t i = 0; i < doc.materials.size(); ++i) {
    const GltfMaterial& m = doc.materials[i];
    const std::string where = label("material", m.name, i) + ": ";
    auto texture = [&](int image, const char* slot) -> json {
      if (image < -1 || image >= int(doc.images.size()))
        fail(where + slot + " image " + std::to_string(image) + " does not exist");
      auto [it, added] = texture_of_image.try_emplace(image, int(textures.size()));
      if (added) textures.push_back({{"sampler", 0}, {"source", image}});
      return {{"index", it->second}};
    };
    // Values equal to glTF's defaults are left out, so an all-default
    // material is {}.
    json mat = json::object();
    if (!m.name.empty()) mat["name"] = m.name;
    json pbr = json::object();
    if (m.base_color_factor != glm::vec4(1.0f))
      pbr["baseColorFactor"] = short_array({m.base_color_factor.r, m.base_color_factor.g,
                                            m.base_color_factor.b, m.base_color_factor.a});
    if (m.metallic_factor != 1.0f) pbr["metallicFactor"] = short_double(m.metallic_factor);
    if (m.roughness_factor != 1.0f) pbr["roughnessFactor"] = short_double(m.roughness_factor);
    if (m.base_color_image != -1)
      pbr["baseColorTexture"] = texture(m.base_color_image, "base color");
    if (m.metallic_roughness_image != -1)
      pbr["metallicRoughnessTexture"] = texture(m.metallic_roughness_image, "metallic-roughness");
    if (!pbr.empty()) mat["pbrMetallicRoughness"] = std::move(pbr);
    if (m.normal_image != -1) {
      json t = texture(m.normal_image, "normal");
      if (m.normal_scale != 1.0f) t["scale"] = short_double(m.normal_scale);
      mat["normalTexture"] = std::move(t);
    }
    if (m.occlusion_image != -1) {
      json t = texture(m.occlusion_image, "occlusion");
      if (m.occlusion_strength != 1.0f) t["strength"] = short_double(m.occlusion_strength);
      mat["occlusionTexture"] = std::move(t);
    }
    if (m.emissive_image != -1) mat["emissiveTexture"] = texture(m.emissive_image, "emissive");
    if (m.emissive_factor != glm::vec3(0.0f))
      mat["emissiveFactor"] =
          short_array({m.emissive_factor.r, m.emissive_factor.g, m.emissive_factor.b});
    if (m.double_sided) mat["doubleSided"] = true;
    switch (m.alpha_mode) {
      case GltfAlphaMode::opaque:
        break;
      case GltfAlphaMode::mask:
        mat["alphaMode"] = "MASK";
        if (m.alpha_cutoff != 0.5f) mat["alphaCutoff"] = short_double(m.alpha_cutoff);
        break;
      case GltfAlphaMode::blend:
        mat["alphaMode"] = "BLEND";
        break;
    }
    materials.push_back(std::move(mat));
  }

  bool draco_used = false, quantization_used = false;
  json meshes = json::array();
  std::vector<int> written_mesh(doc.meshes.size(), -1);
  std::vector<std::shared_ptr<const GltfEncodedMesh>>& encoded = model.meshes;
  encoded.resize(doc.meshes.size());
  for (size_t mi = 0; mi < doc.meshes.size(); ++mi) {
    const GltfMesh& mesh = doc.meshes[mi];
    encoded[mi] = mesh.encoded
                      ? mesh.encoded
                      : std::make_shared<const GltfEncodedMesh>(encode_mesh(
                            mesh, label("mesh", mesh.name, mi), doc.materials.size(), options));
    const GltfEncodedMesh& e = *encoded[mi];
    if (e.primitives.empty()) continue;  // a mesh needs a primitive; its nodes stay empty
    const std::vector<int>& mats = mesh.encoded ? mesh.encoded_materials : e.materials;
    if (mats.size() != e.primitives.size())
      fail(label("mesh", mesh.name, mi) + ": " + str(mats.size()) + " materials for " +
           str(e.primitives.size()) + " encoded primitives");
    json m = {{"primitives", place_primitives(model.bin, e)}};
    for (size_t k = 0; k < mats.size(); ++k) {
      if (mats[k] < -1 || mats[k] >= int(doc.materials.size()))
        fail(label("mesh", mesh.name, mi) + " primitive " + str(k) + ": material " +
             std::to_string(mats[k]) + " does not exist");
      if (mats[k] >= 0) m["primitives"][k]["material"] = mats[k];
    }
    if (!mesh.name.empty()) m["name"] = mesh.name;
    if (!mesh.extras.is_null()) m["extras"] = mesh.extras;
    draco_used = draco_used || e.draco;
    quantization_used = quantization_used || !e.node_scale.is_null();
    written_mesh[mi] = int(meshes.size());
    meshes.push_back(std::move(m));
  }

  json nodes = json::array();
  for (size_t i = 0; i < doc.nodes.size(); ++i) {
    const GltfNode& node = doc.nodes[i];
    if (node.mesh < -1 || node.mesh >= int(doc.meshes.size()))
      fail(label("node", node.name, i) + ": mesh " + std::to_string(node.mesh) + " does not exist");
    json n = json::object();
    if (!node.name.empty()) n["name"] = node.name;
    if (node.mesh >= 0 && written_mesh[size_t(node.mesh)] >= 0) {
      n["mesh"] = written_mesh[size_t(node.mesh)];
      if (const GltfEncodedMesh& e = *encoded[size_t(node.mesh)]; !e.node_scale.is_null()) {
        n["translation"] = e.node_translation;
        n["scale"] = e.node_scale;
      }
    }
    if (!node.extras.is_null()) n["extras"] = node.extras;
    nodes.push_back(std::move(n));
  }

  // glTF forbids empty arrays: each is written only when it has an element.
  json scene = json::object();
  if (!doc.scene_name.empty()) scene["name"] = doc.scene_name;
  if (!nodes.empty()) {
    json roots = json::array();
    for (size_t i = 0; i < nodes.size(); ++i) roots.push_back(i);
    scene["nodes"] = std::move(roots);
    root["nodes"] = std::move(nodes);
  }
  root["scenes"] = json::array({std::move(scene)});
  root["scene"] = 0;
  if (!meshes.empty()) root["meshes"] = std::move(meshes);
  if (!materials.empty()) root["materials"] = std::move(materials);
  if (!textures.empty()) {
    root["textures"] = std::move(textures);
    root["samplers"] = json::array({{{"magFilter", 9729},  // LINEAR
                                     {"minFilter", 9987},  // LINEAR_MIPMAP_LINEAR
                                     {"wrapS", 10497},     // REPEAT
                                     {"wrapT", 10497}}});
  }
  json extensions = json::array();
  if (draco_used) extensions.push_back(kDracoExtension);
  if (quantization_used) extensions.push_back(kQuantizationExtension);
  if (!extensions.empty()) {
    root["extensionsUsed"] = extensions;
    root["extensionsRequired"] = std::move(extensions);
  }
  return model;
}

// The arrays that depend on where the images went, then the JSON text
// (`indent` as for json::dump). Invalid UTF-8 in names becomes U+FFFD rather
// than an exception.
std::string finish(Model& model, json buffer, int indent) {
  json& root = model.root;
  if (!model.images.empty()) root["images"] = std::move(model.images);
  if (!model.bin.accessors.empty()) root["accessors"] = std::move(model.bin.accessors);
  if (!model.bin.views.empty()) root["bufferViews"] = std::move(model.bin.views);
  if (!buffer.is_null()) root["buffers"] = json::array({std::move(buffer)});
  return root.dump(indent, ' ', false, json::error_handler_t::replace);
}

void put_u32(std::vector<uint8_t>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
}

bool uri_safe(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '.' || c == '-';
}

std::string uri_of(const std::string& name) {
  static const char hex[] = "0123456789ABCDEF";
  std::string out;
  for (char c : name) {
    if (uri_safe(c) || c == '~') {
      out.push_back(c);
    } else {
      out.push_back('%');
      out.push_back(hex[uint8_t(c) >> 4]);
      out.push_back(hex[uint8_t(c) & 15]);
    }
  }
  return out;
}

}  // namespace

GltfMode GltfEncodedMesh::mode(size_t k) const {
  return primitives.at(k).value("mode", kModeTriangles) == kModeLines ? GltfMode::lines
                                                                      : GltfMode::triangles;
}

GltfEncodedMesh encode_gltf_mesh(const GltfMesh& mesh, size_t material_count,
                                 const GltfWriteOptions& options) {
  return encode_mesh(mesh, label("mesh", mesh.name, 0), material_count, options);
}

std::vector<uint8_t> build_glb(const GltfDocument& document, const GltfWriteOptions& options) {
  Model model = build_model(document, options);
  for (size_t i = 0; i < document.images.size(); ++i)
    model.images[i]["bufferView"] = model.bin.add_view(document.images[i].png);
  // glTF forbids a zero-length buffer: none when there is no binary data.
  const size_t bin_size = model.bin.size;
  json buffer = bin_size == 0 ? json() : json{{"byteLength", bin_size}};
  std::string text = finish(model, std::move(buffer), -1);
  while (text.size() % 4 != 0) text.push_back(' ');  // JSON chunks pad with spaces
  const size_t bin_chunk = (bin_size + 3) / 4 * 4;
  const uint64_t total = 12 + 8 + text.size() + (bin_size == 0 ? 0 : 8 + bin_chunk);
  if (total > std::numeric_limits<uint32_t>::max())
    fail(str(total) + " bytes exceed the 4 GiB a GLB can hold");

  std::vector<uint8_t> out;
  out.reserve(size_t(total));
  out.insert(out.end(), {'g', 'l', 'T', 'F'});
  put_u32(out, 2);
  put_u32(out, uint32_t(total));
  put_u32(out, uint32_t(text.size()));
  out.insert(out.end(), {'J', 'S', 'O', 'N'});
  out.insert(out.end(), text.begin(), text.end());
  if (bin_size != 0) {
    put_u32(out, uint32_t(bin_chunk));
    out.insert(out.end(), {'B', 'I', 'N', 0});
    model.bin.write_to(out);
    out.resize(size_t(total), 0);
  }
  return out;
}

std::vector<GltfFile> build_gltf(const GltfDocument& document, const std::string& stem,
                                 const GltfWriteOptions& options) {
  // The stem names files beside the .gltf, so it may not lead elsewhere.
  if (stem.empty() || stem.find_first_of("/\\") != std::string::npos)
    fail("stem '" + stem + "' is not a file name");
  std::set<std::string> names;
  for (size_t i = 0; i < document.images.size(); ++i) {
    const std::string& name = document.images[i].name;
    if (name.empty()) fail("image " + str(i) + " has no name, which .gltf output needs");
    if (!std::all_of(name.begin(), name.end(), uri_safe))
      fail("image '" + name + "': names are made of A-Z, a-z, 0-9, '_', '.' and '-'");
    if (!names.insert(name).second) fail("two images are named '" + name + "'");
  }

  Model model = build_model(document, options);
  std::vector<GltfFile> files(1);
  files[0].name = stem + ".gltf";
  json buffer;
  if (model.bin.size != 0) {
    files.push_back({stem + ".bin", {}});
    files.back().bytes.reserve(model.bin.size);
    model.bin.write_to(files.back().bytes);
    buffer = {{"byteLength", model.bin.size}, {"uri", uri_of(stem + ".bin")}};
  }
  for (size_t i = 0; i < document.images.size(); ++i) {
    const std::string file = stem + "_" + document.images[i].name + ".png";
    model.images[i]["uri"] = uri_of(file);
    files.push_back({file, document.images[i].png});
  }
  // Indented: a .gltf is the form people read.
  std::string text = finish(model, std::move(buffer), 2);
  text.push_back('\n');
  files[0].bytes.assign(text.begin(), text.end());
  return files;
}

}  // namespace kiln
