#include "baker/bake/preview.h"

#include <cstring>
#include <map>

#include "formats/image/png.h"

namespace kiln {

namespace {

template <class T>
std::vector<T> read_attribute(const GeoBuffer& gb, const char* semantic) {
  std::vector<T> out;
  const VertexAttribute* a = gb.layout.find(semantic);
  if (!a) return out;
  out.resize(gb.vertex_count);
  for (uint32_t v = 0; v < gb.vertex_count; ++v)
    std::memcpy(&out[v], gb.vertices.data() + size_t(v) * gb.layout.stride + a->offset, sizeof(T));
  return out;
}

std::vector<uint32_t> read_indices(const GeoBuffer& gb) {
  std::vector<uint32_t> out(gb.index_count);
  for (uint32_t i = 0; i < gb.index_count; ++i) {
    if (gb.index_size == 2) {
      uint16_t v;
      std::memcpy(&v, gb.indices.data() + size_t(i) * 2, 2);
      out[i] = v;
    } else {
      std::memcpy(&out[i], gb.indices.data() + size_t(i) * 4, 4);
    }
  }
  return out;
}

class ImageTable {
 public:
  explicit ImageTable(GltfDocument& scene) : scene_(scene) {}
  int add(const MaterialTexture& t) {
    if (!t) return -1;
    auto [it, inserted] = index_.try_emplace(t.hash, int(scene_.images.size()));
    if (inserted)
      scene_.images.push_back(
          {"", encode_png_rgba8(t.texture->rgba.data(), t.texture->width, t.texture->height)});
    return it->second;
  }

 private:
  GltfDocument& scene_;
  std::map<Hash128, int> index_;
};

}  // namespace

GltfDocument preview_scene(const std::string& name, const std::vector<GeoBuffer>& geobuffers,
                           const std::vector<const Material*>& materials) {
  GltfDocument scene;
  scene.scene_name = name;
  scene.nodes.push_back({name, 0, nullptr});
  scene.meshes.push_back({name, {}, nullptr});
  ImageTable images(scene);
  std::map<uint32_t, int> slot_to_material;
  for (const GeoBuffer& gb : geobuffers) {
    GltfPrimitive prim;
    prim.positions = read_attribute<glm::vec3>(gb, "position");
    prim.normals = read_attribute<glm::vec3>(gb, "normal");
    prim.uv0 = read_attribute<glm::vec2>(gb, "uv0");
    prim.indices = read_indices(gb);
    if (gb.material < materials.size() && materials[gb.material]) {
      auto [it, inserted] = slot_to_material.try_emplace(gb.material, int(scene.materials.size()));
      if (inserted) {
        const Material& m = *materials[gb.material];
        GltfMaterial g;
        g.name = m.name;
        g.base_color_factor = m.base_color_factor;
        g.metallic_factor = m.metallic_factor;
        g.roughness_factor = m.roughness_factor;
        g.emissive_factor = m.emissive_factor;
        g.normal_scale = m.normal_scale;
        g.occlusion_strength = m.occlusion_strength;
        g.double_sided = m.double_sided;
        g.base_color_image = images.add(m.base_color);
        g.metallic_roughness_image = images.add(m.metallic_roughness);
        g.normal_image = images.add(m.normal);
        g.occlusion_image = images.add(m.occlusion);
        g.emissive_image = images.add(m.emissive);
        scene.materials.push_back(std::move(g));
      }
      prim.material = it->second;
    }
    scene.meshes[0].primitives.push_back(std::move(prim));
  }
  return scene;
}

}  // namespace kiln
