// Assembles the chunks of a project's pack: GeoBuffers, textures (each stored
// once however many materials use it), materials and the export table.
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "baker/graph/hash.h"
#include "baker/material/material.h"
#include "baker/texture/texture.h"
#include "formats/io/once_map.h"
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

// Texture chunk data by chunk name, encoded once (mips and BC blocks are most
// of a pack's assembly) however many times packs holding the texture are
// assembled; safe from several threads.
class TextureChunkMemo {
 public:
  // The chunk data of `texture` named `name`, encoded by the first caller.
  std::vector<uint8_t> get(const std::string& name, const Texture& texture, bool srgb);

  // From now on each get hands its entry's data over instead of copying it:
  // for the last assembly, so that the data is not held twice.
  void hand_over() { hand_over_ = true; }

 private:
  OnceMap<std::string, std::vector<uint8_t>> data_;
  std::atomic<bool> hand_over_{false};
};

// Builds the chunk list of a pack (deterministic: the same exports give the
// same chunks). Chunk names: "meta", "geo/<export>/<i>", "tex/<hash>-<srgb|linear>" plus
// storage_suffix, and "geo/quads" (a QuadIndices chunk, named by the meta's
// "quad_indices") when a GeoBuffer uses IndexSource::SharedQuads: sized for the
// largest such GeoBuffer, 2-byte indices when it has at most 65536 vertices.
// Throws std::runtime_error naming the export and program when an export asks
// for draco and one of its GeoBuffers cannot take it (lines, shared quads, no
// position, dynamic, vertex-referencing streams).
// With `memo`, texture chunk data comes from there.
std::vector<PackChunkInput> assemble_pack(const std::string& project_name,
                                          const std::vector<PackMeshExport>& meshes,
                                          const std::vector<PackTextureExport>& textures,
                                          TextureChunkMemo* memo = nullptr);

}  // namespace kiln
