#include "baker/oiio/oiio.h"

#include <cmath>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

namespace kiln::oiio {

Texture render_text_texture(const TextParams& p) {
  namespace OIIO = OIIO_NAMESPACE;
  OIIO::ImageSpec spec(p.width, p.height, 4, OIIO::TypeDesc::FLOAT);
  OIIO::ImageBuf buf(spec);
  const float bg[4] = {p.background.r, p.background.g, p.background.b, p.background.a};
  OIIO::ImageBufAlgo::fill(buf, bg);
  const float fg[4] = {p.color.r, p.color.g, p.color.b, p.color.a};
  const int x = int(std::lround(double(p.position.x) * p.width));
  const int y = int(std::lround(double(p.position.y) * p.height));
  // One thread: the glyphs are few, and the result must not depend on scheduling.
  if (!p.text.empty() &&
      !OIIO::ImageBufAlgo::render_text(buf, x, y, p.text, p.size, p.font.string(), fg,
                                       OIIO::ImageBufAlgo::TextAlignX::Center,
                                       OIIO::ImageBufAlgo::TextAlignY::Center, 0, {}, 1)) {
    std::string err = buf.geterror();
    if (err.empty()) err = "text rendering failed";
    throw std::runtime_error(err);
  }
  Texture out(p.width, p.height);
  std::vector<float> px(size_t(p.width) * size_t(p.height) * 4);
  buf.get_pixels(OIIO::ROI(0, p.width, 0, p.height, 0, 1, 0, 4), OIIO::TypeDesc::FLOAT, px.data());
  for (size_t i = 0; i < px.size(); ++i) out.rgba[i] = to_unorm16(px[i]);
  return out;
}

}  // namespace kiln::oiio
