#include "baker/oiio/oiio.h"

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>

namespace kiln::oiio {
namespace {

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what) {
  std::string msg = "cannot import \"";
  msg += path.string();
  msg += "\": ";
  msg += what;
  throw std::runtime_error(msg);
}

}  // namespace

Texture import_image(const std::filesystem::path& path, const Limits& limits) {
  namespace OIIO = OIIO_NAMESPACE;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) fail(path, "file does not exist");
  if (!std::filesystem::is_regular_file(path, ec)) fail(path, "not a regular file");
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) fail(path, "cannot read its size: " + ec.message());
  if (size > limits.max_import_bytes) {
    std::string msg = "the file is ";
    msg += std::to_string(size);
    msg += " bytes, over the limit of ";
    msg += std::to_string(limits.max_import_bytes);
    msg += " bytes; --max-import-bytes raises it";
    fail(path, msg);
  }
  // Without this the PNG and TIFF readers premultiply colour by alpha.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path.string(), &config);
  if (!in) {
    std::string err = OIIO::geterror();
    fail(path, err.empty() ? "not a readable image" : err);
  }
  const OIIO::ImageSpec& spec = in->spec();
  const int w = spec.width, h = spec.height, nc = spec.nchannels;
  if (w <= 0 || h <= 0 || nc <= 0) fail(path, "the image is empty");
  if (w > limits.max_texture_side || h > limits.max_texture_side) {
    std::string msg = "the header says ";
    msg += std::to_string(w);
    msg += "x";
    msg += std::to_string(h);
    msg += ", over the limit of ";
    msg += std::to_string(limits.max_texture_side);
    msg += " texels per side; --max-texture-side raises it";
    fail(path, msg);
  }
  const int used = std::min(nc, 4);
  std::vector<uint16_t> px(size_t(w) * size_t(h) * size_t(used));
  if (!in->read_image(0, 0, 0, used, OIIO::TypeDesc::UINT16, px.data())) {
    std::string err = in->geterror();
    fail(path, err.empty() ? "reading the pixels failed" : err);
  }
  Texture out(w, h);
  for (size_t i = 0; i < size_t(w) * size_t(h); ++i) {
    const uint16_t* s = &px[i * size_t(used)];
    uint16_t* d = &out.rgba[i * 4];
    if (used <= 2) {
      d[0] = d[1] = d[2] = s[0];
      d[3] = used == 2 ? s[1] : 65535;
    } else {
      d[0] = s[0];
      d[1] = s[1];
      d[2] = s[2];
      d[3] = used == 4 ? s[3] : 65535;
    }
  }
  return out;
}

}  // namespace kiln::oiio
