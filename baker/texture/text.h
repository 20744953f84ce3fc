// Text rendered into a texture through OpenImageIO (FreeType).
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

#include <glm/glm.hpp>

#include "baker/texture/texture.h"

namespace kiln {

struct TextParams {
  int width = 256;
  int height = 256;
  std::string text = "kiln";
  std::filesystem::path font;      // a TrueType/OpenType file
  int size = 32;                   // font size in pixels
  glm::vec2 position{0.5f, 0.5f};  // centre of the text: x from the left, y from the top, 0..1
  glm::vec4 color{1.0f};           // stored values, drawn by glyph coverage over the background
  glm::vec4 background{0.0f, 0.0f, 0.0f, 1.0f};
};

// A width x height texture of `background` with the text drawn centred at
// `position`; glyphs beyond the borders are cut off. Throws
// std::runtime_error when the font cannot be loaded or the text not rendered.
Texture render_text_texture(const TextParams& p);

}  // namespace kiln
