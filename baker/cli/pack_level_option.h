// --pack-level, shared by the commands that bake (docs/baking.md,
// "Compression levels").
#pragma once

#include <optional>

#include <CLI/CLI.hpp>

#include "formats/pack/pack_level.h"

namespace kiln {

// Adds --pack-level fast|default|max to `cmd`; `level` (which must outlive
// the parse) is set when the option is given and left empty otherwise, so
// the project's own level applies. Any other value is a usage error.
CLI::Option* add_pack_level_option(CLI::App* cmd, std::optional<PackLevel>& level);

}  // namespace kiln
