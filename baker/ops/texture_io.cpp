// Textures from outside the graph: texture.text and texture.import.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/ops/texture_params.h"
#include "baker/texture/import.h"
#include "baker/texture/oiio_module.h"
#include "baker/texture/text.h"

namespace kiln {
namespace {

// From Debian's fonts-dejavu-core; an absolute path, since a file parameter's
// default must exist wherever the project file is.
constexpr const char* kDefaultFont = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

Value run_text(OpContext& ctx) {
  TextParams p;
  p.width = texture_side(ctx, "width");
  p.height = texture_side(ctx, "height");
  p.text = ctx.param_string("text");
  p.font = ctx.param_file("font");
  p.size = ctx.param_int("size");
  p.position = ctx.param_vec2("position");
  p.color = ctx.param_color("color");
  p.background = ctx.param_color("background");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(p.font, ec))
    throw OpError("font", "font file \"" + p.font.string() + "\" does not exist");
  // FreeType reads the whole file: a size cap like any other import's.
  const uintmax_t font_bytes = std::filesystem::file_size(p.font, ec);
  if (!ec && font_bytes > ctx.limits().max_import_bytes) {
    std::string msg = "font file \"";
    msg += p.font.string();
    msg += "\" is ";
    msg += std::to_string(font_bytes);
    msg += " bytes, over the limit of ";
    msg += std::to_string(ctx.limits().max_import_bytes);
    msg += " bytes; --max-import-bytes raises it";
    throw OpError("font", msg);
  }
  try {
    return std::make_shared<Texture>(render_text_texture(p));
  } catch (const OiioModuleError&) {
    throw;  // not about the font
  } catch (const std::runtime_error& e) {
    std::string msg = "cannot render with font \"" + p.font.string();
    msg += "\": ";
    msg += e.what();
    throw OpError("font", msg);
  }
}

OpSpec text_spec() {
  OpSpec s;
  s.name = "texture.text";
  s.version = 1;
  s.doc = "A line of text in a TrueType/OpenType font over a background colour.";
  s.output = ValueType::texture;
  s.params = {
      side_spec("width", 256, 1, "Width in pixels."),
      side_spec("height", 256, 1, "Height in pixels."),
      ParamSpec::Text("text", "kiln", "The text (UTF-8), on one line."),
      ParamSpec::Path("font", kDefaultFont,
                      "Font file, relative to the project file (default: DejaVu Sans)."),
      ParamSpec::Integer("size", 32, 1, 4096, "Font size in pixels."),
      ParamSpec::Vector2("position", {0.5f, 0.5f}, 0.0, 1.0,
                         "Centre of the text: x from the left, y from the top, in 0..1."),
      ParamSpec::Rgba("color", glm::vec4(1.0f), "Text colour (sRGB), blended by glyph coverage."),
      ParamSpec::Rgba("background", glm::vec4(0.0f, 0.0f, 0.0f, 1.0f), "Background colour (sRGB)."),
  };
  s.run = run_text;
  s.estimate = texture_estimate;
  return s;
}

Value run_import(OpContext& ctx) {
  const std::filesystem::path file = ctx.param_file("file");
  try {
    return std::make_shared<Texture>(import_image(file, ctx.limits()));
  } catch (const OiioModuleError&) {
    throw;  // not about the file
  } catch (const std::runtime_error& e) {
    throw OpError("file", e.what());
  }
}

OpSpec import_spec() {
  OpSpec s;
  s.name = "texture.import";
  s.version = 1;
  s.doc = "Reads an image file (any format OpenImageIO reads) as an RGBA16 texture.";
  s.output = ValueType::texture;
  s.params = {
      ParamSpec::Path("file", "texture.png",
                      "Image file relative to the project file; grey becomes RGB, no alpha 1."),
  };
  s.run = run_import;
  return s;
}

const OpRegistration text_reg{text_spec()};
const OpRegistration import_reg{import_spec()};

}  // namespace
}  // namespace kiln
