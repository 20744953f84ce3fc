// A mesh export's preparation settings ("program", "vertex", "compression",
// "sprites" in the project file), checked and turned into packer options.
#pragma once

#include "formats/project/diagnostics.h"
#include "formats/project/project_file.h"
#include "packer/pack_builder.h"
#include "packer/programs.h"

namespace kiln {

struct ExportOptions {
  ProgramOptions program;
  GeoCompression compression = GeoCompression::zstd;
};

// Reads the settings of mesh export `x` (declared in `doc`). Every problem
// is an error in `diags` naming the export and the JSON pointer of the value;
// returns false when there was one.
bool read_export_options(const ExportDecl& x, const JsonDocument& doc, Diagnostics& diags,
                         ExportOptions& out);

}  // namespace kiln
