#include "baker/bake/png_cache.h"

#include "baker/cache/cache_store.h"
#include "formats/image/png.h"

namespace kiln {

const std::vector<uint8_t>& PngCache::get(const Hash128& hash, const Texture& t) {
  return pngs_.get(hash, [&] {
    // Keyed by the content and the encoder's version: PNG encoding is a good
    // part of a re-bake's time when only a few textures changed.
    Hasher h;
    h.add("png");
    h.add(png_encoding_version());
    h.add(hash);
    const Hash128 key = h.finish();
    if (store_)
      if (std::optional<std::vector<uint8_t>> png = store_->get("png", key)) return std::move(*png);
    std::vector<uint8_t> png = encode_png_rgba8(t.rgba.data(), t.width, t.height);
    if (store_) store_->put("png", key, png);
    return png;
  });
}

}  // namespace kiln
