#include "baker/bake/export_stage.h"

#include <algorithm>
#include <exception>
#include <optional>

#include <fmt/format.h>

#include "baker/bake/output_bundle.h"
#include "baker/cache/cache_store.h"
#include "packer/program_kinds.h"
#include "packer/programs.h"

namespace kiln {

namespace {

PreviewBounds bounds_of(const PreviewMesh& m) {
  PreviewBounds out;
  out.valid = m.bounds_min.x <= m.bounds_max.x;
  if (out.valid) {
    out.min = m.bounds_min;
    out.max = m.bounds_max;
  }
  return out;
}

template <class T>
const T& value_as(const BakeRun& run, size_t node) {
  return *std::get<std::shared_ptr<T>>(run.root_values.at(node));
}

// The GeoBuffers and encoded preview mesh of a mesh export whose mesh,
// materials and declaration did not change, from the cache; else built here
// and kept there.
void build_mesh_geometry(BakeRun& run, size_t i, const Mesh& mesh, ExportOutput& out) {
  CacheStore* store = run.opts.store;
  const Hash128 key = store ? export_entry_key(run.graph, i, run.opts) : Hash128{};
  if (store)
    if (std::optional<std::vector<uint8_t>> bytes = store->get("export", key)) {
      std::string why;
      if (std::optional<ExportEntry> entry = decode_export_entry(*bytes, why)) {
        out.mesh.geobuffers = std::move(entry->geobuffers);
        out.preview_mesh = std::move(entry->preview);
        return;
      }
    }
  out.mesh.geobuffers = build_program(mesh, run.export_options[i].program);
  out.preview_mesh = encode_preview_mesh(out.preview, run.opts.preview);
  ++run.preview_meshes_encoded;
  if (store)
    store->put("export", key, encode_export_entry({out.mesh.geobuffers, out.preview_mesh}));
}

void build_mesh_export(BakeRun& run, size_t i, ExportOutput& out) {
  const ResolvedExport& x = run.graph.exports[i];
  const Mesh& mesh = value_as<Mesh>(run, x.node);
  out.is_mesh = true;
  out.mesh.name = x.decl.name;
  out.mesh.program = x.decl.program;
  out.mesh.compression = run.export_options[i].compression;
  for (size_t m : x.materials) out.mesh.materials.push_back(&value_as<Material>(run, m));
  const GraphNode& node = run.graph.nodes[x.node];
  // Points at out.mesh.geobuffers: the outputs never move once built.
  out.preview = {x.decl.name,
                 x.decl.program,
                 node.id,
                 node.hash.hex(),
                 &out.mesh.geobuffers,
                 out.mesh.materials,
                 !mesh.corner_tangent.empty()};
  build_mesh_geometry(run, i, mesh, out);
  out.bounds = bounds_of(out.preview_mesh);
  const PreviewImages images = preview_images(run.pngs, out.mesh.materials);
  PreviewBuilder preview(x.decl.name, images);
  preview.add(out.preview, out.preview_mesh);
  out.files = preview_files(preview.document(), x.decl.name, run.opts);
}

void build_texture_export(BakeRun& run, size_t i, ExportOutput& out) {
  const ResolvedExport& x = run.graph.exports[i];
  const Texture& tex = value_as<Texture>(run, x.node);
  const Hash128& hash = run.graph.nodes[x.node].hash;
  out.texture = {x.decl.name, &tex, hash};
  out.files.push_back({x.decl.name + ".png", run.pngs.get(hash, tex)});
}

// The export's pack chunks (its GeoBuffers, its texture or its materials'
// textures) encoded now, beside the ops still running, into
// run.chunk_encodings, where the pack finds them.
void encode_export_chunks(BakeRun& run, ExportOutput& out) {
  std::vector<PackMeshExport> meshes;
  std::vector<PackTextureExport> textures;
  if (out.is_mesh)
    meshes.push_back(std::move(out.mesh));  // moved back below: previews point into it
  else
    textures.push_back(out.texture);
  PackBuildStats stats;
  std::exception_ptr error;
  try {
    std::vector<PackChunkInput> chunks =
        assemble_pack(run.project.name, meshes, textures, &run.texture_chunks);
    // The meta chunk is the whole pack's, made at its end.
    std::erase_if(chunks, [](const PackChunkInput& c) { return c.kind == ChunkKind::Meta; });
    encode_pack_chunks(chunks, run.chunk_encodings, &stats, run.pack_level);
  } catch (...) {
    error = std::current_exception();
  }
  if (out.is_mesh) out.mesh = std::move(meshes[0]);
  if (error) std::rethrow_exception(error);
  run.add_early_encode_ms(stats.encode_ms);
}

// The names of the textured slots of `m`, or "" when it has none.
std::string textured_slot_names(const Material& m) {
  std::string names;
  for (const MaterialSlot& s : texture_slots(m))
    if (*s.texture) names += (names.empty() ? "" : ", ") + std::string(s.name);
  return names;
}

// A textured material on vertices without UVs samples one texel everywhere
// (the packer writes zero UVs), which no viewer can show as meant. Only the
// static and dynamic programs take UVs from the mesh; the others make their
// own. A warning, not an error: the bake is still well-formed.
void warn_of_textures_without_uvs(BakeRun& run, size_t i, uint32_t slots) {
  const ResolvedExport& x = run.graph.exports[i];
  const ExportOutput& out = run.outputs[i];
  const Mesh& mesh = value_as<Mesh>(run, x.node);
  const ProgramKind* kind = find_program_kind(x.decl.program);
  if (!kind || !kind->vertex_layout || mesh.corner_count() == 0) return;
  // No list: the mesh's own attributes, so only the mesh can lack UVs.
  const std::vector<std::string>& attrs = run.export_options[i].program.attributes;
  const bool laid_out =
      attrs.empty() || std::find(attrs.begin(), attrs.end(), "uv0") != attrs.end();
  if (laid_out && !mesh.corner_uv0.empty()) return;
  const std::vector<const Material*>& materials = out.mesh.materials;
  for (size_t k = 0; k < materials.size() && k < slots; ++k) {
    const std::string textured = textured_slot_names(*materials[k]);
    if (textured.empty()) continue;
    const std::string why =
        !laid_out ? std::string("the export's vertex attributes leave out uv0")
                  : fmt::format(
                        "mesh '{}' has no UVs (add mesh.uvproject, or import a mesh with "
                        "UVs)",
                        x.decl.mesh);
    run.diags.warning(*run.project.docs[x.decl.doc],
                      x.decl.pointer + "/materials/" + std::to_string(k), "",
                      fmt::format("export '{}': material '{}' is textured ({}) but {}: every "
                                  "texture shows a single texel",
                                  x.decl.name, materials[k]->name, textured, why));
  }
}

// More material slots used than the export names: the rest show the default.
void warn_of_missing_materials(BakeRun& run, size_t i, uint32_t slots) {
  const ResolvedExport& x = run.graph.exports[i];
  const ProgramKind* kind = find_program_kind(x.decl.program);
  // Shadow volumes are not shaded: no material is needed.
  if (slots <= x.materials.size() || !kind || !kind->shaded) return;
  run.diags.warning(
      *run.project.docs[x.decl.doc], x.decl.pointer, "",
      fmt::format("export '{}': the mesh uses {} material slot{} but the export names "
                  "{} material{}; the others get the default material",
                  x.decl.name, slots, slots == 1 ? "" : "s", x.materials.size(),
                  x.materials.size() == 1 ? "" : "s"));
}

}  // namespace

std::vector<GltfFile> preview_files(const GltfDocument& doc, const std::string& stem,
                                    const BakeOptions& opts) {
  std::vector<GltfFile> files;
  files.push_back({stem + ".glb", build_glb(doc, opts.preview)});
  if (opts.gltf_files)
    for (GltfFile& f : build_gltf(doc, stem, opts.preview)) files.push_back(std::move(f));
  return files;
}

PreviewImages preview_images(PngCache& pngs, const std::vector<const Material*>& materials) {
  PreviewImages images;
  for (const Material* m : materials)
    if (m)
      for (const MaterialSlot& s : texture_slots(*m))
        if (*s.texture && !images.count(s.texture->hash))
          images.emplace(s.texture->hash, pngs.get(s.texture->hash, *s.texture->texture));
  return images;
}

void build_export(BakeRun& run, size_t i) {
  ExportOutput& out = run.outputs[i];
  try {
    if (!run.graph.exports[i].decl.mesh.empty())
      build_mesh_export(run, i, out);
    else
      build_texture_export(run, i, out);
    encode_export_chunks(run, out);
  } catch (const std::exception& e) {
    out.error = e.what();
  }
}

bool check_built_exports(BakeRun& run) {
  for (size_t i = 0; i < run.graph.exports.size(); ++i) {
    if (!run.wanted[i]) continue;
    const ResolvedExport& x = run.graph.exports[i];
    const ExportOutput& out = run.outputs[i];
    if (!out.error.empty()) {
      run.diags.error(*run.project.docs[x.decl.doc], x.decl.pointer, "",
                      fmt::format("export '{}': {}", x.decl.name, out.error));
      continue;
    }
    if (!out.is_mesh) continue;
    uint32_t slots = 0;
    for (const GeoBuffer& gb : out.mesh.geobuffers) slots = std::max(slots, gb.material + 1);
    warn_of_textures_without_uvs(run, i, slots);
    warn_of_missing_materials(run, i, slots);
  }
  return !run.diags.has_errors();
}

}  // namespace kiln
