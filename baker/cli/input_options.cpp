#include "baker/cli/input_options.h"

#include "baker/cache/local_cache.h"

namespace kiln {

void add_input_options(CLI::App* cmd, InputArgs& a) {
  cmd->add_option("--root", a.root,
                  "Folder every file a project names must lie in (default: the folder of the "
                  "top project file)")
      ->type_name("DIR")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--allow-path", a.allowed,
                  "Also read files inside DIR, absolute paths included (repeatable)")
      ->type_name("DIR")
      ->check(CLI::ExistingDirectory);
  add_limit_options(cmd, a);
}

void add_limit_options(CLI::App* cmd, InputArgs& a) {
  cmd->add_option("--max-texture-side", a.limits.max_texture_side,
                  "Widest or tallest texture an op may make or import")
      ->capture_default_str()
      ->check(CLI::Range(1, kTextureSideCeiling));
  cmd->add_option("--max-faces", a.limits.max_faces,
                  "Most faces a mesh.subdivide, mesh.multiply, mesh.merge or mesh.mirror may "
                  "make, and triangles a glTF import may produce")
      ->capture_default_str()
      ->check(CLI::Range(uint64_t(1), uint64_t(1) << 32));
  cmd->add_option("--max-import-bytes", a.limits.max_import_bytes,
                  "Largest file an op may import (meshes, images, fonts, glTF buffers)")
      ->capture_default_str()
      ->check(CLI::Range(uint64_t(1), uint64_t(1) << 40));
  cmd->add_option("--max-ops", a.limits.max_ops, "Most ops in one project, includes counted")
      ->capture_default_str()
      ->check(CLI::Range(size_t(1), size_t(10'000'000)));
  cmd->add_option("--max-include-depth", a.limits.max_include_depth, "Deepest nesting of includes")
      ->capture_default_str()
      ->check(CLI::Range(size_t(0), size_t(1000)));
  cmd->add_option("--max-memory", a.max_memory,
                  "Memory the results of one bake may hold at once, e.g. 8G (default: half "
                  "of physical memory)")
      ->type_name("BYTES")
      ->check([](const std::string& s) -> std::string {
        auto n = parse_byte_size(s);
        if (!n || *n == 0) return "expected a positive size such as 512M or 8G, found " + s;
        return {};
      });
}

LoadOptions load_options(const InputArgs& a) {
  LoadOptions o;
  o.root = a.root;
  for (const std::string& s : a.allowed) o.allowed.push_back(s);
  o.limits = a.limits;
  if (!a.max_memory.empty()) o.limits.max_memory = parse_byte_size(a.max_memory).value_or(0);
  return o;
}

}  // namespace kiln
