#include "baker/bake/png_cache.h"

#include "baker/cache/cache_store.h"
#include "formats/image/png.h"

namespace kiln {

const std::vector<uint8_t>& PngCache::get(const Hash128& hash, const Texture& t) {
  Entry* e;
  {
    std::lock_guard lock(mutex_);
    std::unique_ptr<Entry>& slot = entries_[hash];
    if (!slot) slot = std::make_unique<Entry>();
    e = slot.get();
  }
  std::call_once(e->once, [&] {
    // Keyed by the content and the encoder's version: PNG encoding is a good
    // part of a re-bake's time when only a few textures changed.
    Hasher h;
    h.add("png");
    h.add(png_encoding_version());
    h.add(hash);
    const Hash128 key = h.finish();
    if (store_)
      if (std::optional<std::vector<uint8_t>> png = store_->get("png", key)) {
        e->png = std::move(*png);
        return;
      }
    e->png = encode_png_rgba8(t.rgba.data(), t.width, t.height);
    if (store_) store_->put("png", key, e->png);
  });
  return e->png;
}

}  // namespace kiln
