// What a bake writes, kept in the cache: everything as one entry (kind
// "output") so that a bake whose exports are all unchanged writes it back
// without evaluating or packing anything, and each mesh export's GeoBuffers
// and previews (kind "export") so that a bake after a change builds only the
// exports it touched.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "baker/bake/bake.h"
#include "baker/bake/preview.h"
#include "formats/gltf/gltf_writer.h"
#include "packer/geobuffer.h"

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
// preview options, the pack level, and per export its declaration and the
// content hashes of its mesh or texture and materials. Equal keys give equal
// outputs.
Hash128 output_bundle_key(const Graph& graph, const std::string& project_name,
                          const BakeOptions& opts, PackLevel pack_level);

// Bytes of a bundle, and back; nullopt with `why` for bytes that are not one.
std::vector<uint8_t> encode_output_bundle(const OutputBundle& bundle);
std::optional<OutputBundle> decode_output_bundle(std::span<const uint8_t> bytes, std::string& why);

// One mesh export's GeoBuffers and encoded preview mesh.
struct ExportEntry {
  std::vector<GeoBuffer> geobuffers;
  PreviewMesh preview;
};

// The cache key of mesh export `export_index`: kiln's version, the preview
// options, the export's declaration, its mesh op's id and content hash and
// its materials' content hashes. Equal keys give equal entries.
Hash128 export_entry_key(const Graph& graph, size_t export_index, const BakeOptions& opts);

// Bytes of an entry (GeoBuffers as pack chunks, the preview mesh as its
// glTF JSON and bytes), and back; nullopt with `why`
// for bytes that are not one.
std::vector<uint8_t> encode_export_entry(const ExportEntry& entry);
std::optional<ExportEntry> decode_export_entry(std::span<const uint8_t> bytes, std::string& why);

}  // namespace kiln
