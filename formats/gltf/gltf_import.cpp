#include "formats/gltf/gltf_import.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <tiny_gltf.h>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "formats/io/read_file.h"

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
  out.data = buf.data() + view.byteOffset + acc.byteOffset;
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
  Importer(const Model& model, ImportedScene& out) : model_(model), out_(out) {}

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

  const Model& model_;
  ImportedScene& out_;
};

}  // namespace

ImportedScene read_gltf(const std::filesystem::path& path) {
  const std::string prefix = in_quotes(path.string()) + ": ";
  require_regular_file(path);
  char magic[4] = {};
  {
    std::ifstream in(path, std::ios::binary);
    in.read(magic, 4);
  }
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(skip_image, nullptr);
  Model model;
  std::string err, warn;
  bool ok = false;
  try {
    ok = std::memcmp(magic, "glTF", 4) == 0
             ? loader.LoadBinaryFromFile(&model, &err, &warn, path.string())
             : loader.LoadASCIIFromFile(&model, &err, &warn, path.string());
  } catch (const std::exception& e) {
    err = e.what();
  }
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
    Importer importer(model, out);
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

}  // namespace kiln
