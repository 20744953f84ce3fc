// Feeds arbitrary bytes to the pack reader as a hostile file would reach it:
// open, verify and decode every chunk (whole and through a stream), and parse
// GeoBuffer and Texture chunks. Every input must end in a result or a
// PackError: no crash, no hang, no sanitizer report, no other exception.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <vector>

#include "formats/pack/pack_chunks.h"
#include "formats/pack/pack_reader.h"

namespace {

void parse(kiln::ChunkKind kind, std::span<const uint8_t> bytes) {
  try {
    if (kind == kiln::ChunkKind::GeoBuffer) kiln::parse_geobuffer_chunk(bytes);
    if (kind == kiln::ChunkKind::Texture) kiln::parse_texture_chunk(bytes);
  } catch (const kiln::PackError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::span<const uint8_t> bytes(data, size);
  try {
    const kiln::PackReader pack(bytes);
    for (size_t i = 0; i < pack.chunk_count(); ++i) {
      const kiln::ChunkInfo& info = pack.chunk(i);
      // Parsers must also survive bytes that were never checked.
      parse(info.kind, pack.stored(i));
      try {
        const std::vector<uint8_t> decoded = pack.decode(i);
        if (decoded.size() != info.decoded_size) {
          std::fprintf(stderr, "chunk %zu decoded to %zu bytes, TOC says %llu\n", i, decoded.size(),
                       static_cast<unsigned long long>(info.decoded_size));
          std::abort();
        }
        parse(info.kind, decoded);
      } catch (const kiln::PackError&) {
      }
      kiln::ChunkStream s = pack.stream(i);
      uint64_t seen = 0;
      while (s.refill()) {
        seen += uint64_t(s.end - s.cursor);
        s.cursor = s.end;
      }
      if (s.error().empty() && seen != info.decoded_size) {
        std::fprintf(stderr, "chunk %zu streamed %llu bytes without error, TOC says %llu\n", i,
                     static_cast<unsigned long long>(seen),
                     static_cast<unsigned long long>(info.decoded_size));
        std::abort();
      }
    }
  } catch (const kiln::PackError&) {
  }
  return 0;
}
