// SHA-256, the digest of the remote cache protocol (Bazel's HTTP cache).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>

namespace kiln {

// The SHA-256 digest of `bytes` (OpenSSL).
std::array<uint8_t, 32> sha256(std::span<const uint8_t> bytes);

// The same as 64 lowercase hex digits, as the protocol names blobs.
std::string sha256_hex(std::span<const uint8_t> bytes);

}  // namespace kiln
