// `kiln serve`: a bake queue over HTTP for build farms, editors and CI jobs
// (docs/serve.md).
#pragma once

#include "baker/cli/bake_args.h"

#include <string>

#include <CLI/CLI.hpp>

#include "baker/cli/input_options.h"

namespace kiln {

struct ServeArgs {
  std::string listen = "127.0.0.1:8765";
  int workers = 1;
  std::string data;  // empty: $XDG_STATE_HOME/kiln/serve, else ~/.local/state/kiln/serve
  std::string token_file;
  size_t queue = 64;
  std::string max_upload = "64M";
  size_t max_upload_entries = 10000;
  CacheFlags cache;
  int bake_threads = 0;
  double shutdown_timeout = 30;
  InputArgs input;  // only the caps
};

// Adds `serve` to `app`, parsing into `args` (which must outlive the parse).
CLI::App* add_serve_command(CLI::App& app, ServeArgs& args);

// Runs the server until SIGINT or SIGTERM; returns the exit code.
int run_serve(const ServeArgs& args);

}  // namespace kiln
