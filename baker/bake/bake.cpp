#include "baker/bake/bake.h"

#include <chrono>
#include <cstdint>
#include <exception>
#include <map>
#include <set>

#include <fmt/format.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include "baker/bake/export_options.h"
#include "baker/bake/output_bundle.h"
#include "baker/bake/preview.h"
#include "baker/cache/chunk_store.h"
#include "baker/cache/local_cache.h"
#include "baker/cache/op_manifest.h"
#include "baker/graph/evaluator.h"
#include "formats/gltf/gltf_writer.h"
#include "formats/image/png.h"
#include "formats/io/atomic_file.h"
#include "formats/pack/pack_writer.h"
#include "packer/pack_builder.h"
#include "packer/program_kinds.h"
#include "packer/programs.h"

namespace kiln {

namespace fs = std::filesystem;

namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Limits::max_memory as the evaluator takes it: 0 means half of physical
// memory (no budget when the system cannot say how much there is).
uint64_t memory_budget(uint64_t max_memory) {
  if (max_memory) return max_memory;
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return 0;
  return uint64_t(pages) * uint64_t(page) / 2;
}

// Temporaries of outputs older than this were left by a bake that was killed
// (a live one renames or removes its own within moments); bakes writing the
// same outputs remove them.
constexpr std::chrono::hours kStaleOutputTemporaryAge{1};

constexpr size_t kPackFile = SIZE_MAX;
constexpr size_t kSceneFile = SIZE_MAX - 1;

struct OutputFile {
  fs::path path;
  std::vector<uint8_t> bytes;
  size_t export_index = kPackFile;  // or kSceneFile, else the export's index
};

// Everything one export turns into, computed before anything is written.
struct ExportOutput {
  PackMeshExport mesh;
  PackTextureExport texture;
  bool is_mesh = false;
  PreviewSource preview;
  PreviewBounds bounds;
  std::vector<GltfFile> files;  // .glb (and .gltf files) or .png, named relative to out_dir
};

PreviewBounds bounds_of(const PreviewBuilder& b) {
  PreviewBounds out;
  out.valid = b.bounds_min().x <= b.bounds_max().x;
  if (out.valid) {
    out.min = b.bounds_min();
    out.max = b.bounds_max();
  }
  return out;
}

// The preview files of a document named `stem`: the .glb, then with
// gltf_files the .gltf and the files it references.
std::vector<GltfFile> preview_files(const GltfDocument& doc, const std::string& stem,
                                    const BakeOptions& opts) {
  std::vector<GltfFile> files;
  files.push_back({stem + ".glb", build_glb(doc, opts.preview)});
  if (opts.gltf_files)
    for (GltfFile& f : build_gltf(doc, stem, opts.preview)) files.push_back(std::move(f));
  return files;
}

// The PNG of a texture whose content hash is `hash`: from the cache when it
// holds one (kind "png", keyed by that hash and png_encoding_version()), else
// encoded and kept there. PNG encoding is a good part of a re-bake's time
// when only a few textures changed.
std::vector<uint8_t> texture_png(CacheStore* store, const Hash128& hash, const Texture& t) {
  Hasher h;
  h.add("png");
  h.add(png_encoding_version());
  h.add(hash);
  const Hash128 key = h.finish();
  if (store)
    if (std::optional<std::vector<uint8_t>> png = store->get("png", key)) return std::move(*png);
  std::vector<uint8_t> png = encode_png_rgba8(t.rgba.data(), t.width, t.height);
  if (store) store->put("png", key, png);
  return png;
}

// PNGs of every texture the mesh exports' materials use, encoded once for the
// exports' previews and the scene; each texture is encoded by one task.
PreviewImages encode_preview_images(const std::vector<const Material*>& materials,
                                    CacheStore* store) {
  std::map<Hash128, const Texture*> unique;
  for (const Material* m : materials)
    for (const MaterialSlot& s : texture_slots(*m))
      if (*s.texture) unique.emplace(s.texture->hash, s.texture->texture.get());
  std::vector<std::pair<Hash128, const Texture*>> list(unique.begin(), unique.end());
  std::vector<std::vector<uint8_t>> pngs(list.size());
  tbb::parallel_for(size_t(0), list.size(), [&](size_t i) {
    const Texture& t = *list[i].second;
    pngs[i] = texture_png(store, list[i].first, t);
  });
  PreviewImages images;
  for (size_t i = 0; i < list.size(); ++i) images.emplace(list[i].first, std::move(pngs[i]));
  return images;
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
void warn_of_textures_without_uvs(const ResolvedExport& x, const JsonDocument& doc,
                                  const Mesh& mesh, const ExportOptions& options,
                                  const std::vector<const Material*>& materials, uint32_t slots,
                                  Diagnostics& diags) {
  if (!find_program_kind(x.decl.program)->vertex_layout || mesh.corner_count() == 0) return;
  const std::vector<std::string>& attrs = options.program.attributes;
  const bool laid_out = std::find(attrs.begin(), attrs.end(), "uv0") != attrs.end();
  if (laid_out && !mesh.corner_uv0.empty()) return;
  for (size_t k = 0; k < materials.size() && k < slots; ++k) {
    const std::string textured = textured_slot_names(*materials[k]);
    if (textured.empty()) continue;
    const std::string why =
        !laid_out ? std::string("the export's vertex attributes leave out uv0")
                  : fmt::format(
                        "mesh '{}' has no UVs (add mesh.uvproject, or import a mesh with "
                        "UVs)",
                        x.decl.mesh);
    diags.warning(doc, x.decl.pointer + "/materials/" + std::to_string(k), "",
                  fmt::format("export '{}': material '{}' is textured ({}) but {}: every texture "
                              "shows a single texel",
                              x.decl.name, materials[k]->name, textured, why));
  }
}

}  // namespace

bool check_project(const fs::path& path, const LoadOptions& load, Diagnostics& diags,
                   Graph* graph) {
  Project project = load_project(path, diags, load);
  if (diags.has_errors()) return false;
  Graph g = build_graph(project, Registry::global(), diags);
  if (diags.has_errors()) return false;
  for (const ResolvedExport& x : g.exports) {
    ExportOptions unused;
    if (!x.decl.mesh.empty()) read_export_options(x.decl, *project.docs[x.decl.doc], diags, unused);
  }
  if (diags.has_errors()) return false;
  if (graph) *graph = std::move(g);
  return true;
}

std::vector<size_t> bake_roots(const Graph& graph, const std::vector<bool>* wanted) {
  std::vector<size_t> roots;
  std::set<size_t> seen;
  auto want = [&](size_t node) {
    if (seen.insert(node).second) roots.push_back(node);
  };
  for (size_t i = 0; i < graph.exports.size(); ++i) {
    if (wanted && !(*wanted)[i]) continue;
    want(graph.exports[i].node);
    for (size_t m : graph.exports[i].materials) want(m);
  }
  return roots;
}

BakeReport bake_project(const fs::path& path, const BakeOptions& opts, Diagnostics& diags) {
  auto t0 = std::chrono::steady_clock::now();
  BakeReport report;
  report.file = path;
  // -j N means N threads. TBB caps every arena at the core count unless the
  // process allows more, which would make -j 4 on a two-core machine two
  // threads, and a check that outputs do not depend on the thread count
  // compare less than it says.
  std::optional<tbb::global_control> allow;
  if (opts.threads > tbb::info::default_concurrency())
    allow.emplace(tbb::global_control::max_allowed_parallelism, size_t(opts.threads));
  report.threads = opts.threads > 0 ? opts.threads : tbb::this_task_arena::max_concurrency();
  // Checked between the phases; the report then says why nothing was written.
  auto stop_requested = [&] { return report.cancelled = opts.cancel && opts.cancel->load(); };
  Project project = load_project(path, diags, opts.load);
  report.project = project.name;
  if (diags.has_errors()) return report;
  Graph graph = build_graph(project, Registry::global(), diags);
  if (diags.has_errors()) return report;
  // Export settings are checked before anything runs.
  std::vector<ExportOptions> export_options(graph.exports.size());
  for (size_t i = 0; i < graph.exports.size(); ++i) {
    const ExportDecl& x = graph.exports[i].decl;
    if (!x.mesh.empty()) read_export_options(x, *project.docs[x.doc], diags, export_options[i]);
  }
  if (diags.has_errors()) return report;
  // A shard bakes some exports; a whole bake all of them.
  const bool sharded = opts.shard_exports.has_value();
  std::vector<bool> wanted(graph.exports.size(), !sharded);
  if (sharded)
    for (size_t i : *opts.shard_exports) wanted.at(i) = true;

  std::vector<OutputFile> files;
  std::vector<PreviewBounds> export_bounds(graph.exports.size());
  PreviewBounds scene_bounds;
  const PackLevel pack_level =
      opts.pack_level.value_or(project.pack_level.value_or(PackLevel::Default));
  report.pack_build.level = pack_level;
  const Hash128 bundle_key = output_bundle_key(graph, project.name, opts, pack_level);
  bool from_cache = false;
  if (opts.store)
    if (std::optional<std::vector<uint8_t>> bytes = opts.store->get("output", bundle_key)) {
      std::string why;
      std::optional<OutputBundle> bundle = decode_output_bundle(*bytes, why);
      if (bundle && bundle->export_bounds.size() == graph.exports.size()) {
        from_cache = true;
        for (BundleFile& f : bundle->files)
          files.push_back({opts.out_dir / f.name, std::move(f.bytes), size_t(f.owner)});
        export_bounds = bundle->export_bounds;
        scene_bounds = bundle->scene_bounds;
        report.ops = std::move(bundle->ops);
        for (const BundleWarning& w : bundle->warnings)
          if (w.doc < project.docs.size())
            diags.warning(*project.docs[w.doc], w.pointer, w.op_id, w.message);
      } else {
        Diagnostic d;
        d.severity = Severity::Warning;
        d.file = opts.store->entry_path("output", bundle_key).string();
        d.message = "cache entry is not outputs this kiln reads (" + why + "); baking afresh";
        diags.add(std::move(d));
      }
    }

  if (from_cache && sharded) {
    // The whole bake's outputs are cached: nothing is left for a shard to do.
    report.ok = true;
    report.ms = ms_since(t0);
    return report;
  }

  if (!from_cache) {
    const size_t first_new_diagnostic = diags.all().size();
    // Roots: every (wanted) export's mesh or texture and every material it names.
    const std::vector<size_t> roots = bake_roots(graph, &wanted);
    std::map<size_t, size_t> root_index;  // node -> index into roots
    for (size_t i = 0; i < roots.size(); ++i) root_index.emplace(roots[i], i);

    EvalOptions eo;
    eo.threads = opts.threads;
    eo.cache = opts.cache;
    eo.cancel = opts.cancel;
    eo.max_memory = memory_budget(graph.limits.max_memory);
    if (opts.on_progress) {
      eo.on_op_start = [&](size_t n, size_t done, size_t total) {
        BakeProgress p;
        p.done = done;
        p.total = total;
        p.op_id = graph.nodes[n].id;
        p.op_name = graph.nodes[n].spec->name;
        opts.on_progress(p);
      };
      eo.on_op_done = [&](const OpRunStats& st, size_t done, size_t total) {
        BakeProgress p{done,  total, graph.nodes[st.node].id, graph.nodes[st.node].spec->name,
                       st.ms, true};
        opts.on_progress(p);
      };
    }
    EvalResult result = evaluate(graph, roots, eo);
    if (stop_requested()) return report;  // result.cancelled follows the same flag
    // The op's pointer, or its parameter's when the report is about one.
    auto pointer_of_op = [&](const GraphNode& n, const std::string& param) {
      return param.empty() ? n.pointer : json_pointer_append(n.pointer + "/params", param);
    };
    // Ops that succeeded keep their notes even when another op failed.
    for (OpRunStats& st : result.stats) {
      const GraphNode& n = graph.nodes[st.node];
      for (const OpLogLine& line : st.log)
        diags.warning(*project.docs[n.doc], pointer_of_op(n, line.param), n.id,
                      fmt::format("{}: {}", n.spec->name, line.message));
      report.ops.push_back({n.id, n.spec->name, n.hash.hex(), st.ms, st.output_bytes, st.live_bytes,
                            std::move(st.log), st.cached});
    }
    report.peak_bytes = result.peak_bytes;
    if (opts.store)
      for (const OpRunStats& st : result.stats)
        if (!st.cached) {
          const std::string text = op_manifest(graph, st.node).dump();
          opts.store->put(
              "manifest", op_manifest_key(path, graph.nodes[st.node].id),
              std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()));
        }
    for (const EvalError& e : result.errors) {
      const GraphNode& n = graph.nodes[e.node];
      diags.error(*project.docs[n.doc], pointer_of_op(n, e.param), n.id,
                  fmt::format("{} failed: {}", n.spec->name, e.message));
    }
    if (!result.errors.empty()) return report;

    auto value_of = [&](size_t node) -> const Value& { return result.roots[root_index.at(node)]; };

    tbb::task_arena arena(report.threads);

    std::vector<const Material*> preview_materials;
    for (size_t i = 0; i < graph.exports.size(); ++i)
      if (const ResolvedExport& x = graph.exports[i]; wanted[i] && !x.decl.mesh.empty())
        for (size_t m : x.materials)
          preview_materials.push_back(std::get<std::shared_ptr<Material>>(value_of(m)).get());
    PreviewImages images;
    arena.execute([&] { images = encode_preview_images(preview_materials, opts.store); });

    // Export processing is independent per export; each writes only its own
    // slot, so the outputs do not depend on the thread count.
    std::vector<ExportOutput> outputs(graph.exports.size());
    std::vector<std::string> errors(graph.exports.size());
    arena.execute([&] {
      tbb::parallel_for(size_t(0), graph.exports.size(), [&](size_t i) {
        if (!wanted[i]) return;
        const ResolvedExport& x = graph.exports[i];
        ExportOutput& out = outputs[i];
        try {
          if (!x.decl.mesh.empty()) {
            out.is_mesh = true;
            const Mesh& mesh = *std::get<std::shared_ptr<Mesh>>(value_of(x.node));
            out.mesh.name = x.decl.name;
            const ExportOptions& options = export_options[i];
            out.mesh.program = x.decl.program;
            out.mesh.compression = options.compression;
            for (size_t m : x.materials)
              out.mesh.materials.push_back(std::get<std::shared_ptr<Material>>(value_of(m)).get());
            const GraphNode& node = graph.nodes[x.node];
            out.preview = {x.decl.name,
                           x.decl.program,
                           node.id,
                           node.hash.hex(),
                           &out.mesh.geobuffers,
                           out.mesh.materials,
                           !mesh.corner_tangent.empty()};
            // An export whose mesh, materials and declaration did not change
            // takes its GeoBuffers and previews from the cache.
            const Hash128 key = opts.store ? export_entry_key(graph, i, opts) : Hash128{};
            std::optional<ExportEntry> entry;
            if (opts.store)
              if (std::optional<std::vector<uint8_t>> bytes = opts.store->get("export", key)) {
                std::string why;
                entry = decode_export_entry(*bytes, why);
              }
            if (entry) {
              out.mesh.geobuffers = std::move(entry->geobuffers);
              out.files = std::move(entry->files);
              out.bounds = entry->bounds;
            } else {
              out.mesh.geobuffers = build_program(mesh, options.program);
              PreviewBuilder preview(x.decl.name, images);
              preview.add(out.preview);
              out.bounds = bounds_of(preview);
              out.files = preview_files(preview.document(), x.decl.name, opts);
              if (opts.store)
                opts.store->put("export", key,
                                encode_export_entry({out.mesh.geobuffers, out.files, out.bounds}));
            }
          } else {
            const Texture& tex = *std::get<std::shared_ptr<Texture>>(value_of(x.node));
            out.texture = {x.decl.name, &tex, graph.nodes[x.node].hash};
            out.files.push_back(
                {x.decl.name + ".png", texture_png(opts.store, graph.nodes[x.node].hash, tex)});
          }
        } catch (const std::exception& e) {
          errors[i] = e.what();
        }
      });
    });

    for (size_t i = 0; i < graph.exports.size(); ++i) {
      if (!wanted[i]) continue;
      const ResolvedExport& x = graph.exports[i];
      const JsonDocument& doc = *project.docs[x.decl.doc];
      if (!errors[i].empty()) {
        diags.error(doc, x.decl.pointer, "",
                    fmt::format("export '{}': {}", x.decl.name, errors[i]));
        continue;
      }
      if (outputs[i].is_mesh) {
        uint32_t slots = 0;
        for (const GeoBuffer& gb : outputs[i].mesh.geobuffers)
          slots = std::max(slots, gb.material + 1);
        warn_of_textures_without_uvs(x, doc, *std::get<std::shared_ptr<Mesh>>(value_of(x.node)),
                                     export_options[i], outputs[i].mesh.materials, slots, diags);
        // Shadow volumes are not shaded: no material is needed.
        if (slots > x.materials.size() && find_program_kind(x.decl.program)->shaded)
          diags.warning(
              doc, x.decl.pointer, "",
              fmt::format("export '{}': the mesh uses {} material slot{} but the export names "
                          "{} material{}; the others get the default material",
                          x.decl.name, slots, slots == 1 ? "" : "s", x.materials.size(),
                          x.materials.size() == 1 ? "" : "s"));
      }
    }
    if (diags.has_errors()) return report;

    std::vector<PackMeshExport> meshes;
    std::vector<PackTextureExport> textures;
    // Every mesh export a game's colour pass draws, in export order.
    std::vector<PreviewSource> scene_sources;
    meshes.reserve(outputs.size());  // scene_sources point into it
    for (size_t i = 0; i < outputs.size(); ++i) {
      if (!wanted[i]) continue;
      ExportOutput& out = outputs[i];
      for (GltfFile& f : out.files) files.push_back({opts.out_dir / f.name, std::move(f.bytes), i});
      if (out.is_mesh) {
        meshes.push_back(std::move(out.mesh));
        if (find_program_kind(graph.exports[i].decl.program)->in_scene) {
          scene_sources.push_back(std::move(out.preview));
          scene_sources.back().geobuffers = &meshes.back().geobuffers;
        }
      } else {
        textures.push_back(out.texture);
      }
    }

    if (sharded) {
      // Encoding the share's pack chunks leaves them in the cache for the
      // whole bake; the pack itself is that bake's to write.
      if (opts.store) {
        StoredChunkEncodings encodings(*opts.store);
        arena.execute([&] {
          build_pack(assemble_pack(project.name, meshes, textures), &encodings, nullptr,
                     pack_level);
        });
      }
      for (size_t i = 0; i < graph.exports.size(); ++i)
        if (wanted[i])
          report.exports.push_back({graph.exports[i].decl.name, {}, outputs[i].bounds});
      report.ok = true;
      report.ms = ms_since(t0);
      return report;
    }

    if (stop_requested()) return report;
    // The scene and the pack are independent; each is built by one task.
    PreviewBuilder scene(project.name, images);
    std::vector<GltfFile> scene_files;
    std::vector<uint8_t> pack;
    std::string scene_error;
    std::exception_ptr pack_error;
    arena.execute([&] {
      tbb::parallel_invoke(
          [&] {
            try {
              for (const PreviewSource& source : scene_sources) scene.add(source);
              if (!scene_sources.empty())
                scene_files = preview_files(scene.document(), project.name + ".scene", opts);
            } catch (const std::exception& e) {
              scene_error = e.what();
            }
          },
          [&] {
            try {
              std::optional<StoredChunkEncodings> encodings;
              if (opts.store) encodings.emplace(*opts.store);
              pack = build_pack(assemble_pack(project.name, meshes, textures),
                                encodings ? &*encodings : nullptr, &report.pack_build, pack_level);
            } catch (...) {
              pack_error = std::current_exception();
            }
          });
    });
    if (pack_error) std::rethrow_exception(pack_error);
    if (!scene_error.empty()) {
      diags.error(*project.docs[0], "/name", "",
                  fmt::format("scene {}.scene.glb: {}", project.name, scene_error));
      return report;
    }
    for (GltfFile& f : scene_files)
      files.push_back({opts.out_dir / f.name, std::move(f.bytes), kSceneFile});
    files.push_back({opts.out_dir / (project.name + ".kpack"), std::move(pack), kPackFile});

    // An export's preview files, the scene's and the pack must not share a
    // name: one would silently replace the other.
    const JsonDocument& root_doc = *project.docs[0];
    auto pointer_of = [&](size_t owner) {
      return owner < graph.exports.size() ? graph.exports[owner].decl.pointer
                                          : std::string("/name");
    };
    std::map<fs::path, size_t> owner_of;
    auto owner_name = [&](size_t owner) {
      return owner < graph.exports.size() ? "export '" + graph.exports[owner].decl.name + "'"
                                          : std::string("the project's pack or scene");
    };
    for (const OutputFile& f : files) {
      auto [it, inserted] = owner_of.emplace(f.path.filename(), f.export_index);
      if (inserted) continue;
      // Blame an export, which can be renamed, rather than the pack or scene.
      const bool blame_this = f.export_index < graph.exports.size();
      const size_t blamed = blame_this ? f.export_index : it->second;
      const size_t other = blame_this ? it->second : f.export_index;
      diags.error(root_doc, pointer_of(blamed), "",
                  fmt::format("{} would be written twice in one bake (also by {}); rename one",
                              f.path.filename().string(), owner_name(other)));
    }
    if (diags.has_errors()) return report;

    for (size_t i = 0; i < graph.exports.size(); ++i) export_bounds[i] = outputs[i].bounds;
    scene_bounds = bounds_of(scene);
    if (stop_requested()) return report;
    if (opts.store) {
      OutputBundle bundle;
      for (const OutputFile& f : files)
        bundle.files.push_back({f.path.filename().string(), uint64_t(f.export_index), f.bytes});
      bundle.export_bounds = export_bounds;
      bundle.scene_bounds = scene_bounds;
      for (const Diagnostic& d : std::span(diags.all()).subspan(first_new_diagnostic)) {
        if (d.severity != Severity::Warning) continue;
        for (size_t doc = 0; doc < project.docs.size(); ++doc)
          if (project.docs[doc]->file == d.file) {
            bundle.warnings.push_back({doc, d.pointer, d.op_id, d.message});
            break;
          }
      }
      for (size_t r : roots)
        for (const OpReport& o : report.ops)
          if (o.id == graph.nodes[r].id) bundle.ops.push_back(o);
      opts.store->put("output", bundle_key, encode_output_bundle(bundle));
    }
  }  // !from_cache

  auto pointer_of = [&](size_t owner) {
    return owner < graph.exports.size() ? graph.exports[owner].decl.pointer : std::string("/name");
  };
  const JsonDocument& root_doc = *project.docs[0];
  // Two projects of one run writing the same file would silently lose one.
  for (const OutputFile& f : files) {
    fs::path key = fs::absolute(f.path).lexically_normal();
    if (opts.claimed_paths && opts.claimed_paths->count(key)) {
      diags.error(
          root_doc, pointer_of(f.export_index), "",
          fmt::format("{} is already written by another project of this run", f.path.string()));
    }
  }
  if (diags.has_errors()) return report;

  report.exports.resize(graph.exports.size());
  for (size_t i = 0; i < graph.exports.size(); ++i) {
    report.exports[i].name = graph.exports[i].decl.name;
    report.exports[i].bounds = export_bounds[i];
  }
  report.scene_bounds = scene_bounds;
  // Every changed file is written to a temporary first, and the renames,
  // which are quick, come only when all are: a stop requested until then
  // leaves every output as it was (the destructor removes the temporaries).
  StagedFiles staged;
  std::vector<char> written(files.size());
  for (size_t i = 0; i < files.size(); ++i) {
    try {
      // An output that already holds these bytes keeps its modification
      // time, so tools downstream of a bake see nothing changed.
      written[i] = staged.stage_if_changed(files[i].path, files[i].bytes);
    } catch (const std::exception& e) {
      diags.file_error(files[i].path.string(), e.what());
      return report;
    }
  }
  if (stop_requested()) return report;
  try {
    staged.commit();
  } catch (const std::exception& e) {
    diags.file_error(opts.out_dir.string(), e.what());
    return report;
  }
  std::vector<fs::path> paths;
  for (const OutputFile& f : files) paths.push_back(f.path);
  remove_stale_temporaries(paths, kStaleOutputTemporaryAge);
  for (size_t i = 0; i < files.size(); ++i) {
    const OutputFile& f = files[i];
    if (opts.claimed_paths) opts.claimed_paths->insert(fs::absolute(f.path).lexically_normal());
    FileReport fr{f.path, f.bytes.size(), written[i] != 0};
    if (f.export_index == kPackFile)
      report.pack = fr;
    else if (f.export_index == kSceneFile)
      report.scene.push_back(fr);
    else
      report.exports[f.export_index].files.push_back(fr);
  }
  report.ok = true;
  report.ms = ms_since(t0);
  return report;
}

namespace {

nlohmann::json file_json(const FileReport& f) {
  return {{"path", f.path.string()}, {"bytes", f.bytes}, {"written", f.written}};
}

nlohmann::json bounds_json(const PreviewBounds& b) {
  return {{"min", {b.min.x, b.min.y, b.min.z}}, {"max", {b.max.x, b.max.y, b.max.z}}};
}

}  // namespace

nlohmann::json report_json(const std::vector<BakeReport>& reports, double total_ms) {
  using nlohmann::json;
  json projects = json::array();
  json all_ops = json::array();
  json all_exports = json::array();
  size_t peak = 0;
  for (const BakeReport& r : reports) {
    json ops = json::array();
    for (const OpReport& o : r.ops) {
      json j{{"id", o.id},
             {"op", o.op},
             {"hash", o.hash},
             {"ms", o.ms},
             {"output_bytes", o.output_bytes},
             {"peak_bytes", o.peak_bytes},
             {"cached", o.cached},
             {"log", json::array()},
             {"project", r.project}};
      for (const OpLogLine& line : o.log) {
        json l{{"message", line.message}};
        if (!line.param.empty()) l["param"] = line.param;
        j["log"].push_back(l);
      }
      ops.push_back(j);
      all_ops.push_back(j);
    }
    json exports = json::array();
    for (const ExportReport& e : r.exports) {
      json files = json::array();
      for (const FileReport& f : e.files) files.push_back(file_json(f));
      json j{{"name", e.name}, {"files", files}, {"project", r.project}};
      if (e.bounds.valid) j["bounds"] = bounds_json(e.bounds);
      exports.push_back(j);
      all_exports.push_back(j);
    }
    peak = std::max(peak, r.peak_bytes);
    json pj{{"name", r.project}, {"file", r.file.string()},    {"ok", r.ok},
            {"ms", r.ms},        {"peak_bytes", r.peak_bytes}, {"threads", r.threads},
            {"ops", ops},        {"exports", exports}};
    pj["interrupted"] = r.cancelled;
    if (r.ok) {
      pj["pack"] = file_json(r.pack);
      pj["pack"]["chunks_encoded"] = r.pack_build.chunks_encoded;
      pj["pack"]["chunks_cached"] = r.pack_build.chunks_cached;
      pj["pack"]["encode_ms"] = r.pack_build.encode_ms;
      pj["pack"]["level"] = pack_level_name(r.pack_build.level);
    }
    if (r.ok && !r.scene.empty()) {
      json files = json::array();
      for (const FileReport& f : r.scene) files.push_back(file_json(f));
      pj["scene"] = {{"path", r.scene.front().path.string()}, {"files", files}};
      if (r.scene_bounds.valid) pj["scene"]["bounds"] = bounds_json(r.scene_bounds);
    }
    projects.push_back(pj);
  }
  return {{"kiln_report", 1},   {"ops", all_ops}, {"exports", all_exports},
          {"peak_bytes", peak}, {"ms", total_ms}, {"projects", projects}};
}

}  // namespace kiln
