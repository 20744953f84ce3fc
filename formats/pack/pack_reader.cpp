#include "formats/pack/pack_reader.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <unordered_map>
#include <utility>

#include <zstd.h>
#define XXH_INLINE_ALL
#include <xxhash.h>

#include "formats/pack/draco_codec.h"
#include "formats/pack/geobuffer_codec.h"
#include "formats/pack/pack_bytes.h"
#include "formats/pack/zstd_frames.h"

namespace kiln {

namespace {

using namespace pack_bytes;

// Decoded bytes per zstd refill: small enough to stay in cache, large
// enough that the per-call overhead does not matter.
constexpr size_t kStreamBufferSize = 64 * 1024;

// Names come from the file, so control bytes are escaped before they reach a
// message or a terminal.
std::string printable(std::string_view s) {
  std::string out;
  for (unsigned char c : s) {
    if (c < 0x20 || c == 0x7f) {
      static const char hex[] = "0123456789abcdef";
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    } else {
      out += char(c);
    }
  }
  return out;
}

}  // namespace

// ---------------------------------------------------------------- ChunkStream

ChunkStream::ChunkStream(std::span<const uint8_t> stored, Codec codec, uint64_t decoded_size)
    : stored_(stored), codec_(codec), decoded_size_(decoded_size) {
  if (codec_ == Codec::Zstd) {
    dctx_ = ZSTD_createDCtx();
    if (!dctx_) {
      fail("zstd: cannot create a decompression context");
      return;
    }
    buffer_.resize(kStreamBufferSize);
    // The frame headers must add up to the TOC's size before anything is
    // decoded (they are also checked again as the frames decode).
    try {
      const uint64_t size = zstd_frames_content_size(stored_);
      if (size != decoded_size_)
        fail("the zstd frames hold " + std::to_string(size) +
             " bytes, the table of contents says " + std::to_string(decoded_size_));
    } catch (const PackError& e) {
      fail(e.what());
    }
  }
}

ChunkStream::ChunkStream(ChunkStream&& other) noexcept
    : cursor(std::exchange(other.cursor, nullptr)),
      end(std::exchange(other.end, nullptr)),
      stored_(other.stored_),
      codec_(other.codec_),
      decoded_size_(other.decoded_size_),
      produced_(other.produced_),
      in_pos_(other.in_pos_),
      frame_done_(other.frame_done_),
      finished_(other.finished_),
      error_(std::move(other.error_)),
      buffer_(std::move(other.buffer_)),  // moving keeps the heap block, so cursor stays valid
      dctx_(std::exchange(other.dctx_, nullptr)) {}

ChunkStream& ChunkStream::operator=(ChunkStream&& other) noexcept {
  if (this != &other) {
    ChunkStream tmp(std::move(other));
    std::swap(cursor, tmp.cursor);
    std::swap(end, tmp.end);
    std::swap(stored_, tmp.stored_);
    std::swap(codec_, tmp.codec_);
    std::swap(decoded_size_, tmp.decoded_size_);
    std::swap(produced_, tmp.produced_);
    std::swap(in_pos_, tmp.in_pos_);
    std::swap(frame_done_, tmp.frame_done_);
    std::swap(finished_, tmp.finished_);
    std::swap(error_, tmp.error_);
    std::swap(buffer_, tmp.buffer_);
    std::swap(dctx_, tmp.dctx_);
  }
  return *this;
}

ChunkStream::~ChunkStream() {
  if (dctx_) ZSTD_freeDCtx(dctx_);
}

void ChunkStream::fail(std::string why) {
  if (error_.empty()) error_ = std::move(why);
  finished_ = true;
  cursor = end = nullptr;
}

bool ChunkStream::refill() {
  cursor = end = nullptr;
  if (finished_) return false;
  if (codec_ == Codec::None) {
    // The stored bytes are the decoded bytes: hand them out in one piece.
    finished_ = true;
    if (stored_.size() != decoded_size_) {
      fail("stored size " + std::to_string(stored_.size()) + " differs from decoded size " +
           std::to_string(decoded_size_));
      return false;
    }
    if (stored_.empty()) return false;
    cursor = stored_.data();
    end = cursor + stored_.size();
    produced_ = stored_.size();
    return true;
  }
  if (codec_ == Codec::MeshoptVertexIndex || codec_ == Codec::MeshoptZstd || codec_ == Codec::Draco)
    return refill_meshopt();
  return refill_zstd();
}

bool ChunkStream::refill_meshopt() {
  // The whole chunk is decoded at once: meshopt sections and Draco meshes are
  // not streamable.
  finished_ = true;
  try {
    if (codec_ == Codec::Draco) {
      buffer_ = decode_geobuffer_draco(stored_, decoded_size_);
    } else if (codec_ == Codec::MeshoptZstd) {
      // Meshopt bytes are at most slightly larger than the chunk they encode
      // (the writer only keeps them when smaller), so twice the decoded size
      // bounds what the frames may hold.
      std::vector<uint8_t> inner = decode_zstd_frames(stored_, 2 * decoded_size_ + 65536);
      buffer_ = decode_geobuffer_meshopt(inner, decoded_size_);
    } else {
      buffer_ = decode_geobuffer_meshopt(stored_, decoded_size_);
    }
  } catch (const PackError& e) {
    fail(e.what());
    return false;
  }
  if (buffer_.size() != decoded_size_) {
    fail("decodes to " + std::to_string(buffer_.size()) + " bytes, the table of contents says " +
         std::to_string(decoded_size_));
    return false;
  }
  if (buffer_.empty()) return false;
  cursor = buffer_.data();
  end = cursor + buffer_.size();
  produced_ = buffer_.size();
  return true;
}

bool ChunkStream::refill_zstd() {
  if (frame_done_) {
    finished_ = true;
    if (produced_ != decoded_size_) {
      fail("decodes to " + std::to_string(produced_) + " bytes, the table of contents says " +
           std::to_string(decoded_size_));
    }
    return false;
  }
  ZSTD_inBuffer in{stored_.data(), stored_.size(), in_pos_};
  for (;;) {
    // Room for one byte more than the TOC allows, so that a frame decoding to
    // too much is caught after at most one extra byte of work.
    uint64_t room = decoded_size_ - produced_ + 1;
    ZSTD_outBuffer out{buffer_.data(), size_t(std::min<uint64_t>(buffer_.size(), room)), 0};
    size_t r = ZSTD_decompressStream(dctx_, &out, &in);
    in_pos_ = in.pos;
    if (ZSTD_isError(r)) {
      fail(std::string("zstd: ") + ZSTD_getErrorName(r));
      return false;
    }
    // A frame ended; with input left, the next call starts the next frame.
    if (r == 0 && in.pos == in.size) frame_done_ = true;
    if (out.pos > 0) {
      produced_ += out.pos;
      if (produced_ > decoded_size_) {
        fail("decodes to more than the " + std::to_string(decoded_size_) +
             " bytes the table of contents says");
        return false;
      }
      cursor = buffer_.data();
      end = cursor + out.pos;
      return true;
    }
    if (frame_done_) return refill_zstd();  // reports a short last frame
    if (in.pos == in.size) {
      // No input left and no output produced: zstd needs bytes the chunk lacks.
      fail("truncated zstd frame (decoded " + std::to_string(produced_) + " of " +
           std::to_string(decoded_size_) + " bytes)");
      return false;
    }
  }
}

// ----------------------------------------------------------------- PackReader

PackReader PackReader::open(const std::filesystem::path& path) {
  PackReader r;
  r.source_ = path.string();
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) r.fail(std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    std::string why = std::strerror(errno);
    ::close(fd);
    r.fail("cannot stat: " + why);
  }
  size_t size = size_t(st.st_size);
  if (size > 0) {
    void* p = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
    if (p == MAP_FAILED) {
      std::string why = std::strerror(errno);
      ::close(fd);
      r.fail("cannot map: " + why);
    }
    r.map_ = p;
    r.map_size_ = size;
    r.bytes_ = std::span<const uint8_t>(static_cast<const uint8_t*>(p), size);
  }
  ::close(fd);   // the mapping stays valid without the descriptor
  r.validate();  // on error, r's destructor unmaps
  return r;
}

PackReader::PackReader(std::span<const uint8_t> bytes) : bytes_(bytes) {
  validate();
}

PackReader::PackReader(PackReader&& other) noexcept
    : bytes_(std::exchange(other.bytes_, {})),
      map_(std::exchange(other.map_, nullptr)),
      map_size_(std::exchange(other.map_size_, 0)),
      source_(std::move(other.source_)),
      chunks_(std::move(other.chunks_)) {}

PackReader& PackReader::operator=(PackReader&& other) noexcept {
  if (this != &other) {
    PackReader tmp(std::move(other));
    std::swap(bytes_, tmp.bytes_);
    std::swap(map_, tmp.map_);
    std::swap(map_size_, tmp.map_size_);
    std::swap(source_, tmp.source_);
    std::swap(chunks_, tmp.chunks_);
  }
  return *this;
}

PackReader::~PackReader() {
  if (map_) ::munmap(map_, map_size_);
}

std::string PackReader::where() const {
  return source_.empty() ? "" : source_ + ": ";
}

std::string PackReader::where(size_t i) const {
  return where() + "chunk " + std::to_string(i) + " '" + printable(chunks_[i].name) + "': ";
}

void PackReader::fail(const std::string& why) const {
  throw PackError(where() + why);
}

void PackReader::validate() {
  const uint8_t* p = bytes_.data();
  const uint64_t size = bytes_.size();

  // Header. Magic and version first: a file that is not a v1 pack gets that
  // answer rather than a checksum error.
  if (size < kPackHeaderSize)
    fail("truncated: file is " + std::to_string(size) + " bytes, shorter than the " +
         std::to_string(kPackHeaderSize) + "-byte header");
  if (std::memcmp(p, kPackMagic, sizeof(kPackMagic)) != 0) fail("bad magic: not a kiln pack");
  uint32_t version = load_u32(p + 8);
  if (version != kPackVersion)
    fail("unsupported version " + std::to_string(version) + " (this reader reads version " +
         std::to_string(kPackVersion) + ")");
  if (load_u64(p + 56) != XXH3_64bits(p, 56)) fail("header checksum mismatch");
  uint32_t flags = load_u32(p + 12);
  if (flags != 0) fail("unknown header flags " + std::to_string(flags));
  if (load_u32(p + 20) != 0 || load_u64(p + 48) != 0) fail("reserved header bytes are not zero");
  const uint32_t count = load_u32(p + 16);
  const uint64_t toc_offset = load_u64(p + 24);
  const uint64_t file_size = load_u64(p + 32);
  if (file_size > size)
    fail("truncated: header says " + std::to_string(file_size) + " bytes, file has " +
         std::to_string(size));
  if (file_size < size)
    fail("file has " + std::to_string(size) + " bytes, header says " + std::to_string(file_size) +
         " (trailing bytes)");

  // Table of contents: in bounds and intact as a whole before any entry is read.
  const uint64_t toc_size = uint64_t(count) * kPackTocEntrySize;
  if (toc_offset < kPackHeaderSize || toc_offset % kPackAlignment != 0)
    fail("table of contents offset " + std::to_string(toc_offset) +
         " is not a 64-byte aligned offset after the header");
  if (toc_offset > size || toc_size > size - toc_offset)
    fail("table of contents (" + std::to_string(count) + " entries at offset " +
         std::to_string(toc_offset) + ") runs past the end of the file (" + std::to_string(size) +
         " bytes)");
  const uint8_t* toc = p + toc_offset;
  if (load_u64(p + 40) != XXH3_64bits(toc, size_t(toc_size)))
    fail("table of contents checksum mismatch");
  const uint64_t toc_end = toc_offset + toc_size;

  chunks_.clear();
  chunks_.reserve(count);
  std::unordered_map<std::string_view, size_t> by_name;
  for (uint32_t i = 0; i < count; ++i) {
    const uint8_t* e = toc + uint64_t(i) * kPackTocEntrySize;
    std::string at = "chunk " + std::to_string(i) + ": ";
    const void* nul = std::memchr(e, 0, kMaxChunkName);
    if (!nul) fail(at + "name is not NUL-terminated");
    size_t name_len = size_t(static_cast<const uint8_t*>(nul) - e);
    if (name_len == 0) fail(at + "empty name");
    for (size_t k = name_len; k < kMaxChunkName; ++k)
      if (e[k] != 0) fail(at + "name padding is not zero");

    ChunkInfo c;
    c.name.assign(reinterpret_cast<const char*>(e), name_len);
    const std::string w = "chunk " + std::to_string(i) + " '" + printable(c.name) + "': ";
    uint32_t kind = load_u32(e + 64);
    uint32_t codec = load_u32(e + 68);
    if (kind < 1 || kind > 4) fail(w + "unknown kind " + std::to_string(kind));
    if (codec > 4) fail(w + "unknown codec " + std::to_string(codec));
    if (codec >= 2 && kind != uint32_t(ChunkKind::GeoBuffer))
      fail(w + (codec == 4 ? "Draco" : "meshopt") + " codec " + std::to_string(codec) +
           " on a chunk that is not a GeoBuffer");
    c.kind = ChunkKind(kind);
    c.codec = Codec(codec);
    c.offset = load_u64(e + 72);
    c.stored_size = load_u64(e + 80);
    c.decoded_size = load_u64(e + 88);
    c.checksum = load_u64(e + 96);
    for (uint32_t k = 104; k < kPackTocEntrySize; ++k)
      if (e[k] != 0) fail(w + "reserved bytes are not zero");
    if (c.offset % kPackAlignment != 0)
      fail(w + "offset " + std::to_string(c.offset) + " is not 64-byte aligned");
    if (c.offset < toc_end)
      fail(w + "offset " + std::to_string(c.offset) +
           " lies inside the header or the table of contents");
    if (c.offset > size || c.stored_size > size - c.offset)
      fail(w + "stored bytes (" + std::to_string(c.stored_size) + " at offset " +
           std::to_string(c.offset) + ") run past the end of the file (" + std::to_string(size) +
           " bytes)");
    if (c.decoded_size > kMaxDecodedChunkSize)
      fail(w + "decoded size " + std::to_string(c.decoded_size) + " exceeds the limit of " +
           std::to_string(kMaxDecodedChunkSize) + " bytes");
    if (c.codec == Codec::None && c.stored_size != c.decoded_size)
      fail(w + "stored size " + std::to_string(c.stored_size) + " differs from decoded size " +
           std::to_string(c.decoded_size) + " of an uncompressed chunk");
    if (c.codec != Codec::None && c.stored_size == 0) fail(w + "empty encoded chunk");
    chunks_.push_back(std::move(c));
  }
  for (size_t i = 0; i < chunks_.size(); ++i) {
    auto [it, fresh] = by_name.emplace(chunks_[i].name, i);
    if (!fresh)
      fail("chunk " + std::to_string(i) + " '" + printable(chunks_[i].name) +
           "': duplicate name (also chunk " + std::to_string(it->second) + ")");
  }

  // Overlaps: sorted by offset, each non-empty chunk must end before the next
  // begins. Empty chunks occupy nothing.
  std::vector<size_t> order;
  for (size_t i = 0; i < chunks_.size(); ++i)
    if (chunks_[i].stored_size > 0) order.push_back(i);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return chunks_[a].offset != chunks_[b].offset ? chunks_[a].offset < chunks_[b].offset : a < b;
  });
  for (size_t k = 1; k < order.size(); ++k) {
    const ChunkInfo& prev = chunks_[order[k - 1]];
    const ChunkInfo& next = chunks_[order[k]];
    if (prev.offset + prev.stored_size > next.offset) {
      size_t a = std::min(order[k - 1], order[k]);
      size_t b = std::max(order[k - 1], order[k]);
      fail("chunk " + std::to_string(b) + " '" + printable(chunks_[b].name) +
           "': stored bytes overlap chunk " + std::to_string(a) + " '" +
           printable(chunks_[a].name) + "'");
    }
  }
}

const ChunkInfo& PackReader::chunk(size_t i) const {
  if (i >= chunks_.size())
    fail("chunk index " + std::to_string(i) + " out of range (" + std::to_string(chunks_.size()) +
         " chunks)");
  return chunks_[i];
}

std::optional<size_t> PackReader::find(std::string_view name) const {
  for (size_t i = 0; i < chunks_.size(); ++i)
    if (chunks_[i].name == name) return i;
  return std::nullopt;
}

std::span<const uint8_t> PackReader::stored(size_t i) const {
  const ChunkInfo& c = chunk(i);
  return bytes_.subspan(size_t(c.offset), size_t(c.stored_size));
}

void PackReader::verify(size_t i) const {
  std::span<const uint8_t> s = stored(i);
  if (XXH3_64bits(s.data(), s.size()) != chunks_[i].checksum)
    throw PackError(where(i) + "checksum mismatch");
}

std::span<const uint8_t> PackReader::view(size_t i) const {
  const ChunkInfo& c = chunk(i);
  if (c.codec != Codec::None)
    throw PackError(where(i) + "view() needs an uncompressed chunk, this one is encoded (codec " +
                    std::to_string(uint32_t(c.codec)) + ")");
  return stored(i);
}

ChunkStream PackReader::stream(size_t i) const {
  const ChunkInfo& c = chunk(i);
  return ChunkStream(stored(i), c.codec, c.decoded_size);
}

std::vector<uint8_t> PackReader::decode(size_t i) const {
  verify(i);
  const ChunkInfo& c = chunks_[i];
  std::vector<uint8_t> out(size_t(c.decoded_size));
  ChunkStream s = stream(i);
  size_t at = 0;
  while (s.refill()) {
    size_t n = size_t(s.end - s.cursor);
    if (n > out.size() - at) break;  // the stream caps output, so only a broken stream gets here
    std::memcpy(out.data() + at, s.cursor, n);
    at += n;
    s.cursor = s.end;
  }
  if (!s.error().empty()) throw PackError(where(i) + s.error());
  if (at != out.size())
    throw PackError(where(i) + "decodes to " + std::to_string(at) +
                    " bytes, the table of contents says " + std::to_string(out.size()));
  return out;
}

}  // namespace kiln
