// A mesh export's preparation settings ("program", "vertex", "compression",
// "sprites" in the project file), checked and turned into packer options.
#pragma once

#include "formats/project/diagnostics.h"
#include "formats/project/project_file.h"
#include "packer/pack_builder.h"
#include "packer/programs.h"

namespace kiln {

// The defaults are those of an export that sets nothing: every attribute the
// mesh has in compact storage (ProgramOptions) except a dynamic mesh's
// float32 positions, meshopt_zstd for the programs with a vertex layout
// (static, dynamic) and zstd for the others.
struct ExportOptions {
  ProgramOptions program;
  GeoCompression compression = GeoCompression::meshopt_zstd;
};

// Reads the settings of mesh export `x` (declared in `doc`). Every problem
// is an error in `diags` naming the export and the JSON pointer of the value;
// returns false when there was one.
bool read_export_options(const ExportDecl& x, const JsonDocument& doc, Diagnostics& diags,
                         ExportOptions& out);

}  // namespace kiln
