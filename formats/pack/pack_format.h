// The `.kpack` container, version 1: constants shared by writer and reader.
// The byte layout is specified in formats/pack/SPEC.md.
//
// This header, pack_reader.{h,cpp}, pack_chunks.{h,cpp} and geobuffer_codec.{h,cpp}
// need only the C++ standard library, zstd, xxHash and meshoptimizer, so a
// runtime can embed them as they are; draco_codec.{h,cpp}, which the reader
// calls for Codec::Draco chunks, also needs Draco.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace kiln {

inline constexpr char kPackMagic[8] = {'K', 'I', 'L', 'N', 'P', 'A', 'C', 'K'};
inline constexpr uint32_t kPackVersion = 1;
inline constexpr uint32_t kPackAlignment = 64;  // payload alignment for zero-copy mapping
// Size of a chunk's name field. Names are 1 to kMaxChunkName - 1 bytes, so the
// field always holds a terminating NUL and can be used as a C string.
inline constexpr uint32_t kMaxChunkName = 64;

// Fixed sizes of the file header and of one table-of-contents entry.
inline constexpr uint32_t kPackHeaderSize = 64;
inline constexpr uint32_t kPackTocEntrySize = 128;

// Largest decoded chunk a reader accepts (and a writer produces): a hostile
// table of contents cannot make a reader allocate more than this per chunk.
inline constexpr uint64_t kMaxDecodedChunkSize = uint64_t(1) << 32;

enum class ChunkKind : uint32_t {
  Meta = 1,         // UTF-8 JSON: pack name, exports, materials, chunk roles
  GeoBuffer = 2,    // one GeoBuffer: binary header, vertex bytes, index bytes
  Texture = 3,      // one texture: binary header, pixel bytes
  QuadIndices = 4,  // the pack's shared quad index buffer (sprites, trees)
};

enum class Codec : uint32_t {
  None = 0,                // stored as is
  Zstd = 1,                // zstd frame
  MeshoptVertexIndex = 2,  // GeoBuffer chunks only: meshopt vertex and index codecs per section
  MeshoptZstd = 3,         // GeoBuffer chunks only: MeshoptVertexIndex bytes in one zstd frame
  Draco = 4,  // triangle GeoBuffer chunks only: vertices and indices as one Draco mesh (lossy,
              // reorders vertices); decodes to what Draco gives back (SPEC.md, "Draco codec")
};

// Ids used inside GeoBuffer chunks (SPEC.md, "GeoBuffer chunk").
enum class AttributeSemantic : uint32_t {
  Position = 1,
  Normal = 2,
  Tangent = 3,
  Uv0 = 4,
  Uv1 = 5,
  Color0 = 6,
  Center = 7,
  Corner = 8,
  Size = 9,
  OtherEnd = 10,
  Side = 11,
  FaceNormal0 = 12,
  FaceNormal1 = 13,
  EdgeFlags = 14,
  VertexNormal = 15,
  Plane = 16,
  Edge = 17,
};
inline constexpr uint32_t kMaxAttributeSemantic = 17;

// Values equal kiln's VertexFormat (packer/geobuffer.h).
enum class AttributeFormat : uint32_t {
  Float32x2 = 1,
  Float32x3 = 2,
  Float32x4 = 3,
  Float32x1 = 4,
  Float16x2 = 5,
  Float16x4 = 6,
  Unorm16x4 = 7,
  Snorm16x2 = 8,
  Snorm8x4 = 9,
  Unorm8x4 = 10,
  Uint32x1 = 11,
  Uint32x4 = 12,
};

// GeoBuffer header flags.
inline constexpr uint32_t kGeoFlagDynamic = 1;

// Where a GeoBuffer's indices come from.
enum class IndexSourceKind : uint32_t { Own = 0, SharedQuads = 1 };

enum class PrimitiveKind : uint32_t { Triangles = 1, Lines = 2, Points = 3 };

// Pixel formats of Texture chunks (SPEC.md, "Texture chunk").
enum class PixelFormat : uint32_t {
  RGBA8_SRGB = 1,    // 8 bits per channel, colour channels sRGB-encoded, alpha linear
  RGBA8_UNORM = 2,   // 8 bits per channel, linear
  RGBA16_UNORM = 3,  // 16 bits per channel, little-endian, linear
  BC1_UNORM = 4,     // BC1 (DXT1) 4x4 blocks of 8 bytes, RGB, linear
  BC1_SRGB = 5,      // BC1, colour sRGB-encoded
  BC3_UNORM = 6,     // BC3 (DXT5) 4x4 blocks of 16 bytes, RGBA, linear
  BC3_SRGB = 7,      // BC3, colour sRGB-encoded, alpha linear
  BC4_UNORM = 8,     // BC4 4x4 blocks of 8 bytes, one channel (R)
  BC5_UNORM = 9,     // BC5 4x4 blocks of 16 bytes, two channels (R, G)
};

// Every error found in a pack or in a chunk's bytes. Messages name the chunk
// (index and name) when there is one, then the problem.
class PackError : public std::runtime_error {
 public:
  explicit PackError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace kiln
