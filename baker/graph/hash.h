// Content hashes: XXH3-128, printed as 32 lowercase hex digits.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace kiln {

struct Hash128 {
  uint64_t hi = 0;
  uint64_t lo = 0;
  bool operator==(const Hash128&) const = default;
  auto operator<=>(const Hash128&) const = default;
  std::string hex() const;
};

// Accumulates bytes into an XXH3-128 hash. Each field is length-prefixed so
// that ("ab", "c") and ("a", "bc") hash differently.
class Hasher {
 public:
  Hasher();
  ~Hasher();
  Hasher(const Hasher&) = delete;
  Hasher& operator=(const Hasher&) = delete;

  void add(std::string_view bytes);
  void add(uint64_t value);
  void add(const Hash128& h);
  // Adds a file's content, read in pieces (any size, constant memory).
  // Returns false, adding only a marker, when the file cannot be read.
  bool add_file(const std::string& path);
  Hash128 finish() const;

 private:
  void* state_;
};

}  // namespace kiln
