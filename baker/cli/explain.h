// `kiln explain PROJECT`: for each op a bake would need, whether it would be
// loaded from the cache or run, and why it would run.
#pragma once

#include "baker/cli/bake_args.h"
#include "baker/cli/input_options.h"

#include <string>

namespace kiln {

struct ExplainArgs {
  std::string project;
  CacheFlags cache;
  bool json = false;
  InputArgs input;
};

// Prints the explanation to stdout (diagnostics to stderr); returns the exit
// code: 0, or 1 when the project has errors.
int run_explain(const ExplainArgs& args);

}  // namespace kiln
