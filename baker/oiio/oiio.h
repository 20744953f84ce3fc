// kiln's uses of OpenImageIO: built only into the module libkiln_oiio.so
// (which kiln loads on first use, see baker/texture/oiio_module.h) and into
// programs that link these objects directly (the tests). Nothing else may
// include OpenImageIO: it would come back into every kiln start.
//
// Each function is the one of the same name in namespace kiln (declared in
// baker/texture/{import,resize,text}.h, documented there).
#pragma once

#include <filesystem>
#include <string>

#include "baker/texture/import.h"
#include "baker/texture/resize.h"
#include "baker/texture/text.h"

namespace kiln::oiio {

Texture import_image(const std::filesystem::path& path, const Limits& limits);
Texture resize_texture(const Texture& src, int width, int height, const std::string& filter);
Texture render_text_texture(const TextParams& p);

}  // namespace kiln::oiio
