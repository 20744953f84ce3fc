// Reads `.kpack` files (format: formats/pack/SPEC.md). Needs only the C++
// standard library, zstd, xxHash and meshoptimizer, so a runtime can embed it.
//
// Untrusted files are safe to open: the header and the whole table of contents
// are validated before any payload byte is touched, and no access goes outside
// the file. Payload integrity is checked by verify() (decode() always does).
// A PackReader is immutable once constructed: its const methods may be called
// from several threads at once (each ChunkStream belongs to one thread).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "formats/pack/pack_format.h"

struct ZSTD_DCtx_s;

namespace kiln {

// One table-of-contents entry, validated.
struct ChunkInfo {
  std::string name;
  ChunkKind kind = ChunkKind::Meta;
  Codec codec = Codec::None;
  uint64_t offset = 0;        // of the stored bytes, from the start of the file
  uint64_t stored_size = 0;   // bytes in the file
  uint64_t decoded_size = 0;  // bytes after decoding
  uint64_t checksum = 0;      // XXH3-64 of the stored bytes
};

// A pull stream over one chunk's decoded bytes (meshopt-coded GeoBuffer chunks
// are decoded whole on the first refill). The stream owns its buffer:
// refill() makes the next bytes available in [cursor, end), which stay valid
// until the next refill(); the consumer advances `cursor` as it reads. Errors
// are sticky: after one, refill() returns false forever and error() says why,
// so a consumer can read in a loop and check once at the end. The stream also
// checks that the chunk decodes to exactly its TOC decoded size. It points
// into the reader's bytes and must not outlive the PackReader.
class ChunkStream {
 public:
  ChunkStream(ChunkStream&& other) noexcept;
  ChunkStream& operator=(ChunkStream&& other) noexcept;
  ~ChunkStream();

  const uint8_t* cursor = nullptr;
  const uint8_t* end = nullptr;

  // Replaces [cursor, end) with the next decoded bytes. Returns false, with an
  // empty range, at the end of the data or after an error.
  bool refill();

  // Empty while no error has occurred; else the (first) problem.
  const std::string& error() const { return error_; }

  // Decoded bytes delivered so far.
  uint64_t produced() const { return produced_; }

 private:
  friend class PackReader;
  ChunkStream(std::span<const uint8_t> stored, Codec codec, uint64_t decoded_size);
  void fail(std::string why);
  bool refill_zstd();
  bool refill_meshopt();

  std::span<const uint8_t> stored_;
  Codec codec_ = Codec::None;
  uint64_t decoded_size_ = 0;
  uint64_t produced_ = 0;
  size_t in_pos_ = 0;        // stored bytes consumed by zstd
  bool frame_done_ = false;  // the last frame ended
  bool finished_ = false;
  std::string error_;
  std::vector<uint8_t> buffer_;  // decoded bytes for zstd chunks, the whole chunk for meshopt ones
  ZSTD_DCtx_s* dctx_ = nullptr;
};

class PackReader {
 public:
  // Maps `path` read-only and validates it. Throws PackError (message starting
  // with the path) on any problem. The file must not be truncated while open.
  static PackReader open(const std::filesystem::path& path);

  // Validates caller-owned pack bytes, which must outlive the reader. Throws
  // PackError on any problem.
  explicit PackReader(std::span<const uint8_t> bytes);

  PackReader(PackReader&& other) noexcept;
  PackReader& operator=(PackReader&& other) noexcept;
  PackReader(const PackReader&) = delete;
  PackReader& operator=(const PackReader&) = delete;
  ~PackReader();

  size_t chunk_count() const { return chunks_.size(); }
  // Throws PackError when `i` is out of range.
  const ChunkInfo& chunk(size_t i) const;
  // The index of the chunk named `name`, if any.
  std::optional<size_t> find(std::string_view name) const;

  // The whole file.
  std::span<const uint8_t> bytes() const { return bytes_; }
  // Chunk i's stored bytes, whatever its codec. Not verified.
  std::span<const uint8_t> stored(size_t i) const;

  // Checks chunk i's stored bytes against its checksum; throws PackError
  // "chunk <i> '<name>': checksum mismatch" when they differ.
  void verify(size_t i) const;

  // Chunk i's bytes without copying (a span into the mapping or the caller's
  // bytes). Only for Codec::None chunks; throws PackError for others. Not
  // verified, so that a runtime touches only the pages it uses; call verify()
  // first for untrusted files.
  std::span<const uint8_t> view(size_t i) const;

  // Chunk i's decoded bytes, any codec: verifies the checksum, decodes through
  // a ChunkStream and checks the decoded size. Throws PackError.
  std::vector<uint8_t> decode(size_t i) const;

  // A stream over chunk i's decoded bytes, for consumers that do not want the
  // whole chunk in memory. Does not verify the checksum.
  ChunkStream stream(size_t i) const;

 private:
  PackReader() = default;
  void validate();
  std::string where() const;          // "path: " or ""
  std::string where(size_t i) const;  // "path: chunk i 'name': "
  [[noreturn]] void fail(const std::string& why) const;

  std::span<const uint8_t> bytes_;
  void* map_ = nullptr;  // mmap'ed region owned by this reader, if any
  size_t map_size_ = 0;
  std::string source_;  // path, for messages; empty for caller-owned bytes
  std::vector<ChunkInfo> chunks_;
};

}  // namespace kiln
