#include "formats/pack/geobuffer_codec.h"

#include <cstring>
#include <string>

#include <meshoptimizer.h>

#include "formats/pack/pack_bytes.h"
#include "formats/pack/pack_chunks.h"

namespace kiln {

namespace {

using namespace pack_bytes;

// How one section is stored (SPEC.md, "Meshopt codecs").
enum Method : uint32_t {
  kEmpty = 0,          // the section has no bytes
  kVertexCodec = 1,    // meshopt_encodeVertexBuffer, element size = the section's stride
  kIndexBuffer = 2,    // meshopt_encodeIndexBuffer (triangle index sections only)
  kIndexSequence = 3,  // meshopt_encodeIndexSequence (index sections only)
};
constexpr uint32_t kSectionEntrySize = 8;

[[noreturn]] void fail(const std::string& why) {
  throw PackError("meshopt: " + why);
}

std::string str(uint64_t v) {
  return std::to_string(v);
}

std::string section_name(const GeoBufferChunk& g, size_t k) {
  if (k == 0) return "vertex section";
  if (k == 1) return "index section";
  return "stream " + str(k - 2) + " '" + g.streams[k - 2].name + "'";
}

// Element size of a vertex-codec section.
uint32_t element_size(const GeoBufferChunk& g, size_t k) {
  return k == 0 ? g.stride : g.streams[k - 2].stride;
}

std::vector<uint8_t> decode_indices(Method method, size_t count, uint32_t index_size,
                                    const uint8_t* data, size_t size) {
  std::vector<uint8_t> out(count * index_size);
  int rc = method == kIndexBuffer
               ? meshopt_decodeIndexBuffer(out.data(), count, index_size, data, size)
               : meshopt_decodeIndexSequence(out.data(), count, index_size, data, size);
  if (rc != 0) out.clear();
  return out;
}

}  // namespace

std::vector<uint8_t> encode_geobuffer_meshopt(std::span<const uint8_t> chunk) {
  GeoBufferChunk g = parse_geobuffer_chunk(chunk);
  GeoChunkLayout l = parse_geobuffer_layout(chunk);
  const size_t n = l.sections.size();
  std::vector<uint32_t> methods(n, kEmpty);
  std::vector<std::vector<uint8_t>> encoded(n);
  for (size_t k = 0; k < n; ++k) {
    const GeoSection& sec = l.sections[k];
    if (sec.size == 0) continue;
    const uint8_t* data = chunk.data() + sec.begin;
    std::vector<uint8_t>& out = encoded[k];
    if (k != 1) {
      const uint32_t size = element_size(g, k);
      const size_t count = size_t(sec.size / size);
      out.resize(meshopt_encodeVertexBufferBound(count, size));
      out.resize(meshopt_encodeVertexBuffer(out.data(), out.size(), data, count, size));
      if (out.empty()) fail(section_name(g, k) + ": encoding failed");
      methods[k] = kVertexCodec;
      continue;
    }
    const size_t count = size_t(sec.size / g.index_size);
    std::vector<uint32_t> indices(count);
    for (size_t i = 0; i < count; ++i)
      indices[i] = g.index_size == 2 ? uint32_t(data[2 * i]) | uint32_t(data[2 * i + 1]) << 8
                                     : load_u32(data + 4 * i);
    if (g.primitive == PrimitiveKind::Triangles) {
      // The index buffer codec keeps triangles and winding but may rotate a
      // triangle's corners; it is used only when it gives the bytes back.
      out.resize(meshopt_encodeIndexBufferBound(count, g.vertex_count));
      out.resize(meshopt_encodeIndexBuffer(out.data(), out.size(), indices.data(), count));
      if (!out.empty()) {
        std::vector<uint8_t> back =
            decode_indices(kIndexBuffer, count, g.index_size, out.data(), out.size());
        if (back.size() == sec.size && std::memcmp(back.data(), data, back.size()) == 0) {
          methods[k] = kIndexBuffer;
          continue;
        }
      }
    }
    out.resize(meshopt_encodeIndexSequenceBound(count, g.vertex_count));
    out.resize(meshopt_encodeIndexSequence(out.data(), out.size(), indices.data(), count));
    if (out.empty()) fail(section_name(g, k) + ": encoding failed");
    methods[k] = kIndexSequence;
  }

  size_t total = size_t(l.descriptor_end) + kSectionEntrySize * n;
  for (const std::vector<uint8_t>& e : encoded) total += e.size();
  std::vector<uint8_t> out(total, 0);
  std::memcpy(out.data(), chunk.data(), size_t(l.descriptor_end));
  uint8_t* table = out.data() + l.descriptor_end;
  uint8_t* at = table + kSectionEntrySize * n;
  for (size_t k = 0; k < n; ++k) {
    store_u32(table + kSectionEntrySize * k, methods[k]);
    store_u32(table + kSectionEntrySize * k + 4, uint32_t(encoded[k].size()));
    if (!encoded[k].empty()) std::memcpy(at, encoded[k].data(), encoded[k].size());
    at += encoded[k].size();
  }
  return out;
}

std::vector<uint8_t> decode_geobuffer_meshopt(std::span<const uint8_t> stored,
                                              uint64_t decoded_size) {
  GeoChunkLayout l = parse_geobuffer_layout(stored);
  const GeoBufferChunk& g = l.chunk;
  if (l.total != decoded_size)
    fail("the GeoBuffer header implies " + str(l.total) +
         " decoded bytes, the table of contents says " + str(decoded_size));
  const size_t n = l.sections.size();
  const uint64_t table_end = l.descriptor_end + uint64_t(kSectionEntrySize) * n;
  if (stored.size() < table_end)
    fail(str(stored.size()) + " stored bytes, too short for the section table");
  uint64_t sum = 0;
  for (size_t k = 0; k < n; ++k) sum += load_u32(stored.data() + l.descriptor_end + 8 * k + 4);
  if (sum != stored.size() - table_end)
    fail("section sizes add up to " + str(sum) + " bytes, the chunk holds " +
         str(stored.size() - table_end) + " after the section table");

  // Before allocating: each codec has a least number of encoded bytes per
  // decoded byte (vertex codec: a 2-bit header per 16 bytes of one byte
  // channel; index buffer codec: a code byte per triangle; index sequence: a
  // byte per index), so a small payload cannot claim a huge section. The
  // bounds are doubled for margin.
  for (size_t k = 0; k < n; ++k) {
    const uint8_t* entry = stored.data() + l.descriptor_end + 8 * k;
    const uint64_t size = load_u32(entry + 4);
    const uint32_t method = load_u32(entry);
    const uint64_t ratio = method == kVertexCodec   ? 128
                           : method == kIndexBuffer ? 6 * uint64_t(g.index_size)
                                                    : 2 * uint64_t(g.index_size);
    if (l.sections[k].size > ratio * size)
      fail(section_name(g, k) + ": " + str(size) + " encoded bytes cannot hold " +
           str(l.sections[k].size) + " bytes");
  }

  std::vector<uint8_t> out(size_t(decoded_size), 0);
  std::memcpy(out.data(), stored.data(), size_t(l.descriptor_end));
  const uint8_t* at = stored.data() + table_end;
  for (size_t k = 0; k < n; ++k) {
    const uint8_t* entry = stored.data() + l.descriptor_end + 8 * k;
    const uint32_t method = load_u32(entry);
    const uint32_t size = load_u32(entry + 4);
    const GeoSection& sec = l.sections[k];
    const std::string which = section_name(g, k) + ": ";
    if (sec.size == 0) {
      if (method != kEmpty || size != 0) fail(which + "an empty section must be stored empty");
      continue;
    }
    uint8_t* dst = out.data() + sec.begin;
    if (k != 1) {
      if (method != kVertexCodec) fail(which + "unknown or wrong method " + str(method));
      const uint32_t esize = element_size(g, k);  // a multiple of 4 in [4, 256]: checked
      int rc = meshopt_decodeVertexBuffer(dst, size_t(sec.size / esize), esize, at, size);
      if (rc != 0) fail(which + "vertex codec error " + std::to_string(rc));
    } else {
      if (method != kIndexSequence &&
          !(method == kIndexBuffer && g.primitive == PrimitiveKind::Triangles))
        fail(which + "unknown or wrong method " + str(method));
      const size_t count = size_t(sec.size / g.index_size);
      int rc = method == kIndexBuffer
                   ? meshopt_decodeIndexBuffer(dst, count, g.index_size, at, size)
                   : meshopt_decodeIndexSequence(dst, count, g.index_size, at, size);
      if (rc != 0) fail(which + "index codec error " + std::to_string(rc));
    }
    at += size;
  }
  return out;
}

}  // namespace kiln
