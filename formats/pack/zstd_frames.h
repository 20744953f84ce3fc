// The zstd payload of Codec::Zstd and Codec::MeshoptZstd chunks: one or more
// zstd frames, concatenated (SPEC.md, "Compression levels"). Needs only the
// C++ standard library and zstd.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace kiln {

// The decoded size of `stored`: the sum of its frames' content sizes. Every
// frame must be a zstd frame (no skippable frames) whose header records its
// content size, and the frames must fill `stored` exactly (at least one).
// Reads frame and block headers only. Throws PackError naming the problem.
uint64_t zstd_frames_content_size(std::span<const uint8_t> stored);

// Decodes `stored`, checked as zstd_frames_content_size does, which must
// decode to at most `limit` bytes. Throws PackError.
std::vector<uint8_t> decode_zstd_frames(std::span<const uint8_t> stored, uint64_t limit);

}  // namespace kiln
