// Bytes of a graph value, for the on-disk cache of op results. Self-contained:
// a material carries its textures inline, so an entry needs nothing else.
//
// Layout (all integers little-endian):
//   0  "KILNVAL"  magic, 7 bytes
//   7  u8         format version (kValueCodecVersion)
//   8  u8         value type (ValueType: 0 texture, 1 mesh, 2 material)
//   9  u64        payload size, uncompressed (at most kMaxValuePayload)
//  17  u64        XXH3-64 of the uncompressed payload, seeded with the type
//                 byte so that a changed type fails the check too
//  25  ...        the payload as one zstd frame that records its content size
//                 and spans the rest of the bytes exactly
// Payload: fixed-width fields (u8, u32, u64, f32 as IEEE bits) and arrays as a
// u64 element count followed by the raw elements.
//   texture:  u32 width, u32 height, u8 StorageFormat, u8 mips (0/1),
//             rgba as u16 array
//   mesh:     arrays positions (3 f32), vertex_selected (u8), face_begin
//             (u32), corner_vertex (u32), corner_normal (3 f32),
//             corner_tangent (4 f32), corner_uv0 (2 f32), corner_uv1 (2 f32),
//             corner_color (4 f32), face_material (u32), face_selected (u8),
//             creases (u32 a, u32 b, f32 weight); an empty array is an absent
//             attribute
//   material: name (u8 array), base_color_factor (4 f32), metallic,
//             roughness, emissive_factor (3 f32), normal_scale,
//             occlusion_strength (f32 each), u8 double_sided (0/1), u8
//             AlphaMode, f32 alpha_cutoff, then the slots base_color,
//             metallic_roughness, normal, occlusion, emissive, each as u64
//             hash.hi, u64 hash.lo, u8 kind (0 empty, 1 a texture payload
//             follows, 2 the same texture as the earlier slot whose index
//             0..4 follows as a u8: sharing survives the round trip)
#pragma once

#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

#include "baker/graph/value.h"
#include "formats/io/limits.h"

namespace kiln {

// Bumped whenever the layout changes; older entries then fail to decode and
// the cache rebuilds them.
inline constexpr uint8_t kValueCodecVersion = 1;

// Bytes before the zstd frame.
inline constexpr size_t kValueHeaderSize = 25;

// Largest uncompressed payload either side accepts: a texture of
// kTextureSideCeiling per side (8 GiB of pixels) with room to spare for its
// header, so that whatever a bake can make can also be cached.
inline constexpr uint64_t kMaxValuePayload =
    uint64_t(kTextureSideCeiling) * uint64_t(kTextureSideCeiling) * 8 + (uint64_t(1) << 20);

// zstd level of the payload. The cache is written and read within bakes, so
// speed wins over size: level 3 takes about 1.4x (meshes) to 2.2x (noise
// textures) as long to encode for frames 4% to 43% smaller, and decodes at
// about the same speed (tests/bench/cache_bench.cpp). Level 1's extra bytes
// cost less to write than level 3's extra time on disks faster than ~100 MB/s.
inline constexpr int kValueZstdLevel = 1;

// Thrown for bytes that are not a value this codec wrote (wrong magic or
// version, truncated, checksum mismatch, inconsistent sizes).
class ValueCodecError : public std::runtime_error {
 public:
  using runtime_error::runtime_error;
};

// Self-contained bytes of a value (a material carries its textures inline).
// Deterministic for a given zstd version. Throws std::invalid_argument for a
// null value or one decode would reject (an inconsistent mesh, a texture of
// the wrong size), std::length_error when the payload exceeds kMaxValuePayload.
std::vector<uint8_t> encode_value(const Value& v);

// The value back; throws ValueCodecError on anything malformed, never crashes
// or allocates more than the input can decompress to. The checksum is verified
// before parsing, and meshes must pass mesh_consistency_error, textures have
// width * height * 4 channels and sides up to kTextureSideCeiling.
Value decode_value(std::span<const uint8_t> bytes);

}  // namespace kiln
