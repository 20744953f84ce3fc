#include "baker/oiio/oiio.h"

#include <stdexcept>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

namespace kiln::oiio {

Texture resize_texture(const Texture& src, int width, int height, const std::string& filter) {
  Texture out(width, height);
  if (src.width <= 0 || src.height <= 0) return out;
  const OIIO::ImageSpec src_spec(src.width, src.height, 4, OIIO::TypeDesc::UINT16);
  const OIIO::ImageSpec out_spec(width, height, 4, OIIO::TypeDesc::UINT16);
  // ImageBuf wraps only mutable memory; resize reads the source and never writes it.
  const OIIO::ImageBuf in(src_spec, const_cast<uint16_t*>(src.rgba.data()));
  OIIO::ImageBuf dst(out_spec, out.rgba.data());
  if (!OIIO::ImageBufAlgo::resize(dst, in, filter)) {
    std::string message = "resize failed: ";
    message += dst.geterror();
    throw std::runtime_error(message);
  }
  return out;
}

}  // namespace kiln::oiio
