// The `kiln` command: bake, watch, check, ops, schema, inspect, view, cache, explain, serve.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "baker/bake/bake.h"
#include "baker/bake/shard.h"
#include "baker/cache/local_cache.h"
#include "baker/cache/remote_cache.h"
#include "baker/cache/result_store.h"
#include "baker/cli/cache_command.h"
#include "baker/cli/explain.h"
#include "baker/cli/input_options.h"
#include "baker/cli/inspect.h"
#include "baker/cli/pack_level_option.h"
#include "baker/cli/progress.h"
#include "baker/cli/serve.h"
#include "baker/cli/stop_signals.h"
#include "baker/cli/view.h"
#include "baker/cli/watch.h"
#include "baker/graph/project_schema.h"
#include "baker/ops/registry.h"
#include "formats/io/atomic_file.h"

#ifndef KILN_VERSION
#define KILN_VERSION "0.0.0"
#endif

namespace {

using namespace kiln;

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

void print_diagnostics(const Diagnostics& d) {
  for (const Diagnostic& x : d.all()) fmt::print(stderr, "{}\n", x.format());
}

int run_check(const std::vector<std::string>& projects, const InputArgs& input) {
  bool ok = true;
  const LoadOptions load = load_options(input);
  for (const std::string& p : projects) {
    Diagnostics d;
    bool good = check_project(p, load, d);
    d.sort();
    print_diagnostics(d);
    fmt::print(stderr, "{}: {} ({} error{}, {} warning{})\n", p, good ? "ok" : "failed",
               d.error_count(), d.error_count() == 1 ? "" : "s", d.warning_count(),
               d.warning_count() == 1 ? "" : "s");
    ok = ok && good;
  }
  return ok ? kExitOk : kExitFailed;
}

struct BakeArgs {
  std::vector<std::string> projects;
  std::string out_dir = "out";
  int threads = 0;
  std::string report;
  bool quiet = false;
  bool verbose = false;
  bool gltf = false;
  bool preview_draco = false;
  bool preview_quantize = false;
  std::optional<PackLevel> pack_level;  // --pack-level; empty: the project's
  std::string cache_dir;                // empty: default_cache_dir()
  bool no_cache = false;
  std::string shard;                     // "K/N", or empty
  std::vector<std::string> shard_costs;  // earlier --report files
  std::string remote_cache;              // empty: none
  bool remote_cache_readonly = false;
  InputArgs input;
};

const char* signal_name(int sig) {
  return sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "a signal";
}

int run_bake(const BakeArgs& a) {
  auto t0 = std::chrono::steady_clock::now();
  // A SIGINT or SIGTERM stops the bake at its next safe point with the
  // outputs as they were; a second one ends kiln at once.
  StopSignals stop;
  Verbosity v = a.quiet ? Verbosity::Quiet : a.verbose ? Verbosity::Verbose : Verbosity::Normal;
  ProgressPrinter progress(v, isatty(STDERR_FILENO) != 0);
  std::set<std::filesystem::path> claimed;
  std::vector<BakeReport> reports;
  bool ok = true;
  std::optional<ShardSpec> shard;
  std::vector<std::vector<size_t>> shard_plan;
  if (!a.shard.empty()) {
    shard = parse_shard(a.shard);
    if (!shard) {
      fmt::print(stderr, "kiln: error: --shard {}: expected K/N with 1 <= K <= N <= {}\n", a.shard,
                 kMaxShards);
      return kExitUsage;
    }
    OpCosts costs;
    try {
      for (const std::string& f : a.shard_costs) read_op_costs(f, costs);
    } catch (const std::exception& e) {
      fmt::print(stderr, "kiln: error: --shard-costs {}\n", e.what());
      return kExitFailed;
    }
    shard_plan =
        plan_shard({a.projects.begin(), a.projects.end()}, load_options(a.input), *shard, costs);
  }
  // One cache for every project of the run; its warnings (damaged entries,
  // an unwritable directory) never fail the bake.
  std::unique_ptr<LocalCache> cache;
  std::unique_ptr<RemoteCache> remote;
  std::unique_ptr<TieredCache> tiered;
  CacheStore* store = nullptr;
  std::unique_ptr<StoredResults> results;
  if (!a.no_cache) {
    auto warn = [](const std::string& m) { fmt::print(stderr, "kiln: warning: {}\n", m); };
    cache = std::make_unique<LocalCache>(
        a.cache_dir.empty() ? default_cache_dir() : std::filesystem::path(a.cache_dir),
        kDefaultCacheMaxBytes, warn);
    store = cache.get();
    if (!a.remote_cache.empty()) {
      std::string why;
      std::optional<RemoteUrl> url = parse_remote_url(a.remote_cache, why);
      if (!url) {  // the option's check already rejected it
        fmt::print(stderr, "kiln: error: --remote-cache {}: {}\n", a.remote_cache, why);
        return kExitUsage;
      }
      RemoteOptions ro;
      ro.read_only = a.remote_cache_readonly;
      remote = std::make_unique<RemoteCache>(*url, ro, warn);
      tiered = std::make_unique<TieredCache>(*cache, *remote);
      store = tiered.get();
    }
    results = std::make_unique<StoredResults>(*store, false, warn);
  }
  for (size_t pi = 0; pi < a.projects.size(); ++pi) {
    const std::string& p = a.projects[pi];
    if (stop.requested()) break;
    BakeOptions o;
    o.load = load_options(a.input);
    if (shard) o.shard_exports = shard_plan[pi];
    o.out_dir = a.out_dir;
    o.threads = a.threads;
    o.claimed_paths = &claimed;
    o.gltf_files = a.gltf;
    o.preview.draco = a.preview_draco;
    o.preview.quantize = a.preview_quantize;
    o.pack_level = a.pack_level;
    o.cache = results.get();
    o.store = store;
    o.on_progress = [&](const BakeProgress& e) { progress.on_event(e); };
    o.cancel = &stop.requested();
    if (v == Verbosity::Verbose) fmt::print(stderr, "kiln: baking {}\n", p);
    Diagnostics d;
    BakeReport r = bake_project(p, o, d);
    progress.clear();
    d.sort();
    print_diagnostics(d);
    size_t files = r.ok ? 1 : 0;
    for (const ExportReport& e : r.exports) files += e.files.size();
    if (r.ok) files += r.scene.size();
    if (r.ok) {
      size_t cached = 0, written = 0;
      for (const OpReport& op : r.ops) cached += op.cached;
      for (const ExportReport& e : r.exports)
        for (const FileReport& f : e.files) written += f.written;
      for (const FileReport& f : r.scene) written += f.written;
      written += r.pack.written;
      const size_t ran = r.ops.size() - cached;
      if (shard && v != Verbosity::Quiet)
        fmt::print(stderr,
                   "kiln: shard {}/{} of {} ({}): {} export{}; {} op{} run, {} cached; nothing "
                   "written (a bake without --shard writes the outputs); {:.0f} ms\n",
                   shard->index, shard->count, r.project, p, r.exports.size(),
                   r.exports.size() == 1 ? "" : "s", ran, ran == 1 ? "" : "s", cached, r.ms);
      else if (v != Verbosity::Quiet)
        fmt::print(stderr,
                   "kiln: baked {} ({}): {} op{} run, {} cached; {} file{} in {}, {} written; "
                   "{:.0f} ms\n",
                   r.project, p, ran, ran == 1 ? "" : "s", cached, files, files == 1 ? "" : "s",
                   a.out_dir, written, r.ms);
    } else if (!r.cancelled) {  // an interruption is said once for the run, below
      fmt::print(stderr, "kiln: {} failed ({} error{}); nothing written\n", p, d.error_count(),
                 d.error_count() == 1 ? "" : "s");
      ok = false;
    }
    reports.push_back(std::move(r));
  }
  if (stop.requested()) {
    const bool all_baked = reports.size() == a.projects.size() && !reports.back().cancelled;
    fmt::print(stderr, "kiln: interrupted by {}; {}\n", signal_name(stop.signal()),
               all_baked ? "every project was baked" : "outputs left as they were");
    // The report lists the projects never started as interrupted too.
    for (size_t i = reports.size(); i < a.projects.size(); ++i) {
      BakeReport r;
      r.file = a.projects[i];
      r.cancelled = true;
      reports.push_back(std::move(r));
    }
  }
  if (!a.report.empty()) {
    double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    try {
      nlohmann::json j = report_json(reports, ms);
      if (shard) j["shard"] = {{"index", shard->index}, {"count", shard->count}};
      write_file_atomic(a.report, j.dump(2) + "\n");
    } catch (const std::exception& e) {
      fmt::print(stderr, "kiln: error: {}\n", e.what());
      return kExitFailed;
    }
  }
  if (stop.requested()) return stop.exit_code();
  return ok ? kExitOk : kExitFailed;
}

int run_ops(bool json, bool markdown) {
  const Registry& reg = Registry::global();
  if (json) {
    std::cout << registry_json(reg).dump(2) << "\n";
  } else if (markdown) {
    std::cout << registry_markdown(reg);
  } else {
    for (const OpSpec* s : reg.all()) {
      std::string ins;
      for (const InputSpec& in : s->inputs) {
        if (!ins.empty()) ins += ", ";
        ins += in.name + (in.variadic ? "..." : "") + (in.optional ? "?" : "");
      }
      fmt::print("{:<18} {:<8} {}\n{:<18} {:<8} inputs: {}\n", s->name, value_type_name(s->output),
                 s->doc, "", "", ins.empty() ? "none" : ins);
    }
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"kiln: bakes op-graph projects into packs and glTF previews"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("kiln ") + KILN_VERSION);

  BakeArgs bake;
  CLI::App* bake_cmd = app.add_subcommand(
      "bake", "Bake projects into DIR: <name>.kpack, <export>.glb, <name>.scene.glb, <export>.png");
  bake_cmd->add_option("projects", bake.projects, "Project files (*.kiln.json)")->required();
  bake_cmd->add_option("-o,--out", bake.out_dir, "Output directory")->capture_default_str();
  bake_cmd->add_option("-j,--jobs", bake.threads, "Worker threads (default: all cores)")
      ->check(CLI::Range(1, 1024));
  bake_cmd->add_option("--report", bake.report,
                       "Write a JSON report of ops, files, times and memory");
  auto* quiet = bake_cmd->add_flag("-q,--quiet", bake.quiet, "Print only errors and warnings");
  bake_cmd->add_flag("-v,--verbose", bake.verbose, "Print one line per op")->excludes(quiet);
  bake_cmd->add_flag("--gltf", bake.gltf,
                     "Also write each preview as .gltf with its .bin and PNG files");
  bake_cmd->add_flag("--preview-draco", bake.preview_draco,
                     "Compress preview triangles with KHR_draco_mesh_compression");
  bake_cmd->add_flag("--preview-quantize", bake.preview_quantize,
                     "Store preview attributes as integers (KHR_mesh_quantization)");
  add_pack_level_option(bake_cmd, bake.pack_level);
  CLI::Option* no_cache_flag = bake_cmd->add_flag(
      "--no-cache", bake.no_cache, "Compute every op; neither read nor fill the result cache");
  bake_cmd
      ->add_option("--shard", bake.shard,
                   "Bake share K of N of the exports into the caches and write nothing "
                   "(docs/ci.md)")
      ->type_name("K/N")
      ->excludes(no_cache_flag);
  bake_cmd
      ->add_option("--shard-costs", bake.shard_costs,
                   "Balance the shares by the op times in these earlier --report files")
      ->type_name("REPORT");
  bake_cmd->add_option("--cache-dir", bake.cache_dir,
                       "Result cache directory (default: $XDG_CACHE_HOME/kiln, else "
                       "~/.cache/kiln); unused with --no-cache");
  auto* remote_cache = bake_cmd
                           ->add_option("--remote-cache", bake.remote_cache,
                                        "Also share op results and outputs through this HTTP cache "
                                        "(bazel-remote, WebDAV): http://HOST[:PORT][/PREFIX]")
                           ->type_name("URL")
                           ->check([](const std::string& text) {
                             std::string why;
                             return parse_remote_url(text, why) ? std::string() : why;
                           })
                           ->excludes(no_cache_flag);
  bake_cmd
      ->add_flag("--remote-cache-readonly", bake.remote_cache_readonly,
                 "Only read from --remote-cache; never upload")
      ->needs(remote_cache);
  add_input_options(bake_cmd, bake.input);

  WatchArgs watch;
  CLI::App* watch_cmd = add_watch_command(app, watch);

  std::vector<std::string> check_projects;
  CLI::App* check_cmd =
      app.add_subcommand("check", "Validate projects without baking; list every error");
  check_cmd->add_option("projects", check_projects, "Project files")->required();
  InputArgs check_input;
  add_input_options(check_cmd, check_input);

  bool ops_json = false, ops_md = false;
  CLI::App* ops_cmd = app.add_subcommand("ops", "Print the operator reference");
  auto* ops_json_flag = ops_cmd->add_flag("--json", ops_json, "As JSON");
  ops_cmd->add_flag("--markdown", ops_md, "As Markdown")->excludes(ops_json_flag);

  CLI::App* schema_cmd = app.add_subcommand("schema", "Print the JSON Schema of project files");

  std::string inspect_path;
  bool inspect_json = false;
  CLI::App* inspect_cmd = app.add_subcommand("inspect", "Summarise a .kpack or .glb file");
  inspect_cmd->add_option("file", inspect_path, "A .kpack or .glb file")->required();
  inspect_cmd->add_flag("--json", inspect_json, "As JSON");

  ViewArgs view;
  CLI::App* view_cmd = app.add_subcommand(
      "view",
      "Serve DIR's .glb/.gltf previews to a browser at http://127.0.0.1:PORT/ (docs/viewing.md)");
  view_cmd->add_option("dir", view.dir, "Folder of previews, e.g. the -o of a bake")->required();
  view_cmd->add_option("--port", view.port, "Port on 127.0.0.1 (0: any free port)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  view_cmd->add_option("--viewer-dir", view.viewer_dir,
                       "Folder of the viewer page, with three installed in node_modules/");

  ExplainArgs explain;
  CLI::App* explain_cmd = app.add_subcommand(
      "explain",
      "Say for each op a bake needs whether it would be loaded from the cache or run, and why");
  explain_cmd->add_option("project", explain.project, "Project file (*.kiln.json)")->required();
  explain_cmd->add_option("--cache-dir", explain.cache_dir,
                          "Result cache directory (default: as kiln bake)");
  explain_cmd->add_flag("--json", explain.json, "As JSON");
  add_input_options(explain_cmd, explain.input);

  CacheArgs cache;
  CLI::App* cache_cmd = add_cache_command(app, cache);

  ServeArgs serve;
  CLI::App* serve_cmd = add_serve_command(app, serve);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitUsage;
  }

  try {
    if (*bake_cmd) return run_bake(bake);
    if (*watch_cmd) return run_watch(watch);
    if (*check_cmd) return run_check(check_projects, check_input);
    if (*ops_cmd) return run_ops(ops_json, ops_md);
    if (*schema_cmd) {
      std::cout << project_schema(Registry::global()).dump(2) << "\n";
      return kExitOk;
    }
    if (*inspect_cmd) return run_inspect(inspect_path, inspect_json);
    if (*view_cmd) return run_view(view);
    if (*cache_cmd) return run_cache(cache);
    if (*explain_cmd) return run_explain(explain);
    if (*serve_cmd) return run_serve(serve);
  } catch (const std::exception& e) {
    fmt::print(stderr, "kiln: error: {}\n", e.what());
    return kExitFailed;
  }
  return kExitUsage;
}
