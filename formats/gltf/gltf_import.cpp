#include "formats/gltf/gltf_import.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <utility>
#include <vector>

#include <tiny_gltf.h>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>

#include "formats/io/read_file.h"
#include "formats/io/read_scope.h"

namespace kiln {
namespace {

using tinygltf::Accessor;
using tinygltf::Model;

[[noreturn]] void fail(const std::string& what) {
  throw std::runtime_error(what);
}

// Images are not needed for meshes; accepting them undecoded also keeps
// hostile image bytes away from the decoder.
bool skip_image(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                const unsigned char*, int, void*) {
  return true;
}

// The external files a glTF file may read: its buffers' URIs, each checked
// through the scope beforehand. tinygltf asks for them by the URI it decoded
// itself, which is the key here; anything else it asks for (images) is
// reported missing, so it is never opened (an image whose URI is also a
// buffer's gets that checked file). Paths are never expanded (tinygltf before
// 2.6.3 ran wordexp on them).
struct ExternalFiles {
  std::unordered_map<std::string, std::filesystem::path> buffers;
  uint64_t max_bytes = 0;
  std::string error;  // the first failed read, reported instead of tinygltf's
};

bool file_exists(const std::string& key, void* user) {
  const auto* files = static_cast<const ExternalFiles*>(user);
  return files->buffers.count(key) != 0;
}

std::string expand_nothing(const std::string& path, void*) {
  return path;
}

bool read_whole_file(std::vector<unsigned char>* out, std::string* err, const std::string& key,
                     void* user) {
  auto* files = static_cast<ExternalFiles*>(user);
  auto it = files->buffers.find(key);
  try {
    if (it == files->buffers.end()) fail("URI " + in_quotes(key) + " was not checked");
    const std::string bytes = read_file_text(it->second, files->max_bytes);
    out->assign(bytes.begin(), bytes.end());
    return true;
  } catch (const std::exception& e) {
    if (files->error.empty()) files->error = e.what();
    if (err) *err = e.what();
    return false;
  }
}

bool write_nothing(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err = "writing is not supported";
  return false;
}

// What tinygltf 2.7 passes to the callbacks for `uri` (its dlib::urldecode,
// which also reads '+' as a space and a bad hex digit as 0).
std::string tinygltf_decoded(const std::string& uri) {
  auto hex = [](unsigned char c) -> unsigned char {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return 0;
  };
  std::string out;
  for (size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '+') {
      out += ' ';
    } else if (uri[i] == '%' && uri.size() > i + 2) {
      out += char((hex(uri[i + 1]) << 4) | hex(uri[i + 2]));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

// A glTF URI-reference as a path: %XX sequences decoded (so "%2e%2e/" is seen
// as "../"), everything else as written.
std::string percent_decoded(std::string_view uri) {
  auto hex = [](char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  std::string out;
  for (size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] != '%') {
      out += uri[i];
      continue;
    }
    const int hi = i + 2 < uri.size() ? hex(uri[i + 1]) : -1;
    const int lo = hi >= 0 ? hex(uri[i + 2]) : -1;
    if (lo < 0) throw PathError("\"%\" must be followed by two hexadecimal digits");
    out += char(hi * 16 + lo);
    i += 2;
  }
  return out;
}

uint32_t le32(const char* p) {
  const auto* b = reinterpret_cast<const unsigned char*>(p);
  return uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
}

// The JSON chunk of a GLB file, and the length of its BIN chunk (0 without
// one), after checking the header and chunk lengths against the real size:
// tinygltf 2.7 lets a BIN chunk length run 8 bytes past the end of the data.
std::string_view glb_json(std::string_view bytes, uint64_t& bin_bytes) {
  auto bad = [](const std::string& why) { fail("not a readable glTF file: " + why); };
  const uint64_t size = bytes.size();
  if (size < 20) bad("GLB file of " + std::to_string(size) + " bytes is shorter than its header");
  const uint32_t version = le32(bytes.data() + 4);
  if (version != 2) bad("GLB version " + std::to_string(version) + " is not 2");
  const uint64_t length = le32(bytes.data() + 8);
  if (length != size)
    bad("GLB header says the file is " + std::to_string(length) + " bytes, it is " +
        std::to_string(size));
  const uint64_t json_length = le32(bytes.data() + 12);
  if (le32(bytes.data() + 16) != 0x4E4F534A) bad("the first GLB chunk is not JSON");
  if (json_length == 0 || json_length > size - 20)
    bad("GLB JSON chunk length " + std::to_string(json_length) + " runs past the end of the " +
        std::to_string(size) + "-byte file");
  const std::string_view json = bytes.substr(20, size_t(json_length));
  const uint64_t next = 20 + json_length;
  bin_bytes = 0;
  if (next == size) return json;
  if (next % 4 != 0)
    bad("GLB JSON chunk length " + std::to_string(json_length) + " is not a multiple of 4");
  if (size - next < 8) bad("GLB chunk header after the JSON chunk is truncated");
  const uint64_t bin_length = le32(bytes.data() + next);
  if (le32(bytes.data() + next + 4) != 0x004E4942) bad("the second GLB chunk is not BIN");
  if (bin_length > size - next - 8)
    bad("GLB BIN chunk length " + std::to_string(bin_length) + " runs past the end of the " +
        std::to_string(size) + "-byte file");
  bin_bytes = bin_length;
  return json;
}

// tinygltf converts JSON values (extras, extensions) recursively.
constexpr int kMaxJsonDepth = 64;

void check_json_depth(std::string_view json) {
  int depth = 0;
  bool in_string = false;
  for (size_t i = 0; i < json.size(); ++i) {
    const char c = json[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth)
        fail("JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

// The bytes a base64 data URI holds, or -1 when its payload is malformed
// (tinygltf then reports it).
int64_t data_uri_bytes(const std::string& uri) {
  const size_t comma = uri.find(',');
  const size_t n = uri.size() - comma - 1;
  if (comma == std::string::npos || n % 4 != 0) return -1;
  size_t pad = 0;
  while (pad < 2 && pad < n && uri[uri.size() - 1 - pad] == '=') ++pad;
  return int64_t(n / 4 * 3 - pad);
}

std::string item(const char* kind, size_t i) {
  std::string s = kind;
  s += ' ';
  s += std::to_string(i);
  return s;
}

// Checks every buffer and image URI through the scope, and every buffer's
// byteLength against what holds it (`bin_bytes`: the BIN chunk of a GLB), before tinygltf reads
// anything; records the buffers' files in `files`. Images are checked, not read: a URI that leaves
// the project is an error even unused. The buffers' byteLengths together must stay within the size
// cap: each buffer is a copy (of its file, data URI or the BIN chunk), and many buffers may name
// the same bytes.
void check_references(std::string_view json_text, const uint64_t* bin_bytes,
                      const std::filesystem::path& folder, const ReadScope& scope,
                      uint64_t max_bytes, ExternalFiles& files) {
  check_json_depth(json_text);
  const nlohmann::json doc = nlohmann::json::parse(json_text, nullptr, false);
  if (!doc.is_object()) return;  // tinygltf says what is wrong with it
  auto uri_of = [](const nlohmann::json& entry) -> const std::string* {
    if (!entry.is_object()) return nullptr;
    auto it = entry.find("uri");
    return it != entry.end() && it->is_string() ? &it->get_ref<const std::string&>() : nullptr;
  };
  auto resolve = [&](const std::string& what, const std::string& uri) {
    try {
      return scope.resolve(folder, percent_decoded(uri));
    } catch (const PathError& e) {
      fail(what + " URI " + in_quotes(uri) + ": " + e.what());
    }
  };
  uint64_t total = 0;
  if (auto it = doc.find("buffers"); it != doc.end() && it->is_array()) {
    for (size_t i = 0; i < it->size(); ++i) {
      const nlohmann::json& buffer = (*it)[i];
      const std::string what = item("buffer", i);
      if (!buffer.is_object()) continue;
      auto len = buffer.find("byteLength");
      if (len == buffer.end() || !len->is_number()) continue;  // tinygltf's error
      const double declared = len->get<double>();
      if (!(declared >= 0.0) || declared > double(max_bytes) ||
          uint64_t(declared) > max_bytes - total)
        fail(what + ": byteLength " + len->dump() + " takes the buffers past the limit of " +
             std::to_string(max_bytes) + " bytes");
      const uint64_t length = uint64_t(declared);
      total += length;
      const std::string* uri = uri_of(buffer);
      if (!uri || uri->empty()) {
        if (bin_bytes && *bin_bytes < length)
          fail(what + ": byteLength " + std::to_string(length) + " is more than the " +
               std::to_string(*bin_bytes) + " bytes of the GLB BIN chunk");
        continue;  // in a .gltf file, tinygltf's error
      }
      if (tinygltf::IsDataURI(*uri)) {
        const int64_t held = data_uri_bytes(*uri);
        if (held >= 0 && uint64_t(held) != length)
          fail(what + ": byteLength " + std::to_string(length) + ", but its data URI holds " +
               std::to_string(held) + " bytes");
        continue;
      }
      const std::filesystem::path path = resolve(what, *uri);
      std::error_code ec;
      if (!std::filesystem::is_regular_file(path, ec))
        fail(what + " URI " + in_quotes(*uri) + ": file " + in_quotes(path.string()) +
             " does not exist or is not a regular file");
      const uint64_t size = std::filesystem::file_size(path, ec);
      if (!ec && size != length)
        fail(what + " URI " + in_quotes(*uri) + ": the file is " + std::to_string(size) +
             " bytes, byteLength says " + std::to_string(length));
      files.buffers.emplace(tinygltf_decoded(*uri), path);
    }
  }
  if (auto it = doc.find("images"); it != doc.end() && it->is_array())
    for (size_t i = 0; i < it->size(); ++i)
      if (const std::string* uri = uri_of((*it)[i]); uri && !tinygltf::IsDataURI(*uri))
        resolve(item("image", i), *uri);
}

size_t component_size(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
    default:
      return 0;
  }
}

int component_count(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return 1;
    case TINYGLTF_TYPE_VEC2:
      return 2;
    case TINYGLTF_TYPE_VEC3:
      return 3;
    case TINYGLTF_TYPE_VEC4:
      return 4;
    default:
      return 0;
  }
}

// An accessor's elements, bounds-checked against its view and buffer once so
// that reading element i < count is always in range. `data` is null for an
// accessor without a buffer view (all zeros, as glTF specifies).
struct AccessorData {
  const uint8_t* data = nullptr;
  size_t stride = 0;
  size_t count = 0;
  int component_type = 0;
  int components = 0;
  bool normalized = false;

  double component(size_t i, int c) const {
    if (!data) return 0.0;
    const uint8_t* p = data + i * stride + size_t(c) * component_size(component_type);
    switch (component_type) {
      case TINYGLTF_COMPONENT_TYPE_BYTE: {
        const int8_t v = int8_t(*p);
        return normalized ? std::max(v / 127.0, -1.0) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
        return normalized ? *p / 255.0 : *p;
      case TINYGLTF_COMPONENT_TYPE_SHORT: {
        int16_t v;
        std::memcpy(&v, p, 2);
        return normalized ? std::max(v / 32767.0, -1.0) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t v;
        std::memcpy(&v, p, 2);
        return normalized ? v / 65535.0 : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        uint32_t v;
        std::memcpy(&v, p, 4);
        return v;
      }
      case TINYGLTF_COMPONENT_TYPE_INT: {
        int32_t v;
        std::memcpy(&v, p, 4);
        return v;
      }
      default: {
        float v;
        std::memcpy(&v, p, 4);
        return v;
      }
    }
  }
};

AccessorData accessor_data(const Model& model, int index, const std::string& where) {
  const std::string at = where + "accessor " + std::to_string(index) + ": ";
  if (index < 0 || size_t(index) >= model.accessors.size())
    fail(where + "accessor " + std::to_string(index) + " does not exist (the file has " +
         std::to_string(model.accessors.size()) + ")");
  const Accessor& acc = model.accessors[size_t(index)];
  if (acc.sparse.isSparse) fail(at + "sparse accessors are not supported");
  AccessorData out;
  out.component_type = acc.componentType;
  out.components = component_count(acc.type);
  out.normalized = acc.normalized;
  out.count = acc.count;
  const size_t csize = component_size(acc.componentType);
  if (csize == 0) fail(at + "unknown component type " + std::to_string(acc.componentType));
  if (out.components == 0) fail(at + "matrix accessors are not supported");
  const size_t elem = csize * size_t(out.components);
  if (acc.bufferView < 0) return out;
  if (size_t(acc.bufferView) >= model.bufferViews.size())
    fail(at + "buffer view " + std::to_string(acc.bufferView) + " does not exist");
  const tinygltf::BufferView& view = model.bufferViews[size_t(acc.bufferView)];
  if (view.buffer < 0 || size_t(view.buffer) >= model.buffers.size())
    fail(at + "buffer " + std::to_string(view.buffer) + " does not exist");
  const std::vector<unsigned char>& buf = model.buffers[size_t(view.buffer)].data;
  if (view.byteOffset > buf.size() || view.byteLength > buf.size() - view.byteOffset)
    fail(at + "buffer view " + std::to_string(acc.bufferView) + " runs past the end of buffer " +
         std::to_string(view.buffer) + " (" + std::to_string(buf.size()) + " bytes)");
  out.stride = view.byteStride != 0 ? view.byteStride : elem;
  if (out.stride < elem) fail(at + "byteStride is smaller than an element");
  if (out.count > 0) {
    const size_t len = view.byteLength;
    const bool fits = acc.byteOffset <= len && elem <= len - acc.byteOffset &&
                      (out.count - 1) <= (len - acc.byteOffset - elem) / out.stride;
    if (!fits)
      fail(at + std::to_string(out.count) + " elements run past the end of buffer view " +
           std::to_string(acc.bufferView) + " (" + std::to_string(len) + " bytes)");
  }
  // An empty accessor's byteOffset is unchecked: no pointer is formed from it.
  out.data = buf.data() + view.byteOffset + (out.count > 0 ? acc.byteOffset : 0);
  return out;
}

glm::dmat4 local_matrix(const tinygltf::Node& node) {
  if (node.matrix.size() == 16) return glm::make_mat4(node.matrix.data());
  glm::dmat4 m(1.0);
  if (node.translation.size() == 3)
    m = glm::translate(m,
                       glm::dvec3(node.translation[0], node.translation[1], node.translation[2]));
  if (node.rotation.size() == 4)
    m *= glm::mat4_cast(
        glm::dquat(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]));
  if (node.scale.size() == 3)
    m = glm::scale(m, glm::dvec3(node.scale[0], node.scale[1], node.scale[2]));
  return m;
}

class Importer {
 public:
  Importer(const Model& model, ImportedScene& out, uint64_t max_triangles)
      : model_(model), out_(out), max_triangles_(max_triangles) {}

  void mesh(int mesh_index, const glm::dmat4& world) {
    const tinygltf::Mesh& mesh = model_.meshes[size_t(mesh_index)];
    for (size_t p = 0; p < mesh.primitives.size(); ++p) {
      std::string where = "mesh " + std::to_string(mesh_index);
      if (!mesh.name.empty()) {
        where += " (";
        where += in_quotes(mesh.name);
        where += ")";
      }
      where += " primitive " + std::to_string(p) + ": ";
      primitive(mesh.primitives[p], world, where);
    }
  }

 private:
  void primitive(const tinygltf::Primitive& prim, const glm::dmat4& world,
                 const std::string& where) {
    const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
    if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
        mode != TINYGLTF_MODE_TRIANGLE_FAN)
      fail(where + "mode " + std::to_string(mode) +
           " is points or lines; only triangles, strips and fans are imported");
    ImportedPrimitive ip;
    auto pos = prim.attributes.find("POSITION");
    if (pos == prim.attributes.end()) fail(where + "has no POSITION attribute");
    const AccessorData pa = attribute(pos->second, where, "POSITION", {3}, true);
    const size_t n = pa.count;
    budget(where, vertices_, n, max_vertices(), "vertices");
    const glm::dmat3 linear(world);
    const glm::dmat3 normal_matrix = glm::transpose(glm::inverse(linear));
    const double det = glm::determinant(linear);
    ip.positions.resize(n);
    for (size_t i = 0; i < n; ++i) {
      const glm::dvec3 p(pa.component(i, 0), pa.component(i, 1), pa.component(i, 2));
      const glm::vec3 w(glm::dvec3(world * glm::dvec4(p, 1.0)));
      if (!std::isfinite(w.x) || !std::isfinite(w.y) || !std::isfinite(w.z))
        fail(where + "POSITION " + std::to_string(i) + " is not finite");
      ip.positions[i] = w;
    }
    auto read = [&](const char* name, std::initializer_list<int> comps, auto&& store) {
      auto it = prim.attributes.find(name);
      if (it == prim.attributes.end()) return;
      const AccessorData a = attribute(it->second, where, name, comps, false);
      if (a.count != n)
        fail(where + name + " has " + std::to_string(a.count) + " elements, POSITION " +
             std::to_string(n));
      for (size_t i = 0; i < n; ++i) {
        glm::dvec4 v(0.0, 0.0, 0.0, 1.0);
        for (int c = 0; c < a.components; ++c) v[c] = a.component(i, c);
        store(i, v);
      }
    };
    auto unit = [](glm::dvec3 v) {
      const double len = glm::length(v);
      return len > 0.0 && std::isfinite(len) ? glm::vec3(v / len) : glm::vec3(0.0f, 0.0f, 1.0f);
    };
    read("NORMAL", {3}, [&](size_t i, glm::dvec4 v) {
      ip.normals.resize(n);
      ip.normals[i] = unit(normal_matrix * glm::dvec3(v));
    });
    read("TANGENT", {4}, [&](size_t i, glm::dvec4 v) {
      ip.tangents.resize(n);
      // A mirror flips the bitangent relative to normal x tangent.
      const float sign = (v.w < 0.0) != (det < 0.0) ? -1.0f : 1.0f;
      ip.tangents[i] = glm::vec4(unit(linear * glm::dvec3(v)), sign);
    });
    read("TEXCOORD_0", {2}, [&](size_t i, glm::dvec4 v) {
      ip.uv0.resize(n);
      ip.uv0[i] = glm::vec2(glm::dvec2(v));
    });
    read("TEXCOORD_1", {2}, [&](size_t i, glm::dvec4 v) {
      ip.uv1.resize(n);
      ip.uv1[i] = glm::vec2(glm::dvec2(v));
    });
    read("COLOR_0", {3, 4}, [&](size_t i, glm::dvec4 v) {
      ip.colors.resize(n);
      ip.colors[i] = glm::vec4(v);
    });

    std::vector<uint32_t> idx;
    if (prim.indices >= 0) {
      const std::string at = where + "indices accessor " + std::to_string(prim.indices) + ": ";
      const AccessorData ia = accessor_data(model_, prim.indices, where);
      if (ia.components != 1 || (ia.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                                 ia.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                                 ia.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
        fail(at + "indices must be unsigned byte, short or int scalars");
      if (!ia.data && ia.count > 0) fail(at + "indices need a buffer view");
      budget(at, indices_, ia.count, max_vertices(), "indices");
      idx.resize(ia.count);
      for (size_t i = 0; i < ia.count; ++i) {
        const double v = ia.component(i, 0);
        if (v >= double(n))
          fail(at + "index " + std::to_string(uint64_t(v)) + " at " + std::to_string(i) +
               " is out of range for " + std::to_string(n) + " vertices");
        idx[i] = uint32_t(v);
      }
    } else {
      idx.resize(n);
      for (size_t i = 0; i < n; ++i) idx[i] = uint32_t(i);
    }
    auto add = [&](uint32_t a, uint32_t b, uint32_t c) {
      if (det < 0.0) std::swap(b, c);
      ip.triangles.insert(ip.triangles.end(), {a, b, c});
    };
    budget(where, triangles_,
           mode == TINYGLTF_MODE_TRIANGLES ? idx.size() / 3 : (idx.size() < 2 ? 0 : idx.size() - 2),
           max_triangles_, "triangles");
    if (mode == TINYGLTF_MODE_TRIANGLES) {
      if (idx.size() % 3 != 0)
        fail(where + std::to_string(idx.size()) + " indices are not a whole number of triangles");
      for (size_t i = 0; i < idx.size(); i += 3) add(idx[i], idx[i + 1], idx[i + 2]);
    } else {
      // Strips and fans use degenerate triangles as joints; they carry nothing.
      for (size_t i = 0; i + 2 < idx.size(); ++i) {
        uint32_t a, b, c;
        if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
          a = idx[i], b = idx[i + 1 + i % 2], c = idx[i + 2 - i % 2];
        } else {
          a = idx[i + 1], b = idx[i + 2], c = idx[0];
        }
        if (a != b && b != c && a != c) add(a, b, c);
      }
    }

    const size_t materials = model_.materials.size();
    if (prim.material >= 0 && size_t(prim.material) >= materials)
      fail(where + "material " + std::to_string(prim.material) + " does not exist");
    ip.material = prim.material >= 0 ? uint32_t(prim.material) : uint32_t(materials);
    out_.primitives.push_back(std::move(ip));
  }

  AccessorData attribute(int index, const std::string& where, const char* name,
                         std::initializer_list<int> comps, bool required_data) {
    AccessorData a = accessor_data(model_, index, where + name + " ");
    bool ok = false;
    for (int c : comps) ok |= a.components == c;
    if (!ok) fail(where + name + " accessor " + std::to_string(index) + " has the wrong type");
    if (required_data && !a.data)
      fail(where + name + " accessor " + std::to_string(index) + " has no buffer view");
    return a;
  }

  // Nodes may share a mesh and primitives an accessor, so the scene can be
  // far larger than the file: the totals are checked before each allocation.
  uint64_t max_vertices() const {
    return max_triangles_ > UINT64_MAX / 3 ? UINT64_MAX : 3 * max_triangles_;
  }

  void budget(const std::string& where, uint64_t& used, uint64_t more, uint64_t limit,
              const char* what) {
    if (more > limit - used)
      fail(where + "the scene has more than " + std::to_string(limit) + " " + what +
           " (the limit)");
    used += more;
  }

  const Model& model_;
  ImportedScene& out_;
  uint64_t max_triangles_;
  uint64_t vertices_ = 0;
  uint64_t indices_ = 0;
  uint64_t triangles_ = 0;
};

}  // namespace

ImportedScene read_gltf_bytes(std::string_view bytes, const std::string& name,
                              const std::filesystem::path& folder, const ReadScope& scope,
                              uint64_t max_file_bytes, uint64_t max_triangles) {
  const std::string prefix = in_quotes(name) + ": ";
  if (bytes.size() > max_file_bytes)
    fail(prefix + "the file is " + std::to_string(bytes.size()) +
         " bytes, more than the limit of " + std::to_string(max_file_bytes));
  // tinygltf takes 32-bit sizes.
  if (bytes.size() > UINT32_MAX) fail(prefix + "glTF files of 4 GiB or more are not read");
  const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
  ExternalFiles files;
  files.max_bytes = max_file_bytes;
  try {
    uint64_t bin_bytes = 0;
    const std::string_view json = binary ? glb_json(bytes, bin_bytes) : bytes;
    check_references(json, binary ? &bin_bytes : nullptr, folder, scope, max_file_bytes, files);
  } catch (const std::runtime_error& e) {
    fail(prefix + e.what());
  }

  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(skip_image, nullptr);
  tinygltf::FsCallbacks fs;
  fs.FileExists = file_exists;
  fs.ExpandFilePath = expand_nothing;
  fs.ReadWholeFile = read_whole_file;
  fs.WriteWholeFile = write_nothing;
  fs.user_data = &files;
  loader.SetFsCallbacks(fs);
  Model model;
  std::string err, warn;
  bool ok = false;
  // An empty base folder hands the callbacks each URI as written (decoded).
  try {
    const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
    ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, data, unsigned(bytes.size()), "")
                : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(),
                                             unsigned(bytes.size()), "");
  } catch (const std::exception& e) {
    err = e.what();
  }
  if (!files.error.empty()) fail(prefix + files.error);
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    fail(prefix + "not a readable glTF file: " + (err.empty() ? "unknown error" : err));
  }

  ImportedScene out;
  try {
    for (const tinygltf::Material& m : model.materials) out.materials.push_back(m.name);
    std::vector<int> roots;
    if (!model.scenes.empty()) {
      const size_t s = model.defaultScene >= 0 ? size_t(model.defaultScene) : 0;
      if (s >= model.scenes.size()) fail("scene " + std::to_string(s) + " does not exist");
      roots = model.scenes[s].nodes;
    } else {
      std::vector<bool> child(model.nodes.size(), false);
      for (const tinygltf::Node& n : model.nodes)
        for (int c : n.children)
          if (c >= 0 && size_t(c) < child.size()) child[size_t(c)] = true;
      for (size_t i = 0; i < model.nodes.size(); ++i)
        if (!child[i]) roots.push_back(int(i));
    }
    Importer importer(model, out, max_triangles);
    // Depth first without recursion, so a deep hierarchy cannot exhaust the
    // stack; a node reached twice means a cycle or a shared child.
    std::vector<bool> seen(model.nodes.size(), false);
    std::vector<std::pair<int, glm::dmat4>> stack;
    for (auto it = roots.rbegin(); it != roots.rend(); ++it)
      stack.push_back({*it, glm::dmat4(1.0)});
    while (!stack.empty()) {
      auto [index, parent] = stack.back();
      stack.pop_back();
      if (index < 0 || size_t(index) >= model.nodes.size())
        fail("node " + std::to_string(index) + " does not exist");
      if (seen[size_t(index)])
        fail("node " + std::to_string(index) + " is reached twice; nodes must form trees");
      seen[size_t(index)] = true;
      const tinygltf::Node& node = model.nodes[size_t(index)];
      const glm::dmat4 world = parent * local_matrix(node);
      if (node.mesh >= 0) {
        if (size_t(node.mesh) >= model.meshes.size())
          fail("node " + std::to_string(index) + ": mesh " + std::to_string(node.mesh) +
               " does not exist");
        importer.mesh(node.mesh, world);
      }
      for (auto it = node.children.rbegin(); it != node.children.rend(); ++it)
        stack.push_back({*it, world});
    }
  } catch (const std::runtime_error& e) {
    fail(prefix + e.what());
  }
  for (const ImportedPrimitive& p : out.primitives)
    if (p.material == out.materials.size()) {
      out.materials.push_back("");
      break;
    }
  return out;
}

ImportedScene read_gltf(const std::filesystem::path& path, const ReadScope& scope,
                        uint64_t max_file_bytes, uint64_t max_triangles) {
  const std::string bytes = read_file_text(path, max_file_bytes);
  return read_gltf_bytes(bytes, path.string(), path.parent_path(), scope, max_file_bytes,
                         max_triangles);
}

}  // namespace kiln
