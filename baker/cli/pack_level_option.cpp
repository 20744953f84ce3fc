#include "baker/cli/pack_level_option.h"

#include <string>
#include <vector>

namespace kiln {

CLI::Option* add_pack_level_option(CLI::App* cmd, std::optional<PackLevel>& level) {
  const std::vector<std::string> names(kPackLevelNames.begin(), kPackLevelNames.end());
  return cmd
      ->add_option_function<std::string>(
          "--pack-level", [&level](const std::string& name) { level = parse_pack_level(name); },
          "How hard the pack is compressed: fast, default (a few percent larger than max, many "
          "times faster) or max (smallest); overrides the project's \"pack\": {\"level\"}")
      ->check(CLI::IsMember(names))
      ->type_name("LEVEL");
}

}  // namespace kiln
