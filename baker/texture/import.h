// Image files read into textures through OpenImageIO.
#pragma once

#include <filesystem>
#include <stdexcept>

#include "baker/texture/texture.h"
#include "formats/io/limits.h"

namespace kiln {

// Reads the first image of any file OpenImageIO reads, converted to RGBA16:
// one channel is grey (copied to RGB), two are grey and alpha, three have
// alpha 1; channels past four are dropped. Alpha is read unassociated, as
// stored. Throws std::runtime_error naming the path when the file is missing,
// unreadable, larger than limits.max_import_bytes (checked before it is
// opened) or wider or taller than limits.max_texture_side (checked from the
// header, before any pixel buffer is allocated).
Texture import_image(const std::filesystem::path& path, const Limits& limits = {});

}  // namespace kiln
