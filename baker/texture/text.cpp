#include "baker/texture/text.h"

#include "baker/texture/oiio_module.h"

namespace kiln {

// OpenImageIO (FreeType) draws the text, in the module loaded on first use
// (baker/texture/oiio_module.h); the code is in baker/oiio/text.cpp.
Texture render_text_texture(const TextParams& p) {
  return oiio_module().render_text_texture(p);
}

}  // namespace kiln
