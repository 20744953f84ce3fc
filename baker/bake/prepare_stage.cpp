// The prepare stage: the project read and checked, and a cached bake of the
// same inputs replayed.
#include "baker/bake/bake_run.h"
#include "baker/bake/output_bundle.h"
#include "baker/cache/cache_store.h"
#include "baker/ops/registry.h"

namespace kiln {

bool load_and_check(BakeRun& run) {
  const double begin = run.now_ms();
  run.project = load_project(run.path, run.diags, run.opts.load);
  run.report.project = run.project.name;
  if (run.diags.has_errors()) return false;
  run.graph = build_graph(run.project, Registry::global(), run.diags);
  if (run.diags.has_errors()) return false;
  // Export settings are checked before anything runs.
  const std::vector<ResolvedExport>& exports = run.graph.exports;
  run.export_options.resize(exports.size());
  for (size_t i = 0; i < exports.size(); ++i) {
    const ExportDecl& x = exports[i].decl;
    if (!x.mesh.empty())
      read_export_options(x, *run.project.docs[x.doc], run.diags, run.export_options[i]);
  }
  if (run.diags.has_errors()) return false;
  // A shard bakes some exports; a whole bake all of them.
  run.sharded = run.opts.shard_exports.has_value();
  run.wanted.assign(exports.size(), !run.sharded);
  if (run.sharded)
    for (size_t i : *run.opts.shard_exports) run.wanted.at(i) = true;
  run.pack_level =
      run.opts.pack_level.value_or(run.project.pack_level.value_or(PackLevel::Default));
  // Reported even when the outputs come from the cache.
  run.report.pack_build.level = run.pack_level;
  run.outputs.resize(exports.size());
  run.export_bounds.resize(exports.size());
  run.first_new_diagnostic = run.diags.all().size();
  run.time_stage("prepare", begin, run.now_ms());
  return true;
}

namespace {

// A cached bundle that does not decode is a warning on its entry, then a bake.
void warn_of_unreadable_bundle(BakeRun& run, const Hash128& key, const std::string& why) {
  Diagnostic d;
  d.severity = Severity::Warning;
  d.file = run.opts.store->entry_path("output", key).string();
  d.message = "cache entry is not outputs this kiln reads (" + why + "); baking afresh";
  run.diags.add(std::move(d));
}

}  // namespace

bool replay_cached_outputs(BakeRun& run) {
  if (!run.opts.store) return false;
  const double begin = run.now_ms();
  const Hash128 key = output_bundle_key(run.graph, run.project.name, run.opts, run.pack_level);
  std::optional<std::vector<uint8_t>> bytes = run.opts.store->get("output", key);
  if (!bytes) return false;
  std::string why;
  std::optional<OutputBundle> bundle = decode_output_bundle(*bytes, why);
  if (!bundle || bundle->export_bounds.size() != run.graph.exports.size()) {
    warn_of_unreadable_bundle(run, key, bundle ? "another number of exports" : why);
    return false;
  }
  for (BundleFile& f : bundle->files)
    run.files.push_back({run.opts.out_dir / f.name, std::move(f.bytes), size_t(f.owner)});
  run.export_bounds = std::move(bundle->export_bounds);
  run.scene_bounds = bundle->scene_bounds;
  run.report.ops = std::move(bundle->ops);
  for (const BundleWarning& w : bundle->warnings)
    if (w.doc < run.project.docs.size())
      run.diags.warning(*run.project.docs[w.doc], w.pointer, w.op_id, w.message);
  run.time_stage("prepare", begin, run.now_ms());
  return true;
}

// Keeps what encode_outputs made as one cache entry, for replay_cached_outputs.
void store_output_bundle(BakeRun& run) {
  OutputBundle bundle;
  for (const OutputFile& f : run.files)
    bundle.files.push_back({f.path.filename().string(), uint64_t(f.owner), f.bytes});
  bundle.export_bounds = run.export_bounds;
  bundle.scene_bounds = run.scene_bounds;
  const Project& project = run.project;
  for (const Diagnostic& d : std::span(run.diags.all()).subspan(run.first_new_diagnostic)) {
    if (d.severity != Severity::Warning) continue;
    for (size_t doc = 0; doc < project.docs.size(); ++doc)
      if (project.docs[doc]->file == d.file) {
        bundle.warnings.push_back({doc, d.pointer, d.op_id, d.message});
        break;
      }
  }
  for (size_t r : bake_roots(run.graph))
    for (const OpReport& o : run.report.ops)
      if (o.id == run.graph.nodes[r].id) bundle.ops.push_back(o);
  run.opts.store->put("output",
                      output_bundle_key(run.graph, project.name, run.opts, run.pack_level),
                      encode_output_bundle(bundle));
}

}  // namespace kiln
