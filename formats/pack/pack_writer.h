// Writes `.kpack` files (format: formats/pack/SPEC.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "formats/pack/pack_format.h"

namespace kiln {

// zstd level of Codec::Zstd chunks. Fixed, so a pack's bytes depend only on
// its chunks (and the zstd library version).
inline constexpr int kPackZstdLevel = 19;

struct PackChunkInput {
  std::string name;  // unique within the pack, 1 to kMaxChunkName - 1 bytes, no NUL
  ChunkKind kind = ChunkKind::Meta;
  // How to store it; falls back to None when not smaller (MeshoptZstd first to
  // MeshoptVertexIndex when zstd does not help). Meshopt codecs need a valid
  // GeoBuffer chunk.
  Codec codec = Codec::Zstd;
  std::vector<uint8_t> data;  // decoded bytes, at most kMaxDecodedChunkSize
};

// Serialises the chunks, in the given order, into pack bytes. Deterministic:
// the same chunks give the same bytes. Throws PackError naming the chunk when
// a name, kind, codec or size is invalid.
std::vector<uint8_t> build_pack(const std::vector<PackChunkInput>& chunks);

// build_pack, then an atomic write (temporary file and rename).
void write_pack(const std::filesystem::path& path, const std::vector<PackChunkInput>& chunks);

}  // namespace kiln
