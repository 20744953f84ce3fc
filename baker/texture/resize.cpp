#include "baker/texture/resize.h"

#include <algorithm>
#include <iterator>

#include "baker/texture/oiio_module.h"

namespace kiln {

bool is_resize_filter(const std::string& name) {
  return std::find(std::begin(kResizeFilters), std::end(kResizeFilters), name) !=
         std::end(kResizeFilters);
}

// OpenImageIO does the resampling, in the module loaded on first use
// (baker/texture/oiio_module.h); the code is in baker/oiio/resize.cpp.
Texture resize_texture(const Texture& src, int width, int height, const std::string& filter) {
  return oiio_module().resize_texture(src, width, height, filter);
}

}  // namespace kiln
