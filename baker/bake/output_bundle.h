// Everything a bake writes, kept in the cache as one entry (kind "output")
// so that a bake whose exports are all unchanged writes it back without
// evaluating or packing anything.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "baker/bake/bake.h"

namespace kiln {

struct BundleFile {
  std::string name;    // file name inside the output directory
  uint64_t owner = 0;  // export index, or one of the markers of bake.cpp
  std::vector<uint8_t> bytes;
};

// A warning of the bake phase, replayed on a cached bake with positions
// looked up afresh (the project text may have moved around it).
struct BundleWarning {
  size_t doc = 0;
  std::string pointer;
  std::string op_id;
  std::string message;
};

struct OutputBundle {
  std::vector<BundleFile> files;
  std::vector<PreviewBounds> export_bounds;  // per export
  PreviewBounds scene_bounds;
  std::vector<BundleWarning> warnings;
  std::vector<OpReport> ops;  // the roots as the cold bake reported them
};

// The cache key of a bake's outputs: kiln's version, the project name, the
// preview options, and per export its declaration and the content hashes of
// its mesh or texture and materials. Equal keys give equal outputs.
Hash128 output_bundle_key(const Graph& graph, const std::string& project_name,
                          const BakeOptions& opts);

// Bytes of a bundle, and back; nullopt with `why` for bytes that are not one.
std::vector<uint8_t> encode_output_bundle(const OutputBundle& bundle);
std::optional<OutputBundle> decode_output_bundle(std::span<const uint8_t> bytes, std::string& why);

}  // namespace kiln
