// Assembles the chunks of a project's pack: GeoBuffers, textures (each stored
// once however many materials use it), materials and the export table.
#pragma once

#include <string>
#include <vector>

#include "baker/graph/hash.h"
#include "baker/material/material.h"
#include "baker/texture/texture.h"
#include "formats/pack/pack_writer.h"
#include "packer/geobuffer.h"

namespace kiln {

struct PackMeshExport {
  std::string name;
  std::string program;
  std::vector<GeoBuffer> geobuffers;
  std::vector<const Material*> materials;  // per slot
};

struct PackTextureExport {
  std::string name;
  const Texture* texture = nullptr;
  Hash128 hash;
};

// Builds the chunk list of a pack (deterministic: the same exports give the
// same chunks). Chunk names: "meta", "geo/<export>/<i>", "tex/<hash>-<srgb|linear>" plus
// storage_suffix.
std::vector<PackChunkInput> assemble_pack(const std::string& project_name,
                                          const std::vector<PackMeshExport>& meshes,
                                          const std::vector<PackTextureExport>& textures);

}  // namespace kiln
