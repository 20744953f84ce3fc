// How hard the pack writer compresses (`--pack-level`, the project file's
// "pack": {"level": ...}); formats/pack/SPEC.md, "Compression levels". Header
// only and dependency-free, so the project reader can check the names.
#pragma once

#include <array>
#include <optional>
#include <string_view>

namespace kiln {

// Fast: quickest to write, largest. Default: some 10 to 45% larger than Max at
// a small fraction of its time. Max: smallest, the bytes kiln wrote before
// levels existed (zstd 19, one frame per chunk).
enum class PackLevel { Fast, Default, Max };

inline constexpr std::array<std::string_view, 3> kPackLevelNames = {"fast", "default", "max"};

inline std::string_view pack_level_name(PackLevel level) {
  return kPackLevelNames[size_t(level)];
}

// The level a name stands for; nothing for any other text.
inline std::optional<PackLevel> parse_pack_level(std::string_view name) {
  for (size_t i = 0; i < kPackLevelNames.size(); ++i)
    if (kPackLevelNames[i] == name) return PackLevel(i);
  return std::nullopt;
}

}  // namespace kiln
