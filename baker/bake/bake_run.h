// One bake of one project as its stages hand it on (bake_project in
// baker/bake/bake.cpp runs them in order). Internal to baker/bake.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "baker/bake/bake.h"
#include "baker/bake/export_options.h"
#include "baker/bake/png_cache.h"
#include "baker/bake/preview.h"
#include "baker/cache/chunk_store.h"
#include "packer/pack_builder.h"

namespace kiln {

// OutputFile::owner of the pack and the scene; any other owner is an export index.
constexpr size_t kPackFile = SIZE_MAX;
constexpr size_t kSceneFile = SIZE_MAX - 1;

struct OutputFile {
  std::filesystem::path path;
  std::vector<uint8_t> bytes;
  size_t owner = kPackFile;
};

// Everything one export turns into, computed before anything is written.
struct ExportOutput {
  bool is_mesh = false;
  PackMeshExport mesh;
  PackTextureExport texture;
  PreviewSource preview;
  PreviewMesh preview_mesh;  // encoded once, for the export's file and the scene
  PreviewBounds bounds;
  std::vector<GltfFile> files;  // .glb (and .gltf files) or .png, named relative to out_dir
  std::string error;            // why it could not be built; then nothing else is set
};

class BakeRun {
 public:
  BakeRun(const std::filesystem::path& path, const BakeOptions& opts, Diagnostics& diags);

  const std::filesystem::path path;
  const BakeOptions& opts;
  Diagnostics& diags;
  BakeReport report;

  // prepare
  Project project;
  Graph graph;
  std::vector<ExportOptions> export_options;  // per export (mesh exports)
  std::vector<bool> wanted;                   // per export: baked by this run (a shard: some)
  bool sharded = false;
  PackLevel pack_level = PackLevel::Default;  // BakeOptions', else the project's, else default
  size_t first_new_diagnostic = 0;            // the first diagnostic a cached bake replays

  // evaluate and exports
  PngCache pngs;  // every texture's PNG, for exports and previews
  // Pack chunk encodings made as exports are built, in front of the store's.
  std::optional<StoredChunkEncodings> stored_chunks;
  BakeChunkEncodings chunk_encodings;
  TextureChunkMemo texture_chunks;    // texture chunk data, for the early and the final assembly
  double early_encode_ms = 0.0;       // their encoding time, summed (under stages_mutex_)
  std::vector<Value> root_values;     // by node: the values of the roots, kept to the end
  std::vector<ExportOutput> outputs;  // per export
  std::atomic<size_t> preview_meshes_encoded{0};

  // encode, or replayed from the cache
  std::vector<OutputFile> files;
  std::vector<PreviewBounds> export_bounds;  // per export
  PreviewBounds scene_bounds;

  // Milliseconds since the bake began.
  double now_ms() const;
  // Widens stage `name`'s span to [begin, end] (ms since the bake began);
  // safe from several threads.
  void time_stage(const std::string& name, double begin, double end);
  // Whether BakeOptions::cancel asks to stop; sets report.cancelled.
  bool stop_requested();
  // Adds the time of encoding an export's chunks early; safe from several threads.
  void add_early_encode_ms(double ms);
  // The pointer that errors about an output of `owner` point at.
  std::string pointer_of(size_t owner) const;

 private:
  std::chrono::steady_clock::time_point t0_;
  std::mutex stages_mutex_;
};

// The stages, in the order bake_project runs them; each returns false when
// the bake stops there (errors are in diags, or report.cancelled is set).

// prepare: loads and checks the project and its export settings.
bool load_and_check(BakeRun& run);
// prepare: fills run.files from a cached bake of the same inputs; false when
// there is none.
bool replay_cached_outputs(BakeRun& run);
// evaluate and exports: runs the graph and builds each export (programs,
// GeoBuffers, previews, PNGs) as soon as the ops it needs have finished.
bool evaluate_and_build_exports(BakeRun& run);
// encode: the pack and the scene, then every file in run.files; a shard only
// encodes its pack chunks into the cache. Also keeps the outputs in the cache.
bool encode_outputs(BakeRun& run);
// encode: keeps run.files in the cache as one entry, for replay_cached_outputs.
void store_output_bundle(BakeRun& run);
// write: stages every changed file and renames them all into place.
bool write_outputs(BakeRun& run);

}  // namespace kiln
