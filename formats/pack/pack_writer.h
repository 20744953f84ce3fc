// Writes `.kpack` files (format: formats/pack/SPEC.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "formats/pack/pack_format.h"

namespace kiln {

struct PackChunkInput {
  std::string name;  // unique within the pack, at most kMaxChunkName bytes
  ChunkKind kind = ChunkKind::Meta;
  Codec codec = Codec::Zstd;  // how to store it
  std::vector<uint8_t> data;  // decoded bytes
};

// Serialises the chunks, in the given order, into pack bytes. Deterministic:
// the same chunks give the same bytes.
std::vector<uint8_t> build_pack(const std::vector<PackChunkInput>& chunks);

// build_pack, then an atomic write (temporary file and rename).
void write_pack(const std::filesystem::path& path, const std::vector<PackChunkInput>& chunks);

}  // namespace kiln
