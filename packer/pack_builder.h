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

// How an export's GeoBuffer chunks are stored: as they are, zstd, the meshopt
// vertex/index codecs, meshopt then zstd (SPEC.md, "Meshopt codecs"), or Draco
// (SPEC.md, "Draco codec": smallest, lossy, reorders vertices and triangles;
// triangle GeoBuffers with their own indices and a position only).
enum class GeoCompression { none, zstd, meshopt, meshopt_zstd, draco };

// The pack codec of a GeoCompression.
Codec geo_codec(GeoCompression compression);

struct PackMeshExport {
  std::string name;
  std::string program;
  std::vector<GeoBuffer> geobuffers;
  std::vector<const Material*> materials;             // per slot
  GeoCompression compression = GeoCompression::zstd;  // for this export's GeoBuffer chunks
};

struct PackTextureExport {
  std::string name;
  const Texture* texture = nullptr;
  Hash128 hash;
};

// Builds the chunk list of a pack (deterministic: the same exports give the
// same chunks). Chunk names: "meta", "geo/<export>/<i>", "tex/<hash>-<srgb|linear>" plus
// storage_suffix, and "geo/quads" (a QuadIndices chunk, named by the meta's
// "quad_indices") when a GeoBuffer uses IndexSource::SharedQuads: sized for the
// largest such GeoBuffer, 2-byte indices when it has at most 65536 vertices.
// Throws std::runtime_error naming the export and program when an export asks
// for draco and one of its GeoBuffers cannot take it (lines, shared quads, no
// position, dynamic, vertex-referencing streams).
std::vector<PackChunkInput> assemble_pack(const std::string& project_name,
                                          const std::vector<PackMeshExport>& meshes,
                                          const std::vector<PackTextureExport>& textures);

}  // namespace kiln
