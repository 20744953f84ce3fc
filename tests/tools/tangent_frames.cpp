#include "tests/tools/tangent_frames.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <draco/compression/decode.h>
#include <draco/mesh/mesh.h>
#include <tiny_gltf.h>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>

#include "formats/pack/pack_chunks.h"
#include "formats/pack/pack_reader.h"
#include "tests/support/glb_reading.h"

namespace kiln::test {

void FrameCounts::add(const FrameCounts& o) {
  checked += o.checked;
  wrong += o.wrong;
  wrong_at_fold += o.wrong_at_fold;
  tangent_reversed += o.tangent_reversed;
  skipped_uv += o.skipped_uv;
  skipped_degenerate += o.skipped_degenerate;
  skipped_other += o.skipped_other;
  min_cosine = std::min(min_cosine, o.min_cosine);
}

namespace {

[[noreturn]] void fail(const std::string& why) {
  throw std::runtime_error(why);
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

double max3(double a, double b, double c) {
  return std::max(a, std::max(b, c));
}

}  // namespace

FrameCounts check_frames(const FramePrimitive& p, const std::string& where,
                         std::vector<std::string>* wrong_examples, size_t max_examples) {
  const size_t n = p.positions.size();
  if (p.normals.size() != n || p.tangents.size() != n || p.uvs.size() != n)
    fail(where + "attribute counts differ");
  if (p.indices.size() % 3 != 0) fail(where + "index count is not a multiple of 3");
  for (uint32_t i : p.indices)
    if (i >= n) fail(where + "index " + std::to_string(i) + " out of range");

  enum class State { ok, zero_uv, degenerate };
  struct Tri {
    State state = State::ok;
    glm::dvec3 dpdu{0.0}, dpdv{0.0};
  };
  const size_t tri_count = p.indices.size() / 3;
  std::vector<Tri> tris(tri_count);
  // Bit 0: some triangle at the vertex wants w = +1, bit 1: some wants -1
  // (the w that turns cross(N, dP/du) toward -dP/dv there).
  std::vector<uint8_t> wants(n, 0);
  for (size_t t = 0; t < tri_count; ++t) {
    const uint32_t* v = &p.indices[t * 3];
    const glm::dvec3 e1 = p.positions[v[1]] - p.positions[v[0]];
    const glm::dvec3 e2 = p.positions[v[2]] - p.positions[v[0]];
    const glm::dvec3 e3 = p.positions[v[2]] - p.positions[v[1]];
    const double area = glm::length(glm::cross(e1, e2));
    // Negated comparisons, so that NaN counts as degenerate.
    if (!(area > kDegenerateRatio * max3(glm::dot(e1, e1), glm::dot(e2, e2), glm::dot(e3, e3)))) {
      tris[t].state = State::degenerate;
      continue;
    }
    const glm::dvec2 a1 = p.uvs[v[1]] - p.uvs[v[0]];
    const glm::dvec2 a2 = p.uvs[v[2]] - p.uvs[v[0]];
    const glm::dvec2 a3 = p.uvs[v[2]] - p.uvs[v[1]];
    const double det = a1.x * a2.y - a1.y * a2.x;
    if (!(std::abs(det) >
          kDegenerateRatio * max3(glm::dot(a1, a1), glm::dot(a2, a2), glm::dot(a3, a3)))) {
      tris[t].state = State::zero_uv;
      continue;
    }
    // e1 = dP/du * a1.x + dP/dv * a1.y, e2 likewise with a2, solved for the two.
    tris[t].dpdu = (e1 * a2.y - e2 * a1.y) / det;
    tris[t].dpdv = (e2 * a1.x - e1 * a2.x) / det;
    for (int k = 0; k < 3; ++k) {
      const double want = glm::dot(glm::cross(p.normals[v[k]], tris[t].dpdu), -tris[t].dpdv);
      if (want > 0) wants[v[k]] |= 1;
      if (want < 0) wants[v[k]] |= 2;
    }
  }

  FrameCounts c;
  for (size_t t = 0; t < tri_count; ++t) {
    if (tris[t].state == State::degenerate) {
      c.skipped_degenerate += 3;
      continue;
    }
    if (tris[t].state == State::zero_uv) {
      c.skipped_uv += 3;
      continue;
    }
    const glm::dvec3 up = -tris[t].dpdv;
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = p.indices[t * 3 + size_t(k)];
      const glm::dvec4& tan = p.tangents[v];
      const glm::dvec3 b = glm::cross(p.normals[v], glm::dvec3(tan)) * tan.w;
      const double s = glm::dot(b, up);
      const double len = glm::length(b) * glm::length(up);
      const double cosine = len > 0 && std::isfinite(s) ? s / len : -1.0;
      ++c.checked;
      c.min_cosine = std::min(c.min_cosine, cosine);
      const bool bitangent_ok = s > 0;
      // A tangent reversed together with w leaves the bitangent right, yet
      // reads the normal map's red channel backwards.
      const bool tangent_ok = glm::dot(glm::dvec3(tan), tris[t].dpdu) > 0;
      if (bitangent_ok && tangent_ok) continue;
      const bool fold = wants[v] == 3;
      if (!bitangent_ok) {
        ++c.wrong;
        if (fold) ++c.wrong_at_fold;
      }
      if (!tangent_ok) ++c.tangent_reversed;
      if (wrong_examples && wrong_examples->size() < max_examples)
        wrong_examples->push_back(
            where + "triangle " + std::to_string(t) + " corner " + std::to_string(k) + " (vertex " +
            std::to_string(v) + "): cos(bitangent, -dP/dv) = " + fmt(cosine) +
            ", w = " + fmt(tan.w) + (tangent_ok ? "" : ", tangent against +u") +
            (fold ? ", at a UV fold" : ""));
    }
  }
  return c;
}

namespace {

constexpr size_t kMaxExamples = 5;

// ---------------------------------------------------------------- glTF

// One component as the glTF spec reads it: normalized integers map to
// [0, 1] or [-1, 1] (signed: max(c / max, -1)), others convert as they are.
double gltf_component(const uint8_t* at, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      int8_t v;
      std::memcpy(&v, at, 1);
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return normalized ? *at / 255.0 : *at;
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, at, 2);
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, at, 2);
      return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, at, 4);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float v;
      std::memcpy(&v, at, 4);
      return v;
    }
    default:
      fail("component type " + std::to_string(type) + " is not a glTF vertex type");
  }
}

// Accessor `index` as `count` rows of its component count, decoded.
std::vector<std::vector<double>> read_accessor(const tinygltf::Model& m, int index) {
  if (index < 0 || size_t(index) >= m.accessors.size())
    fail("accessor " + std::to_string(index) + " does not exist");
  const tinygltf::Accessor& a = m.accessors[size_t(index)];
  if (a.sparse.isSparse) fail("accessor " + std::to_string(index) + " is sparse (not read)");
  const int comps = tinygltf::GetNumComponentsInType(uint32_t(a.type));
  const int size = tinygltf::GetComponentSizeInBytes(uint32_t(a.componentType));
  if (comps <= 0 || size <= 0) fail("accessor " + std::to_string(index) + " has an unknown type");
  std::vector<std::vector<double>> rows(a.count, std::vector<double>(size_t(comps), 0.0));
  if (a.bufferView < 0) return rows;  // all zeros, as the spec says
  const tinygltf::BufferView& view = m.bufferViews.at(size_t(a.bufferView));
  const tinygltf::Buffer& buf = m.buffers.at(size_t(view.buffer));
  const size_t element = size_t(comps) * size_t(size);
  const size_t stride = view.byteStride ? view.byteStride : element;
  const size_t base = view.byteOffset + a.byteOffset;
  if (a.count > 0 && (a.byteOffset + (a.count - 1) * stride + element > view.byteLength ||
                      view.byteOffset + view.byteLength > buf.data.size()))
    fail("accessor " + std::to_string(index) + " runs past its buffer view");
  for (size_t i = 0; i < a.count; ++i)
    for (int c = 0; c < comps; ++c)
      rows[i][size_t(c)] = gltf_component(buf.data.data() + base + i * stride + size_t(c) * size,
                                          a.componentType, a.normalized);
  return rows;
}

template <class V>
std::vector<V> as_vectors(const std::vector<std::vector<double>>& rows, const char* what) {
  std::vector<V> out(rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].size() < size_t(V::length())) fail(std::string(what) + " has too few components");
    for (int c = 0; c < V::length(); ++c) out[i][c] = rows[i][size_t(c)];
  }
  return out;
}

struct Attributes {
  std::vector<glm::dvec3> positions, normals;
  std::vector<glm::dvec4> tangents;
  std::vector<glm::dvec2> uvs;
  std::vector<uint32_t> indices;
};

// KHR_draco_mesh_compression: the attributes come from the Draco mesh, by the
// unique ids the extension maps each semantic to.
Attributes read_draco(const tinygltf::Model& m, const tinygltf::Value& ext,
                      const std::string& uv_semantic) {
  const tinygltf::Value& ids = ext.Get("attributes");
  const int view_index = ext.Get("bufferView").GetNumberAsInt();
  if (view_index < 0 || size_t(view_index) >= m.bufferViews.size())
    fail("Draco buffer view does not exist");
  const tinygltf::BufferView& view = m.bufferViews[size_t(view_index)];
  const tinygltf::Buffer& buf = m.buffers.at(size_t(view.buffer));
  if (view.byteOffset + view.byteLength > buf.data.size()) fail("Draco buffer view runs past");
  draco::DecoderBuffer in;
  in.Init(reinterpret_cast<const char*>(buf.data.data() + view.byteOffset), view.byteLength);
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&in);
  if (!decoded.ok() || !decoded.value())
    fail("Draco could not decode: " + decoded.status().error_msg_string());
  const std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();

  auto values = [&](const std::string& semantic, int comps) {
    if (!ids.Has(semantic)) fail(semantic + " is not in the Draco mesh");
    const draco::PointAttribute* att =
        mesh->GetAttributeByUniqueId(uint32_t(ids.Get(semantic).GetNumberAsInt()));
    if (!att || att->num_components() < comps)
      fail("Draco mesh lacks " + semantic + " with " + std::to_string(comps) + " components");
    std::vector<glm::dvec4> out(mesh->num_points());
    for (uint32_t i = 0; i < mesh->num_points(); ++i) {
      float v[4] = {0, 0, 0, 0};
      if (!att->ConvertValue<float>(att->mapped_index(draco::PointIndex(i)), int8_t(comps), v))
        fail("Draco " + semantic + " value " + std::to_string(i) + " is not readable");
      out[i] = glm::dvec4(v[0], v[1], v[2], v[3]);
    }
    return out;
  };
  Attributes a;
  for (const glm::dvec4& v : values("POSITION", 3)) a.positions.emplace_back(v);
  for (const glm::dvec4& v : values("NORMAL", 3)) a.normals.emplace_back(v);
  a.tangents = values("TANGENT", 4);
  for (const glm::dvec4& v : values(uv_semantic, 2)) a.uvs.emplace_back(v);
  for (uint32_t f = 0; f < mesh->num_faces(); ++f)
    for (int k = 0; k < 3; ++k) a.indices.push_back(mesh->face(draco::FaceIndex(f))[k].value());
  return a;
}

Attributes read_plain(const tinygltf::Model& m, const tinygltf::Primitive& prim,
                      const std::string& uv_semantic) {
  Attributes a;
  a.positions =
      as_vectors<glm::dvec3>(read_accessor(m, prim.attributes.at("POSITION")), "POSITION");
  a.normals = as_vectors<glm::dvec3>(read_accessor(m, prim.attributes.at("NORMAL")), "NORMAL");
  a.tangents = as_vectors<glm::dvec4>(read_accessor(m, prim.attributes.at("TANGENT")), "TANGENT");
  a.uvs = as_vectors<glm::dvec2>(read_accessor(m, prim.attributes.at(uv_semantic)), "TEXCOORD");
  if (prim.indices >= 0) {
    for (const auto& row : read_accessor(m, prim.indices)) a.indices.push_back(uint32_t(row[0]));
  } else {
    for (uint32_t i = 0; i < a.positions.size(); ++i) a.indices.push_back(i);
  }
  return a;
}

glm::dmat4 local_matrix(const tinygltf::Node& n) {
  if (n.matrix.size() == 16) return glm::make_mat4(n.matrix.data());  // column-major, as glTF
  glm::dmat4 t(1.0), r(1.0), s(1.0);
  if (n.translation.size() == 3)
    t[3] = glm::dvec4(n.translation[0], n.translation[1], n.translation[2], 1.0);
  if (n.rotation.size() == 4)
    r = glm::mat4_cast(glm::dquat(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]));
  if (n.scale.size() == 3)
    s = glm::scale(glm::dmat4(1.0), glm::dvec3(n.scale[0], n.scale[1], n.scale[2]));
  return t * r * s;
}

void check_mesh(const tinygltf::Model& m, int mesh_index, const glm::dmat4& world,
                const std::string& where, FileReport& report) {
  const tinygltf::Mesh& mesh = m.meshes.at(size_t(mesh_index));
  const glm::dmat3 linear(world);
  const double det = glm::determinant(linear);
  const glm::dmat3 normal_matrix = glm::inverse(glm::transpose(linear));
  for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
    const tinygltf::Primitive& prim = mesh.primitives[pi];
    if (!prim.attributes.count("TANGENT")) continue;  // nothing to check
    const std::string at = where + "primitive " + std::to_string(pi) + ": ";
    const uint64_t corners = prim.indices >= 0
                                 ? m.accessors.at(size_t(prim.indices)).count
                                 : m.accessors.at(size_t(prim.attributes.at("POSITION"))).count;
    auto skip = [&](const std::string& why) {
      report.counts.skipped_other += corners;
      report.notes.push_back(at + why);
    };
    if (prim.mode != TINYGLTF_MODE_TRIANGLES) {
      skip("not a triangle list (mode " + std::to_string(prim.mode) + ")");
      continue;
    }
    int uv_set = 0;
    if (prim.material >= 0 && m.materials.at(size_t(prim.material)).normalTexture.index >= 0)
      uv_set = m.materials[size_t(prim.material)].normalTexture.texCoord;
    const std::string uv_semantic = "TEXCOORD_" + std::to_string(uv_set);
    if (!prim.attributes.count("NORMAL") || !prim.attributes.count(uv_semantic)) {
      skip("TANGENT without NORMAL or " + uv_semantic);
      continue;
    }
    // Under a mirroring transform cross(N', T') turns the other way relative
    // to the mirrored surface, so the world-space test would not say whether
    // the file is right; kiln's nodes only translate and scale uniformly.
    if (!(det > 0)) {
      skip("its node's transform mirrors or collapses it (determinant " + fmt(det) + ")");
      continue;
    }
    const auto draco = prim.extensions.find("KHR_draco_mesh_compression");
    Attributes a = draco != prim.extensions.end() ? read_draco(m, draco->second, uv_semantic)
                                                  : read_plain(m, prim, uv_semantic);
    // Into world space: positions and tangents by the node's matrix, normals
    // by its inverse transpose, so that a non-uniform scale keeps the frame's
    // relation to the surface.
    FramePrimitive f;
    for (const glm::dvec3& p : a.positions)
      f.positions.push_back(glm::dvec3(world * glm::dvec4(p, 1.0)));
    for (const glm::dvec3& nrm : a.normals) f.normals.push_back(normal_matrix * nrm);
    for (const glm::dvec4& t : a.tangents) f.tangents.emplace_back(linear * glm::dvec3(t), t.w);
    f.uvs = std::move(a.uvs);
    f.indices = std::move(a.indices);
    report.counts.add(check_frames(f, at, &report.wrong_examples, kMaxExamples));
  }
}

void check_node(const tinygltf::Model& m, int index, const glm::dmat4& parent,
                std::vector<bool>& mesh_used, std::vector<int>& path, FileReport& report) {
  if (std::find(path.begin(), path.end(), index) != path.end()) fail("node cycle");
  const tinygltf::Node& n = m.nodes.at(size_t(index));
  const glm::dmat4 world = parent * local_matrix(n);
  if (n.mesh >= 0) {
    mesh_used.at(size_t(n.mesh)) = true;
    const std::string name = m.meshes.at(size_t(n.mesh)).name;
    check_mesh(m, n.mesh, world, "node " + std::to_string(index) + " mesh '" + name + "' ", report);
  }
  path.push_back(index);
  for (int child : n.children) check_node(m, child, world, mesh_used, path, report);
  path.pop_back();
}

bool skip_image(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                const unsigned char*, int, void*) {
  return true;
}

// tinygltf 2.7 rejects a primitive whose indices accessor has no bufferView,
// which is how KHR_draco_mesh_compression stores them (the Draco mesh holds
// the indices). Those primitives lose their `indices` member before tinygltf
// reads the JSON; read_draco takes the indices from the Draco mesh anyway.
// Returns whether anything changed.
bool drop_draco_indices(nlohmann::json& root) {
  bool changed = false;
  if (!root.contains("meshes")) return false;
  for (nlohmann::json& mesh : root["meshes"]) {
    if (!mesh.contains("primitives")) continue;
    for (nlohmann::json& prim : mesh["primitives"])
      if (prim.contains("extensions") &&
          prim["extensions"].contains("KHR_draco_mesh_compression") && prim.contains("indices")) {
        prim.erase("indices");
        changed = true;
      }
  }
  return changed;
}

void load_gltf(const std::filesystem::path& path, tinygltf::Model& m) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot open the file");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(skip_image, nullptr);
  std::string err, warn;
  bool ok = false;
  if (path.extension() == ".glb") {
    Glb g = parse_glb(bytes);
    std::string patched = bytes;
    if (drop_draco_indices(g.json)) {
      std::string text = g.json.dump();
      while (text.size() % 4) text.push_back(' ');
      while (g.bin.size() % 4) g.bin.push_back(0);
      auto u32 = [](std::string& out, size_t v) {
        for (int i = 0; i < 4; ++i) out.push_back(char(uint8_t(v >> (8 * i))));
      };
      patched = "glTF";
      u32(patched, 2);
      u32(patched, 12 + 8 + text.size() + (g.bin.empty() ? 0 : 8 + g.bin.size()));
      u32(patched, text.size());
      patched += "JSON" + text;
      if (!g.bin.empty()) {
        u32(patched, g.bin.size());
        patched += std::string("BIN\0", 4);
        patched.append(g.bin.begin(), g.bin.end());
      }
    }
    ok = loader.LoadBinaryFromMemory(&m, &err, &warn,
                                     reinterpret_cast<const unsigned char*>(patched.data()),
                                     unsigned(patched.size()), path.parent_path().string());
  } else {
    nlohmann::json root = nlohmann::json::parse(bytes);
    const std::string text = drop_draco_indices(root) ? root.dump() : bytes;
    ok = loader.LoadASCIIFromString(&m, &err, &warn, text.data(), unsigned(text.size()),
                                    path.parent_path().string());
  }
  if (!ok) fail("tinygltf: " + err);
}

// ---------------------------------------------------------------- packs

float half_to_float(uint16_t h) {
  const int sign = h >> 15, exponent = (h >> 10) & 31, mantissa = h & 1023;
  double v;
  if (exponent == 0)
    v = std::ldexp(mantissa, -24);
  else if (exponent == 31)
    v = mantissa ? NAN : INFINITY;
  else
    v = std::ldexp(mantissa + 1024, exponent - 25);
  return float(sign ? -v : v);
}

// One attribute value decoded as SPEC.md's format table says.
glm::dvec4 decode_value(const uint8_t* at, const GeoAttributeDesc& a, const GeoBufferChunk& g) {
  glm::dvec4 v(0.0);
  auto f32 = [&](int k) {
    float f;
    std::memcpy(&f, at + 4 * k, 4);
    return double(f);
  };
  auto u16 = [&](int k) {
    uint16_t x;
    std::memcpy(&x, at + 2 * k, 2);
    return x;
  };
  auto s16 = [&](int k) {
    int16_t x;
    std::memcpy(&x, at + 2 * k, 2);
    return x;
  };
  switch (a.format) {
    case AttributeFormat::Float32x1:
    case AttributeFormat::Float32x2:
    case AttributeFormat::Float32x3:
    case AttributeFormat::Float32x4: {
      const int n = int(attribute_format_size(a.format) / 4);
      for (int k = 0; k < n; ++k) v[k] = f32(k);
      break;
    }
    case AttributeFormat::Float16x2:
    case AttributeFormat::Float16x4: {
      const int n = int(attribute_format_size(a.format) / 2);
      for (int k = 0; k < n; ++k) v[k] = half_to_float(u16(k));
      break;
    }
    case AttributeFormat::Unorm16x4:
      for (int k = 0; k < 4; ++k) v[k] = u16(k) / 65535.0;
      if (a.semantic == AttributeSemantic::Position) {
        for (int k = 0; k < 3; ++k)
          v[k] = double(g.position_offset[k]) + double(g.position_scale[k]) * v[k];
        v.w = 0.0;
      }
      break;
    case AttributeFormat::Snorm16x2: {
      double x = std::max(s16(0) / 32767.0, -1.0), y = std::max(s16(1) / 32767.0, -1.0);
      if (a.semantic == AttributeSemantic::Normal) {  // octahedral
        const double z = 1.0 - std::abs(x) - std::abs(y);
        if (z < 0) {
          const double ox = x;
          x = (1.0 - std::abs(y)) * (ox < 0 ? -1.0 : 1.0);
          y = (1.0 - std::abs(ox)) * (y < 0 ? -1.0 : 1.0);
        }
        v = glm::dvec4(glm::normalize(glm::dvec3(x, y, z)), 0.0);
      } else {
        v = glm::dvec4(x, y, 0.0, 0.0);
      }
      break;
    }
    case AttributeFormat::Snorm8x4:
      for (int k = 0; k < 4; ++k) v[k] = std::max(int8_t(at[k]) / 127.0, -1.0);
      break;
    case AttributeFormat::Unorm8x4:
      for (int k = 0; k < 4; ++k) v[k] = at[k] / 255.0;
      break;
    default:
      fail(std::string("attribute format ") + attribute_format_name(a.format) +
           " is not a float attribute");
  }
  return v;
}

// Where one semantic's values are: the vertex layout, or a stream with one
// element per vertex (a dynamic GeoBuffer keeps all but positions there).
struct Source {
  const uint8_t* base = nullptr;
  uint32_t stride = 0;
  GeoAttributeDesc attribute;
};

bool find_source(const GeoBufferChunk& g, AttributeSemantic s, Source& out) {
  for (const GeoAttributeDesc& a : g.attributes)
    if (a.semantic == s) {
      out = {g.vertices.data(), g.stride, a};
      return true;
    }
  for (const GeoStreamDesc& st : g.streams) {
    if (st.count != g.vertex_count) continue;
    for (const GeoAttributeDesc& a : st.attributes)
      if (a.semantic == s) {
        out = {st.bytes.data(), st.stride, a};
        return true;
      }
  }
  return false;
}

void check_geobuffer(const GeoBufferChunk& g, const std::string& where, FileReport& report) {
  Source pos, nrm, tan, uv;
  if (!find_source(g, AttributeSemantic::Tangent, tan)) return;  // nothing to check
  auto skip = [&](const std::string& why) {
    report.counts.skipped_other += g.index_count;
    report.notes.push_back(where + why);
  };
  if (g.primitive != PrimitiveKind::Triangles) {
    skip("tangents on a primitive that is not triangles");
    return;
  }
  if (!find_source(g, AttributeSemantic::Position, pos) ||
      !find_source(g, AttributeSemantic::Normal, nrm) ||
      !find_source(g, AttributeSemantic::Uv0, uv)) {
    skip("tangent without position, normal or uv0");
    return;
  }
  FramePrimitive f;
  auto value = [&](const Source& s, uint32_t i) {
    return decode_value(s.base + size_t(i) * s.stride + s.attribute.offset, s.attribute, g);
  };
  for (uint32_t i = 0; i < g.vertex_count; ++i) {
    f.positions.emplace_back(value(pos, i));
    f.normals.emplace_back(value(nrm, i));
    f.tangents.push_back(value(tan, i));
    f.uvs.emplace_back(value(uv, i));
  }
  if (g.index_source == IndexSourceKind::SharedQuads) {
    for (uint32_t q = 0; q < g.vertex_count / 4; ++q)
      for (uint32_t k : {0u, 1u, 2u, 0u, 2u, 3u}) f.indices.push_back(4 * q + k);
  } else {
    for (uint32_t i = 0; i < g.index_count; ++i) {
      uint32_t v = 0;
      std::memcpy(&v, g.indices.data() + size_t(i) * g.index_size, g.index_size);
      f.indices.push_back(v);
    }
  }
  report.counts.add(check_frames(f, where, &report.wrong_examples, kMaxExamples));
}

}  // namespace

FileReport check_gltf_file(const std::filesystem::path& path) {
  FileReport report;
  report.path = path;
  try {
    tinygltf::Model m;
    load_gltf(path, m);
    // Roots are the nodes no node has as a child, whether or not a scene lists them.
    std::vector<bool> is_child(m.nodes.size(), false), mesh_used(m.meshes.size(), false);
    for (const tinygltf::Node& n : m.nodes)
      for (int c : n.children) is_child.at(size_t(c)) = true;
    std::vector<int> stack;
    for (size_t i = 0; i < m.nodes.size(); ++i)
      if (!is_child[i]) check_node(m, int(i), glm::dmat4(1.0), mesh_used, stack, report);
    for (size_t i = 0; i < m.meshes.size(); ++i)
      if (!mesh_used[i]) {
        report.notes.push_back("mesh " + std::to_string(i) +
                               " is on no node: checked in its own space");
        check_mesh(m, int(i), glm::dmat4(1.0), "mesh " + std::to_string(i) + " ", report);
      }
  } catch (const std::exception& e) {
    report.error = e.what();
  }
  return report;
}

FileReport check_kpack_file(const std::filesystem::path& path) {
  FileReport report;
  report.path = path;
  try {
    const PackReader reader = PackReader::open(path);
    for (size_t i = 0; i < reader.chunk_count(); ++i) {
      const ChunkInfo& info = reader.chunk(i);
      if (info.kind != ChunkKind::GeoBuffer) continue;
      const std::vector<uint8_t> bytes = reader.decode(i);
      check_geobuffer(parse_geobuffer_chunk(bytes), "'" + info.name + "': ", report);
    }
  } catch (const std::exception& e) {
    report.error = e.what();
  }
  return report;
}

std::string describe(const FileReport& r, const std::string& name) {
  const FrameCounts& c = r.counts;
  std::string line = name + ": ";
  if (!r.error.empty()) return line + "UNREADABLE: " + r.error;
  line += std::to_string(c.checked) + " corners checked, " + std::to_string(c.wrong) + " wrong";
  if (c.wrong_at_fold) line += " (" + std::to_string(c.wrong_at_fold) + " at UV folds)";
  if (c.tangent_reversed)
    line += ", " + std::to_string(c.tangent_reversed) + " tangents against +u";
  line += ", " + std::to_string(c.skipped()) + " skipped (" + std::to_string(c.skipped_uv) +
          " zero UV area, " + std::to_string(c.skipped_degenerate) + " degenerate, " +
          std::to_string(c.skipped_other) + " not checkable)";
  if (c.checked) line += ", min cos " + fmt(c.min_cosine);
  for (const std::string& n : r.notes) line += "\n    note: " + n;
  for (const std::string& w : r.wrong_examples) line += "\n    wrong: " + w;
  return line;
}

}  // namespace kiln::test
