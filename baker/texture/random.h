// Deterministic random numbers for generators: the same seed gives the same
// sequence on every platform (std distributions differ between standard
// libraries, so generators never use them).
#pragma once

#include <cstdint>

namespace kiln {

// splitmix64: a small, fast, portable sequence.
struct SplitMix {
  uint64_t state;
  // The next 64 random bits.
  uint64_t next() {
    uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1), 53 bits.
  double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }
};

}  // namespace kiln
