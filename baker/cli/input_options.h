// The options every command that reads projects shares: the project root,
// folders opened for reading, and the caps of formats/io/limits.h
// (SECURITY.md explains them).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "formats/project/project_file.h"

namespace kiln {

struct InputArgs {
  std::string root;                  // empty: the folder of each top project file
  std::vector<std::string> allowed;  // --allow-path
  Limits limits;
  std::string max_memory;  // as written ("8G"); empty: Limits' default
};

// Adds --root, --allow-path and the --max-... options to `cmd`, parsing
// into `args` (which must outlive the parse).
void add_input_options(CLI::App* cmd, InputArgs& args);

// Adds only the --max-... options (commands whose projects come with their
// own root, such as `kiln serve`'s uploads).
void add_limit_options(CLI::App* cmd, InputArgs& args);

// The LoadOptions the parsed `args` ask for.
LoadOptions load_options(const InputArgs& args);

}  // namespace kiln
