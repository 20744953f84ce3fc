#include "baker/cache/sha256.h"

#include <stdexcept>

#include <openssl/evp.h>

namespace kiln {

std::array<uint8_t, 32> sha256(std::span<const uint8_t> bytes) {
  std::array<uint8_t, 32> out{};
  unsigned int n = 0;
  // EVP_Digest fails only when OpenSSL cannot allocate or lacks SHA-256.
  if (EVP_Digest(bytes.data(), bytes.size(), out.data(), &n, EVP_sha256(), nullptr) != 1 ||
      n != out.size())
    throw std::runtime_error("OpenSSL could not compute a SHA-256 digest");
  return out;
}

std::string sha256_hex(std::span<const uint8_t> bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(64);
  for (uint8_t b : sha256(bytes)) {
    hex += kDigits[b >> 4];
    hex += kDigits[b & 15];
  }
  return hex;
}

}  // namespace kiln
