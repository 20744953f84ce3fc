#include "baker/texture/import.h"

#include "baker/texture/oiio_module.h"

namespace kiln {

// OpenImageIO does the reading, in the module loaded on first use
// (baker/texture/oiio_module.h); the code is in baker/oiio/import.cpp.
Texture import_image(const std::filesystem::path& path, const Limits& limits) {
  return oiio_module().import_image(path, limits);
}

}  // namespace kiln
