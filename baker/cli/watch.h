// `kiln watch`: bakes a project, then bakes it again whenever one of the
// files it reads is saved (Linux inotify), through the same result cache as
// `kiln bake` (docs/watch.md).
#pragma once

#include "baker/cli/input_options.h"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "baker/ops/registry.h"
#include "formats/pack/pack_level.h"
#include "formats/project/project_file.h"

namespace kiln {

struct WatchArgs {
  std::string project;
  std::string out_dir = "out";
  int threads = 0;
  std::string report;
  bool gltf = false;
  bool preview_draco = false;
  bool preview_quantize = false;
  std::optional<PackLevel> pack_level;  // --pack-level; empty: the project's
  std::string cache_dir;                // empty: default_cache_dir()
  bool no_cache = false;
  InputArgs input;
};

// The files a bake of `project` reads, absolute, sorted and unique: every
// project file load_project went to (found or not) and every file a File
// parameter of its ops names, resolved as the ops resolve it. Ops whose
// operator is unknown contribute nothing; absent parameters count with
// their default.
std::vector<std::filesystem::path> watched_files(const Project& project, const Registry& registry);

// Adds `watch` to `app`, parsing into `args` (which must outlive the parse).
// Returns the `watch` command.
CLI::App* add_watch_command(CLI::App& app, WatchArgs& args);

// Bakes args.project, then waits for changes to its files and bakes again
// after each, until SIGINT or SIGTERM. A bake that fails prints its errors
// and the watch goes on. Returns 0 after a stop, 1 when inotify cannot be
// used.
int run_watch(const WatchArgs& args);

}  // namespace kiln
