// The encode stage: the pack and the scene preview, then the list of every
// file the bake writes, checked for names written twice.
#include <exception>
#include <map>

#include <fmt/format.h>
#include <tbb/parallel_invoke.h>
#include <tbb/task_arena.h>

#include "baker/bake/bake_run.h"
#include "baker/bake/export_stage.h"
#include "baker/cache/chunk_store.h"
#include "packer/program_kinds.h"

namespace kiln {

namespace {

// The built exports in export order, as the pack and the scene take them.
struct PackInputs {
  std::vector<PackMeshExport> meshes;
  std::vector<PackTextureExport> textures;
  std::vector<PreviewSource> scene;  // every mesh export a game's colour pass draws
  std::vector<const PreviewMesh*> scene_meshes;
};

// Moves the exports' GeoBuffers into `in` and their files into run.files.
PackInputs gather_outputs(BakeRun& run) {
  PackInputs in;
  in.meshes.reserve(run.outputs.size());  // scene sources point into it
  for (size_t i = 0; i < run.outputs.size(); ++i) {
    if (!run.wanted[i]) continue;
    ExportOutput& out = run.outputs[i];
    for (GltfFile& f : out.files)
      run.files.push_back({run.opts.out_dir / f.name, std::move(f.bytes), i});
    run.export_bounds[i] = out.bounds;
    if (!out.is_mesh) {
      in.textures.push_back(out.texture);
      continue;
    }
    in.meshes.push_back(std::move(out.mesh));
    const ProgramKind* kind = find_program_kind(run.graph.exports[i].decl.program);
    if (kind && kind->in_scene) {
      in.scene.push_back(out.preview);
      in.scene.back().geobuffers = &in.meshes.back().geobuffers;
      in.scene_meshes.push_back(&out.preview_mesh);
    }
  }
  return in;
}

// The scene: the exports' encoded preview meshes placed as they are.
std::vector<GltfFile> build_scene(BakeRun& run, const PackInputs& in) {
  if (in.scene.empty()) return {};
  std::vector<const Material*> materials;
  for (const PreviewSource& s : in.scene)
    materials.insert(materials.end(), s.materials.begin(), s.materials.end());
  const PreviewImages images = preview_images(run.pngs, materials);
  PreviewBuilder scene(run.project.name, images);
  for (size_t k = 0; k < in.scene.size(); ++k) scene.add(in.scene[k], *in.scene_meshes[k]);
  run.scene_bounds.valid = scene.bounds_min().x <= scene.bounds_max().x;
  if (run.scene_bounds.valid) {
    run.scene_bounds.min = scene.bounds_min();
    run.scene_bounds.max = scene.bounds_max();
  }
  return preview_files(scene.document(), run.project.name + ".scene", run.opts);
}

// An export's preview files, the scene's and the pack must not share a name:
// one would silently replace the other.
bool check_file_names(BakeRun& run) {
  const std::vector<ResolvedExport>& exports = run.graph.exports;
  auto owner_name = [&](size_t owner) {
    return owner < exports.size() ? "export '" + exports[owner].decl.name + "'"
                                  : std::string("the project's pack or scene");
  };
  std::map<std::filesystem::path, size_t> owner_of;
  for (const OutputFile& f : run.files) {
    auto [it, inserted] = owner_of.emplace(f.path.filename(), f.owner);
    if (inserted) continue;
    // Blame an export, which can be renamed, rather than the pack or scene.
    const bool blame_this = f.owner < exports.size();
    const size_t blamed = blame_this ? f.owner : it->second;
    const size_t other = blame_this ? it->second : f.owner;
    run.diags.error(*run.project.docs[0], run.pointer_of(blamed), "",
                    fmt::format("{} would be written twice in one bake (also by {}); rename one",
                                f.path.filename().string(), owner_name(other)));
  }
  return !run.diags.has_errors();
}

// The pack, its chunks mostly encoded already as the exports were built. The
// report counts those as encoded by this bake, not as found in a cache.
std::vector<uint8_t> build_pack_from_early_encodings(BakeRun& run, const PackInputs& in) {
  const size_t early_before = run.chunk_encodings.own_hits();
  run.texture_chunks.hand_over();  // the last assembly: nothing asks for them after it
  PackBuildStats& stats = run.report.pack_build;
  std::vector<uint8_t> pack =
      build_pack(assemble_pack(run.project.name, in.meshes, in.textures, &run.texture_chunks),
                 &run.chunk_encodings, &stats, run.pack_level);
  const size_t early = run.chunk_encodings.own_hits() - early_before;
  stats.chunks_encoded += early;
  stats.chunks_cached -= early;
  stats.encode_ms += run.early_encode_ms;
  return pack;
}

// A shard's pack chunks go to the cache for the whole bake to take.
bool encode_shard(BakeRun& run, const PackInputs& in) {
  if (run.opts.store) {
    tbb::task_arena arena(run.report.threads);
    arena.execute([&] {
      build_pack(assemble_pack(run.project.name, in.meshes, in.textures, &run.texture_chunks),
                 &run.chunk_encodings, nullptr, run.pack_level);
    });
  }
  for (size_t i = 0; i < run.graph.exports.size(); ++i)
    if (run.wanted[i])
      run.report.exports.push_back({run.graph.exports[i].decl.name, {}, run.outputs[i].bounds});
  return true;
}

}  // namespace

bool encode_outputs(BakeRun& run) {
  const double begin = run.now_ms();
  PackInputs in = gather_outputs(run);
  if (run.sharded) {
    encode_shard(run, in);
    run.time_stage("encode", begin, run.now_ms());
    return true;
  }
  if (run.stop_requested()) return false;
  // The scene and the pack are independent; each is built by one task.
  std::vector<GltfFile> scene_files;
  std::vector<uint8_t> pack;
  std::string scene_error;
  std::exception_ptr pack_error;
  tbb::task_arena arena(run.report.threads);
  arena.execute([&] {
    tbb::parallel_invoke(
        [&] {
          try {
            scene_files = build_scene(run, in);
          } catch (const std::exception& e) {
            scene_error = e.what();
          }
        },
        [&] {
          try {
            pack = build_pack_from_early_encodings(run, in);
          } catch (...) {
            pack_error = std::current_exception();
          }
        });
  });
  if (pack_error) std::rethrow_exception(pack_error);
  if (!scene_error.empty()) {
    run.diags.error(*run.project.docs[0], "/name", "",
                    fmt::format("scene {}.scene.glb: {}", run.project.name, scene_error));
    return false;
  }
  for (GltfFile& f : scene_files)
    run.files.push_back({run.opts.out_dir / f.name, std::move(f.bytes), kSceneFile});
  run.files.push_back(
      {run.opts.out_dir / (run.project.name + ".kpack"), std::move(pack), kPackFile});
  if (!check_file_names(run)) return false;
  run.time_stage("encode", begin, run.now_ms());
  if (run.stop_requested()) return false;
  if (run.opts.store) store_output_bundle(run);
  return true;
}

}  // namespace kiln
