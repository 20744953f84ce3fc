// The bake pipeline: project file -> checked graph -> evaluated exports ->
// GeoBuffers -> pack, glTF previews and PNGs, all written atomically.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "baker/graph/evaluator.h"
#include "baker/graph/graph.h"
#include "baker/ops/op_context.h"
#include "formats/gltf/gltf_writer.h"
#include "formats/pack/pack_writer.h"
#include "formats/project/diagnostics.h"

namespace kiln {

class CacheStore;

struct BakeProgress {
  size_t done = 0;
  size_t total = 0;
  std::string op_id;  // the op that just started or finished
  std::string op_name;
  double ms = 0.0;  // its run time (finished events only)
  bool finished = false;
};

struct BakeOptions {
  std::filesystem::path out_dir = "out";
  // The project root, folders opened for reading, and the caps
  // (formats/io/limits.h); the root defaults to the project file's folder.
  LoadOptions load;
  int threads = 0;  // 0: all cores
  // Called for every op start and finish (serialised).
  std::function<void(const BakeProgress&)> on_progress;
  // Output paths already written by earlier projects of the same run; a
  // second project writing one of them is an error instead of an overwrite.
  std::set<std::filesystem::path>* claimed_paths = nullptr;
  // Previews: Draco or quantisation (formats/gltf/gltf_writer.h), and
  // whether `.gltf` files (with `.bin` and PNGs) are written beside the `.glb`.
  GltfWriteOptions preview;
  bool gltf_files = false;
  // How hard the pack is compressed (--pack-level): this when given, else
  // the project file's "pack": {"level"}, else PackLevel::Default.
  std::optional<PackLevel> pack_level;
  // Op results are looked up here first and stored after running; null
  // bakes everything.
  ResultCache* cache = nullptr;
  // Where each op that runs leaves its manifest (baker/cache/op_manifest.h)
  // for `kiln explain`, and where a bake's outputs are kept as one entry
  // (baker/bake/output_bundle.h): a bake whose exports are all unchanged
  // writes them from there without evaluating anything. Null: neither.
  CacheStore* store = nullptr;
  // Once this reads true (a SIGINT, say), the bake stops at its next safe
  // point: no new op starts, nothing is stored or written, and the previous
  // outputs stay as they were; the report says `cancelled`. A flag set once
  // the renames of the outputs have begun lets them finish. Null: never.
  const std::atomic<bool>* cancel = nullptr;
  // A share of a bake (kiln bake --shard): only these exports (indices into
  // the graph's exports, as build_graph orders them) are evaluated and
  // encoded, filling the caches; nothing is written, and the report's
  // exports are these with no files. Empty optional: a whole bake.
  std::optional<std::vector<size_t>> shard_exports;
};

struct OpReport {
  std::string id;
  std::string op;
  std::string hash;
  double ms = 0.0;
  size_t output_bytes = 0;
  size_t peak_bytes = 0;  // result memory live when the op finished
  // What the op logged, in order; each line is also a warning in the diagnostics.
  std::vector<OpLogLine> log;
  bool cached = false;  // loaded from the cache, not run
};

struct FileReport {
  std::filesystem::path path;
  uint64_t bytes = 0;
  bool written = true;  // false: the file already held these bytes and was left alone
};

// Bounds of a preview's positions, as a viewer places them.
struct PreviewBounds {
  bool valid = false;  // false: no geometry
  glm::vec3 min{0.0f};
  glm::vec3 max{0.0f};
};

struct ExportReport {
  std::string name;
  std::vector<FileReport> files;
  PreviewBounds bounds;  // mesh exports
};

// When a stage of a bake ran: milliseconds since the bake began. Stages may
// overlap (exports are built while other ops still run).
struct StageSpan {
  double begin = 0.0;
  double end = 0.0;
  double ms() const { return end - begin; }
};

struct BakeReport {
  std::string project;  // project name
  std::filesystem::path file;
  bool ok = false;
  // BakeOptions::cancel stopped the bake: no output was written, no output
  // entry stored (op results finished before stay cached), and no diagnostic
  // added for it.
  bool cancelled = false;
  std::vector<OpReport> ops;  // ops that ran, in dependency order
  std::vector<ExportReport> exports;
  FileReport pack;
  // How its chunks were encoded (but the level, all zero when the outputs
  // came from the cache).
  PackBuildStats pack_build;
  std::vector<FileReport>
      scene;  // <project>.scene.glb (and .gltf files); empty without mesh exports
  PreviewBounds scene_bounds;
  size_t peak_bytes = 0;
  int threads = 0;  // the threads the bake ran on (BakeOptions::threads, else the cores)
  double ms = 0.0;
  // The stages that ran, by name: "prepare" (load, check, cache replay),
  // "evaluate" (first op start to last op end), "exports" (programs,
  // GeoBuffers, previews, PNGs: first export begun to last done), "encode"
  // (pack and scene) and "write" (staging and renames).
  std::map<std::string, StageSpan> stages;
  size_t preview_meshes_encoded = 0;  // each mesh export's preview mesh, at most once a bake
};

// The nodes a bake of `graph` evaluates: every export's mesh or texture and
// every material it names, each once, in export order; with `wanted` only
// those of the exports it marks.
std::vector<size_t> bake_roots(const Graph& graph, const std::vector<bool>* wanted = nullptr);

// Reads and checks a project without running anything. Returns whether it
// had no errors; `graph` is filled when it did not.
bool check_project(const std::filesystem::path& project, const LoadOptions& load,
                   Diagnostics& diags, Graph* graph = nullptr);

// Bakes one project into opts.out_dir: `<name>.kpack`, one `<export>.glb` per
// mesh export, `<name>.scene.glb` with every mesh export when there is one,
// and one `<export>.png` per texture export (with opts.gltf_files also
// `.gltf`, `.bin` and PNG files per preview). Nothing is written unless the
// whole bake succeeds, and two outputs of one name are an error. Changed
// files are all written to temporaries first and then renamed into place, so
// a bake cancelled before the renames leaves every output as it was.
BakeReport bake_project(const std::filesystem::path& project, const BakeOptions& opts,
                        Diagnostics& diags);

// The `--report` document for a run of one or more projects.
nlohmann::json report_json(const std::vector<BakeReport>& reports, double total_ms);

}  // namespace kiln
