#include "formats/pack/zstd_frames.h"

#include <string>

#include <zstd.h>

#include "formats/pack/pack_bytes.h"
#include "formats/pack/pack_format.h"

namespace kiln {

namespace {

std::string str(uint64_t v) {
  return std::to_string(v);
}

}  // namespace

uint64_t zstd_frames_content_size(std::span<const uint8_t> stored) {
  if (stored.empty()) throw PackError("zstd: no frame");
  uint64_t total = 0;
  for (size_t at = 0, k = 0; at < stored.size(); ++k) {
    const std::span<const uint8_t> rest = stored.subspan(at);
    const std::string which = "zstd: frame " + str(k) + " (at byte " + str(at) + ")";
    if (rest.size() < 4 || pack_bytes::load_u32(rest.data()) != ZSTD_MAGICNUMBER)
      throw PackError(which + ": not a zstd frame");
    const unsigned long long size = ZSTD_getFrameContentSize(rest.data(), rest.size());
    if (size == ZSTD_CONTENTSIZE_ERROR) throw PackError(which + ": damaged frame header");
    if (size == ZSTD_CONTENTSIZE_UNKNOWN)
      throw PackError(which + ": the frame header does not record its content size");
    const size_t n = ZSTD_findFrameCompressedSize(rest.data(), rest.size());
    if (ZSTD_isError(n)) throw PackError(which + ": " + ZSTD_getErrorName(n));
    if (size > kMaxDecodedChunkSize - total)  // total is at most the limit: no wrap
      throw PackError(which + ": the frames hold more than the " + str(kMaxDecodedChunkSize) +
                      " bytes a chunk may");
    total += size;
    at += n;
  }
  return total;
}

std::vector<uint8_t> decode_zstd_frames(std::span<const uint8_t> stored, uint64_t limit) {
  const uint64_t size = zstd_frames_content_size(stored);
  if (size > limit)
    throw PackError("zstd: the frames hold " + str(size) + " bytes, more than the " + str(limit) +
                    " allowed");
  std::vector<uint8_t> out(static_cast<size_t>(size));
  // ZSTD_decompress decodes concatenated frames one after the other.
  size_t r = ZSTD_decompress(out.data(), out.size(), stored.data(), stored.size());
  if (ZSTD_isError(r)) throw PackError(std::string("zstd: ") + ZSTD_getErrorName(r));
  if (r != size) throw PackError("zstd: the frames decode to fewer bytes than they record");
  return out;
}

}  // namespace kiln
