// Filtered resizing through OpenImageIO.
#pragma once

#include <string>

#include "baker/texture/texture.h"

namespace kiln {

// OpenImageIO's reconstruction filter names accepted by resize_texture.
inline constexpr const char* kResizeFilters[] = {"box", "triangle", "gaussian", "lanczos3",
                                                 "blackman-harris"};

// True when `name` is one of kResizeFilters.
bool is_resize_filter(const std::string& name);

// A width x height resampling of `src` with ImageBufAlgo::resize and the named
// filter at its default width (in output pixels), the whole image mapped onto
// the whole image. Negative filter lobes are clamped when rounding to 16 bits.
// Throws std::runtime_error when OpenImageIO reports a failure. Sizes >= 1.
Texture resize_texture(const Texture& src, int width, int height, const std::string& filter);

}  // namespace kiln
