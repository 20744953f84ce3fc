#include "packer/pack_builder.h"

#include <algorithm>
#include <map>
#include <stdexcept>

#include <tbb/task_arena.h>

#include <nlohmann/json.hpp>

#include "formats/pack/draco_codec.h"
#include "formats/pack/pack_chunks.h"
#include "packer/pack_records.h"

namespace kiln {

using nlohmann::json;

namespace {

json vec_json(const glm::vec3& v) {
  return {v.x, v.y, v.z};
}
json vec_json(const glm::vec4& v) {
  return {v.x, v.y, v.z, v.w};
}

// Texture chunks, each stored once per (content, encoding).
class TextureChunks {
 public:
  TextureChunks(std::vector<PackChunkInput>& chunks, TextureChunkMemo* memo)
      : chunks_(chunks), memo_(memo) {}

  // Returns the chunk name, or null json for an unused slot.
  json add(const Texture* tex, const Hash128& hash, bool srgb) {
    if (!tex) return nullptr;
    std::string name = "tex/" + hash.hex().substr(0, 16);
    name += srgb ? "-srgb" : "-linear";
    name += storage_suffix(tex->storage);
    if (names_.emplace(name, chunks_.size()).second)
      chunks_.push_back({name, ChunkKind::Texture, Codec::Zstd,
                         memo_ ? memo_->get(name, *tex, srgb) : encode_texture(*tex, srgb)});
    return name;
  }
  json add(const MaterialTexture& t, bool srgb) { return add(t.texture.get(), t.hash, srgb); }

 private:
  std::vector<PackChunkInput>& chunks_;
  TextureChunkMemo* memo_;
  std::map<std::string, size_t> names_;
};

}  // namespace

std::vector<uint8_t> TextureChunkMemo::get(const std::string& name, const Texture& texture,
                                           bool srgb) {
  // Isolated: while encode_texture's parallel loops wait, this thread may
  // only take their own tasks, never another that would ask for this entry
  // and wait on the once_flag it holds.
  std::vector<uint8_t>& data = data_.get(name, [&] {
    std::vector<uint8_t> out;
    tbb::this_task_arena::isolate([&] { out = encode_texture(texture, srgb); });
    return out;
  });
  if (hand_over_) return std::move(data);
  return data;
}

Codec geo_codec(GeoCompression compression) {
  switch (compression) {
    case GeoCompression::none:
      return Codec::None;
    case GeoCompression::zstd:
      return Codec::Zstd;
    case GeoCompression::meshopt:
      return Codec::MeshoptVertexIndex;
    case GeoCompression::meshopt_zstd:
      return Codec::MeshoptZstd;
    case GeoCompression::draco:
      return Codec::Draco;
  }
  return Codec::Zstd;
}

std::vector<PackChunkInput> assemble_pack(const std::string& project_name,
                                          const std::vector<PackMeshExport>& meshes,
                                          const std::vector<PackTextureExport>& textures,
                                          TextureChunkMemo* memo) {
  std::vector<PackChunkInput> chunks(1);  // "meta" first, filled in last
  TextureChunks tex_chunks(chunks, memo);
  json materials = json::array();
  std::map<const Material*, size_t> material_index;
  auto material_of = [&](const Material* m) -> json {
    if (!m) return nullptr;
    auto [it, inserted] = material_index.try_emplace(m, materials.size());
    if (inserted) {
      materials.push_back({{"name", m->name},
                           {"base_color_factor", vec_json(m->base_color_factor)},
                           {"metallic_factor", m->metallic_factor},
                           {"roughness_factor", m->roughness_factor},
                           {"emissive_factor", vec_json(m->emissive_factor)},
                           {"normal_scale", m->normal_scale},
                           {"occlusion_strength", m->occlusion_strength},
                           {"double_sided", m->double_sided},
                           {"alpha_mode", alpha_mode_name(resolved_alpha_mode(*m))},
                           {"alpha_cutoff", m->alpha_cutoff},
                           {"base_color", tex_chunks.add(m->base_color, true)},
                           {"metallic_roughness", tex_chunks.add(m->metallic_roughness, false)},
                           {"normal", tex_chunks.add(m->normal, false)},
                           {"occlusion", tex_chunks.add(m->occlusion, false)},
                           {"emissive", tex_chunks.add(m->emissive, true)}});
    }
    return it->second;
  };

  json exports = json::array();
  bool shared_quads = false;
  uint32_t quad_vertices = 0;  // of the largest GeoBuffer using the shared quad indices
  for (const PackMeshExport& e : meshes) {
    json geos = json::array();
    for (size_t i = 0; i < e.geobuffers.size(); ++i) {
      const GeoBuffer& g = e.geobuffers[i];
      std::string name = "geo/" + e.name + "/" + std::to_string(i);
      std::vector<uint8_t> bytes = encode_geobuffer(g);
      if (e.compression == GeoCompression::draco) {
        const std::string why = draco_unsupported_reason(parse_geobuffer_chunk(bytes));
        if (!why.empty())
          throw std::runtime_error("export '" + e.name + "': program '" + g.program +
                                   "' cannot use compression draco (GeoBuffer " +
                                   std::to_string(i) + "): " + why);
      }
      chunks.push_back({name, ChunkKind::GeoBuffer, geo_codec(e.compression), std::move(bytes)});
      geos.push_back(name);
      if (g.index_source == IndexSource::SharedQuads) {
        shared_quads = true;
        quad_vertices = std::max(quad_vertices, g.vertex_count);
      }
    }
    json slots = json::array();
    for (const Material* m : e.materials) slots.push_back(material_of(m));
    exports.push_back({{"name", e.name},
                       {"kind", "mesh"},
                       {"program", e.program},
                       {"geobuffers", geos},
                       {"materials", slots}});
  }
  for (const PackTextureExport& t : textures)
    exports.push_back({{"name", t.name},
                       {"kind", "texture"},
                       {"texture", tex_chunks.add(t.texture, t.hash, true)}});

  json meta{
      {"kiln_pack", 1}, {"name", project_name}, {"exports", exports}, {"materials", materials}};
  if (shared_quads) {
    const char* name = "geo/quads";
    chunks.push_back({name, ChunkKind::QuadIndices, Codec::Zstd,
                      encode_quad_index_chunk(quad_vertices / 4, quad_vertices <= 65536 ? 2 : 4)});
    meta["quad_indices"] = name;
  }
  std::string text = meta.dump();
  chunks[0] = {"meta", ChunkKind::Meta, Codec::Zstd,
               std::vector<uint8_t>(text.begin(), text.end())};
  return chunks;
}

}  // namespace kiln
