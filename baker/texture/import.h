// Image files read into textures through OpenImageIO.
#pragma once

#include <filesystem>
#include <stdexcept>

#include "baker/texture/texture.h"

namespace kiln {

// Reads the first image of any file OpenImageIO reads, converted to RGBA16:
// one channel is grey (copied to RGB), two are grey and alpha, three have
// alpha 1; channels past four are dropped. Alpha is read unassociated, as
// stored. Throws std::runtime_error naming the path when the file is missing,
// unreadable, or wider or taller than kMaxTextureSide (checked before any pixel
// is read).
Texture import_image(const std::filesystem::path& path);

}  // namespace kiln
