// PNGs of a bake's textures by content hash: each encoded once a bake
// however many exports, materials and previews show it, and kept in the
// store (kind "png") for later bakes.
#pragma once

#include <cstdint>
#include <vector>

#include "baker/graph/hash.h"
#include "baker/texture/texture.h"
#include "formats/io/once_map.h"

namespace kiln {

class CacheStore;

class PngCache {
 public:
  explicit PngCache(CacheStore* store) : store_(store) {}

  // The PNG of `texture`, whose content hash is `hash`. Safe from several
  // threads; a second caller of one hash waits for the first's encode.
  const std::vector<uint8_t>& get(const Hash128& hash, const Texture& texture);

 private:
  CacheStore* store_;
  OnceMap<Hash128, std::vector<uint8_t>> pngs_;
};

}  // namespace kiln
