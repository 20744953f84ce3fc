#include "formats/gltf/glb_writer.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <span>
#include <sstream>
#include <stdexcept>

#include <tiny_gltf.h>
#include <nlohmann/json.hpp>

#include "formats/io/atomic_file.h"

namespace kiln {

namespace {

[[noreturn]] void fail(const std::string& why) {
  throw std::runtime_error("GLB: " + why);
}

// The shortest decimal that reads back as `f`, as a double: 0.8f is written
// as 0.8 rather than 0.800000011920929. Used for material factors, where the
// JSON is read by people; accessor bounds keep the exact float value.
double short_double(float f) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, f);
  double d = 0.0;
  std::from_chars(buf, res.ptr, d);
  return d;
}

// Collects all binary data in one buffer; every bufferView starts on a
// 4-byte boundary, which satisfies the alignment of every component type.
class BinBuilder {
 public:
  explicit BinBuilder(tinygltf::Model& model) : model_(model) {}

  // Appends `size` bytes as a new bufferView and returns its index. `target`
  // is 0 for data that is not vertex or index data (images).
  int add_view(const void* data, size_t size, int target) {
    while (bin_.size() % 4 != 0) bin_.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = bin_.size();
    view.byteLength = size;
    view.target = target;
    const auto* bytes = static_cast<const unsigned char*>(data);
    bin_.insert(bin_.end(), bytes, bytes + size);
    model_.bufferViews.push_back(std::move(view));
    return int(model_.bufferViews.size() - 1);
  }

  // Adds the buffer itself; glTF forbids a zero-length buffer, so nothing is
  // added when no data was written.
  void finish() {
    if (bin_.empty()) return;
    tinygltf::Buffer buffer;
    buffer.data = std::move(bin_);
    model_.buffers.push_back(std::move(buffer));
  }

 private:
  tinygltf::Model& model_;
  std::vector<unsigned char> bin_;
};

int add_accessor(tinygltf::Model& model, int view, int component_type, int type, size_t count,
                 std::vector<double> min = {}, std::vector<double> max = {}) {
  tinygltf::Accessor acc;
  acc.bufferView = view;
  acc.byteOffset = 0;
  acc.componentType = component_type;
  acc.type = type;
  acc.count = count;
  acc.minValues = std::move(min);
  acc.maxValues = std::move(max);
  model.accessors.push_back(std::move(acc));
  return int(model.accessors.size() - 1);
}

int add_positions(tinygltf::Model& model, BinBuilder& bin, const std::vector<glm::vec3>& p) {
  // min/max are required on POSITION; they are the exact float values, since
  // validators compare them with the data bit for bit.
  glm::vec3 lo(std::numeric_limits<float>::max());
  glm::vec3 hi(std::numeric_limits<float>::lowest());
  for (const glm::vec3& v : p) {
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
      fail("non-finite vertex position");
    lo = glm::min(lo, v);
    hi = glm::max(hi, v);
  }
  int view = bin.add_view(p.data(), p.size() * sizeof(glm::vec3), TINYGLTF_TARGET_ARRAY_BUFFER);
  return add_accessor(model, view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, p.size(),
                      {lo.x, lo.y, lo.z}, {hi.x, hi.y, hi.z});
}

int add_normals(tinygltf::Model& model, BinBuilder& bin, const std::vector<glm::vec3>& n) {
  // glTF requires unit normals. A zero or non-finite normal has no direction;
  // +Z stands in so the file stays valid.
  std::vector<glm::vec3> unit(n.size());
  for (size_t i = 0; i < n.size(); ++i) {
    float len = glm::length(n[i]);
    unit[i] = (std::isfinite(len) && len > 0.0f) ? n[i] / len : glm::vec3(0.0f, 0.0f, 1.0f);
  }
  int view =
      bin.add_view(unit.data(), unit.size() * sizeof(glm::vec3), TINYGLTF_TARGET_ARRAY_BUFFER);
  return add_accessor(model, view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, n.size());
}

int add_uvs(tinygltf::Model& model, BinBuilder& bin, const std::vector<glm::vec2>& uv) {
  int view = bin.add_view(uv.data(), uv.size() * sizeof(glm::vec2), TINYGLTF_TARGET_ARRAY_BUFFER);
  return add_accessor(model, view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, uv.size());
}

int add_indices(tinygltf::Model& model, BinBuilder& bin, const std::vector<uint32_t>& idx,
                uint32_t max_index) {
  // 65535 is the primitive-restart value of 16-bit indices and may not occur
  // as an index, so 16 bits are used only up to 65534.
  if (max_index < 0xffffu) {
    std::vector<uint16_t> narrow(idx.begin(), idx.end());
    int view = bin.add_view(narrow.data(), narrow.size() * sizeof(uint16_t),
                            TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    return add_accessor(model, view, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR,
                        idx.size());
  }
  int view =
      bin.add_view(idx.data(), idx.size() * sizeof(uint32_t), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  return add_accessor(model, view, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR,
                      idx.size());
}

// Returns the primitive's max index after checking it against the arrays;
// throws when the primitive is malformed.
uint32_t check_primitive(const GltfScene& scene, size_t i) {
  const GltfPrimitive& p = scene.primitives[i];
  const std::string where = "primitive " + std::to_string(i) + ": ";
  if (!p.normals.empty() && p.normals.size() != p.positions.size())
    fail(where + std::to_string(p.normals.size()) + " normals for " +
         std::to_string(p.positions.size()) + " positions");
  if (!p.uv0.empty() && p.uv0.size() != p.positions.size())
    fail(where + std::to_string(p.uv0.size()) + " UVs for " + std::to_string(p.positions.size()) +
         " positions");
  if (p.indices.size() % 3 != 0)
    fail(where + std::to_string(p.indices.size()) + " indices is not a whole number of triangles");
  if (p.material < -1 || p.material >= int(scene.materials.size()))
    fail(where + "material " + std::to_string(p.material) + " does not exist");
  uint32_t max_index = 0;
  for (uint32_t v : p.indices) max_index = std::max(max_index, v);
  if (!p.indices.empty() && max_index >= p.positions.size())
    fail(where + "index " + std::to_string(max_index) + " out of range for " +
         std::to_string(p.positions.size()) + " positions");
  return max_index;
}

uint32_t read_u32(const std::string& s, size_t at) {
  return uint32_t(uint8_t(s[at])) | uint32_t(uint8_t(s[at + 1])) << 8 |
         uint32_t(uint8_t(s[at + 2])) << 16 | uint32_t(uint8_t(s[at + 3])) << 24;
}

void put_u32(std::vector<uint8_t>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
}

// tinygltf 2.7 serialises an object whose members all have default values as
// `null` rather than `{}` (a node without mesh or name, an unnamed material
// with glTF's default factors), and glTF requires objects there. tinygltf has
// no option for this, so its JSON chunk is patched: null entries of the
// top-level arrays become {} and the GLB is re-framed around the same BIN
// chunk. Anything else is passed through unchanged.
std::vector<uint8_t> fix_null_objects(const std::string& glb) {
  if (glb.size() < 20 || glb.compare(0, 4, "glTF") != 0 || read_u32(glb, 16) != 0x4E4F534Au)
    fail("tinygltf wrote an unexpected GLB layout");
  const size_t json_len = read_u32(glb, 12);
  if (20 + json_len > glb.size()) fail("tinygltf wrote a truncated GLB");
  nlohmann::json doc = nlohmann::json::parse(glb.begin() + 20, glb.begin() + 20 + json_len);
  bool changed = false;
  for (auto& [key, value] : doc.items()) {
    if (!value.is_array()) continue;
    for (auto& element : value)
      if (element.is_null()) {
        element = nlohmann::json::object();
        changed = true;
      }
  }
  if (!changed) return std::vector<uint8_t>(glb.begin(), glb.end());

  std::string json = doc.dump();
  while (json.size() % 4 != 0) json.push_back(' ');   // JSON chunks pad with spaces
  const std::string bin = glb.substr(20 + json_len);  // BIN chunk header and data, if any
  std::vector<uint8_t> out;
  out.reserve(20 + json.size() + bin.size());
  out.insert(out.end(), {'g', 'l', 'T', 'F'});
  put_u32(out, 2);
  put_u32(out, uint32_t(20 + json.size() + bin.size()));
  put_u32(out, uint32_t(json.size()));
  put_u32(out, 0x4E4F534Au);  // "JSON"
  out.insert(out.end(), json.begin(), json.end());
  out.insert(out.end(), bin.begin(), bin.end());
  return out;
}

}  // namespace

std::vector<uint8_t> build_glb(const GltfScene& scene) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "kiln";
  BinBuilder bin(model);

  // Images: embedded PNG bytes behind a bufferView. tinygltf serialises an
  // image with a bufferView and no URI as-is (no re-encoding, no callback).
  for (size_t i = 0; i < scene.images.size(); ++i) {
    const GltfImage& img = scene.images[i];
    if (img.png.empty()) fail("image " + std::to_string(i) + " has no data");
    tinygltf::Image image;
    image.mimeType = "image/png";
    image.bufferView = bin.add_view(img.png.data(), img.png.size(), 0);
    model.images.push_back(std::move(image));
  }

  // Textures: one per used image, numbered in order of first use, all
  // sharing one sampler (created only when some texture exists).
  std::map<int, int> texture_of_image;
  auto texture_for = [&](int image, const std::string& material) -> int {
    if (image < 0) return -1;
    if (image >= int(scene.images.size()))
      fail("material '" + material + "': image " + std::to_string(image) + " does not exist");
    auto [it, added] = texture_of_image.try_emplace(image, int(model.textures.size()));
    if (added) {
      if (model.samplers.empty()) {
        tinygltf::Sampler sampler;
        sampler.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
        sampler.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
        sampler.wrapS = TINYGLTF_TEXTURE_WRAP_REPEAT;
        sampler.wrapT = TINYGLTF_TEXTURE_WRAP_REPEAT;
        model.samplers.push_back(sampler);
      }
      tinygltf::Texture texture;
      texture.sampler = 0;
      texture.source = image;
      model.textures.push_back(std::move(texture));
    }
    return it->second;
  };

  for (const GltfMaterial& m : scene.materials) {
    tinygltf::Material mat;
    mat.name = m.name;
    auto& pbr = mat.pbrMetallicRoughness;
    pbr.baseColorFactor = {short_double(m.base_color_factor.r), short_double(m.base_color_factor.g),
                           short_double(m.base_color_factor.b),
                           short_double(m.base_color_factor.a)};
    pbr.metallicFactor = short_double(m.metallic_factor);
    pbr.roughnessFactor = short_double(m.roughness_factor);
    pbr.baseColorTexture.index = texture_for(m.base_color_image, m.name);
    pbr.metallicRoughnessTexture.index = texture_for(m.metallic_roughness_image, m.name);
    mat.normalTexture.index = texture_for(m.normal_image, m.name);
    mat.normalTexture.scale = short_double(m.normal_scale);
    mat.occlusionTexture.index = texture_for(m.occlusion_image, m.name);
    mat.occlusionTexture.strength = short_double(m.occlusion_strength);
    mat.emissiveTexture.index = texture_for(m.emissive_image, m.name);
    mat.emissiveFactor = {short_double(m.emissive_factor.r), short_double(m.emissive_factor.g),
                          short_double(m.emissive_factor.b)};
    mat.doubleSided = m.double_sided;
    model.materials.push_back(std::move(mat));
  }

  tinygltf::Mesh mesh;
  mesh.name = scene.name;
  for (size_t i = 0; i < scene.primitives.size(); ++i) {
    const GltfPrimitive& p = scene.primitives[i];
    uint32_t max_index = check_primitive(scene, i);
    if (p.indices.empty()) continue;  // no triangles: nothing to draw
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.material = p.material;
    prim.attributes["POSITION"] = add_positions(model, bin, p.positions);
    if (!p.normals.empty()) prim.attributes["NORMAL"] = add_normals(model, bin, p.normals);
    if (!p.uv0.empty()) prim.attributes["TEXCOORD_0"] = add_uvs(model, bin, p.uv0);
    prim.indices = add_indices(model, bin, p.indices, max_index);
    mesh.primitives.push_back(std::move(prim));
  }

  // A mesh needs at least one primitive; without one the node stays empty.
  tinygltf::Node node;
  node.name = scene.name;
  if (!mesh.primitives.empty()) {
    model.meshes.push_back(std::move(mesh));
    node.mesh = 0;
  }
  model.nodes.push_back(std::move(node));
  tinygltf::Scene gscene;
  gscene.name = scene.name;
  gscene.nodes = {0};
  model.scenes.push_back(std::move(gscene));
  model.defaultScene = 0;
  bin.finish();

  // tinygltf writes the JSON with nlohmann::json, whose objects are sorted
  // maps, so the output is a pure function of the model.
  std::ostringstream out(std::ios::binary);
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, out, false, true)) fail("tinygltf could not write");
  return fix_null_objects(out.str());
}

void write_glb(const std::filesystem::path& path, const GltfScene& scene) {
  std::vector<uint8_t> glb;
  try {
    glb = build_glb(scene);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path.string() + ": " + e.what());
  }
  write_file_atomic(path, std::span<const uint8_t>(glb));
}

}  // namespace kiln
