#include "baker/cli/bake_args.h"

#include <string>
#include <vector>

#include <fmt/format.h>

#include "baker/cache/remote_cache.h"

namespace kiln {

void add_output_options(CLI::App* cmd, OutputArgs& a) {
  cmd->add_option("-o,--out", a.out_dir, "Output directory")->capture_default_str();
  cmd->add_option("-j,--jobs", a.threads, "Worker threads (default: all cores)")
      ->check(CLI::Range(1, 1024));
  cmd->add_flag("--gltf", a.gltf, "Also write each preview as .gltf with its .bin and PNG files");
  cmd->add_flag("--preview-draco", a.preview_draco,
                "Compress preview triangles with KHR_draco_mesh_compression");
  cmd->add_flag("--preview-quantize", a.preview_quantize,
                "Store preview attributes as integers (KHR_mesh_quantization)");
  const std::vector<std::string> levels(kPackLevelNames.begin(), kPackLevelNames.end());
  cmd->add_option_function<std::string>(
         "--pack-level", [&a](const std::string& name) { a.pack_level = parse_pack_level(name); },
         "How hard the pack is compressed: fast, default or max (smallest, slowest); "
         "overrides the project's \"pack\": {\"level\"}")
      ->check(CLI::IsMember(levels))
      ->type_name("LEVEL");
}

CLI::Option* add_cache_options(CLI::App* cmd, CacheFlags& a) {
  CLI::Option* off = cmd->add_flag("--no-cache", a.off,
                                   "Compute every op; neither read nor fill the result cache");
  cmd->add_option("--cache-dir", a.dir,
                  "Result cache directory (default: $XDG_CACHE_HOME/kiln, else ~/.cache/kiln); "
                  "unused with --no-cache");
  CLI::Option* remote = cmd->add_option("--remote-cache", a.remote,
                                        "Also share op results and outputs through this HTTP "
                                        "cache (bazel-remote, WebDAV): http://HOST[:PORT][/PREFIX]")
                            ->type_name("URL")
                            ->check([](const std::string& text) {
                              std::string why;
                              return parse_remote_url(text, why) ? std::string() : why;
                            })
                            ->excludes(off);
  cmd->add_flag("--remote-cache-readonly", a.remote_read_only,
                "Only read from --remote-cache; never upload")
      ->needs(remote);
  return off;
}

CacheSettings cache_settings(const CacheFlags& a) {
  CacheSettings s;
  s.enabled = !a.off;
  s.dir = a.dir;
  s.remote = a.remote;
  s.remote_read_only = a.remote_read_only;
  return s;
}

void print_cache_warning(const std::string& message) {
  fmt::print(stderr, "kiln: warning: {}\n", message);
}

BakeOptions bake_options(const OutputArgs& output, const InputArgs& input,
                         const BakeCaches& caches) {
  BakeOptions o;
  o.out_dir = output.out_dir;
  o.threads = output.threads;
  o.load = load_options(input);
  o.gltf_files = output.gltf;
  o.preview.draco = output.preview_draco;
  o.preview.quantize = output.preview_quantize;
  o.pack_level = output.pack_level;
  o.cache = caches.results();
  o.store = caches.store();
  return o;
}

}  // namespace kiln
