// Project files v1 (`*.kiln.json`, see docs/project-format.md): reading,
// include merging and structural checks. Checks that need the operator
// registry (op names, parameters, input types) live in baker/graph/.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "formats/io/limits.h"
#include "formats/io/read_scope.h"
#include "formats/pack/pack_level.h"
#include "formats/project/diagnostics.h"
#include "formats/project/json_source.h"

namespace kiln {

inline constexpr int kProjectFormatVersion = 1;
inline constexpr size_t kMaxProjectFiles = 256;
// Project and export names become file and pack chunk names; this keeps the
// longest chunk name ("geo/<export>/<n>") within the pack's 64-byte field.
inline constexpr size_t kMaxOutputName = 48;

// One link: the op id feeding an input. Positional links have an empty
// `name`; named links carry the input name as written in the file.
struct InputLink {
  std::string name;
  std::string id;
  std::string pointer;  // of the id string in the file
};

struct OpDecl {
  std::string id;
  std::string op;
  bool named_inputs = false;  // "in" was an object
  std::vector<InputLink> inputs;
  nlohmann::json params = nlohmann::json::object();
  size_t doc = 0;       // index into Project::docs
  std::string pointer;  // "/ops/3"
};

struct ExportDecl {
  std::string name;
  std::string mesh;     // op id, or empty
  std::string texture;  // op id, or empty
  std::vector<std::string> materials;
  std::string program = "static";
  // Mesh-preparation settings, as written (null when absent); their values
  // are checked where they are used (baker/bake/export_options.h).
  nlohmann::json vertex;       // {"attributes": [...], "position": ..., ...}
  nlohmann::json compression;  // "zstd", "meshopt", ...
  nlohmann::json sprites;      // {"source": ..., "size": ...}
  size_t doc = 0;
  std::string pointer;  // "/exports/0"
};

// Where a project may read from and how much it may ask for.
struct LoadOptions {
  // The folder every file the project names must lie in; empty: the folder
  // of the top project file.
  std::filesystem::path root;
  // Further folders opened for reading (`--allow-path`); absolute paths are
  // read only inside these.
  std::vector<std::filesystem::path> allowed;
  Limits limits;
};

struct Project {
  std::string name;
  std::filesystem::path file;  // the root project file as given
  // Every file read: docs[0] is the root, the rest are includes in the order
  // they were first reached.
  std::vector<std::unique_ptr<JsonDocument>> docs;
  std::vector<std::filesystem::path> doc_dirs;  // directory of each doc, for relative paths
  std::vector<OpDecl> ops;                      // root's ops first, then includes' in order
  std::vector<ExportDecl> exports;              // the root file's exports only
  // The root file's "pack": {"level": ...}; nothing when it names none.
  std::optional<PackLevel> pack_level;
  // Every project file reading went to, absolute: the root and each include
  // reached, also those missing or unparsable (what `kiln watch` watches).
  std::vector<std::filesystem::path> sources;
  // What the project may read and demand (from LoadOptions); ops resolve
  // their file parameters through `scope`.
  ReadScope scope;
  Limits limits;

  const JsonDocument& doc_of(const OpDecl& op) const { return *docs[op.doc]; }
};

// Reads `path` and everything it includes, checking the file structure
// (known keys, value types, unique op ids, include cycles, includes inside
// the scope, the include depth and op count of `options.limits`). Every
// problem is added to `diags`; the returned project holds what could be read.
Project load_project(const std::filesystem::path& path, Diagnostics& diags,
                     const LoadOptions& options = {});

// Same, from text in memory (`file` names it in messages; includes are read
// relative to its directory). Used by tests and the fuzzer.
Project load_project_text(std::string_view text, const std::string& file, Diagnostics& diags,
                          const LoadOptions& options = {});

// Whether `name` is usable as a project or export name (it becomes a file
// name): 1 to kMaxOutputName letters, digits, '_', '-' or '.', neither
// starting nor ending with '.', and no device name that Windows reserves
// (CON, NUL, COM1, ... with or without an extension).
bool is_valid_output_name(std::string_view name);

// Whether `id` is a valid op id: a letter or '_' then letters, digits, '_', '-', '.'.
bool is_valid_op_id(std::string_view id);

}  // namespace kiln
