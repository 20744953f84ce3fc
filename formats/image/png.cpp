#include "formats/image/png.h"

#include <limits>
#include <span>
#include <stdexcept>
#include <string>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "formats/io/atomic_file.h"

namespace kiln {

std::vector<uint8_t> encode_png_rgba8(const uint16_t* rgba16, int width, int height) {
  if (width <= 0 || height <= 0)
    throw std::runtime_error("PNG encode: invalid size " + std::to_string(width) + "x" +
                             std::to_string(height));
  if (rgba16 == nullptr) throw std::runtime_error("PNG encode: no pixels");
  const size_t count = size_t(width) * size_t(height) * 4;
  if (count / 4 / size_t(width) != size_t(height) ||
      count > size_t(std::numeric_limits<int32_t>::max()))
    throw std::runtime_error("PNG encode: image too large");

  // Round to nearest here rather than letting OIIO convert, so the 8-bit
  // values are fixed by kiln and not by the OIIO version's conversion rules.
  std::vector<uint8_t> rgba8(count);
  for (size_t i = 0; i < count; ++i)
    rgba8[i] = uint8_t((uint32_t(rgba16[i]) * 255u + 32767u) / 65535u);

  std::vector<unsigned char> out;
  OIIO::Filesystem::IOVecOutput proxy(out);
  // The name only selects the plugin; the bytes go to the proxy.
  auto writer = OIIO::ImageOutput::create("png", &proxy);
  if (!writer)
    throw std::runtime_error("PNG encode: OpenImageIO has no PNG writer: " + OIIO::geterror());

  // A fresh spec carries no metadata, so the PNG holds no time stamp or other
  // varying text chunk: the bytes depend only on the pixels (and on zlib).
  OIIO::ImageSpec spec(width, height, 4, OIIO::TypeDesc::UINT8);
  // Our pixels are straight (unassociated) alpha, as PNG stores them. Without
  // this OIIO assumes premultiplied input and divides colour by alpha.
  spec.attribute("oiio:UnassociatedAlpha", 1);
  // OIIO 2.4 documents the "oiio:ioproxy" spec attribute as the way to hand
  // open() a proxy (on input, open() with a spec lacking it drops the proxy
  // given to create()), so it is named here as well as in create().
  OIIO::Filesystem::IOProxy* proxy_ptr = &proxy;
  spec.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy_ptr);
  if (!writer->open("memory.png", spec))
    throw std::runtime_error("PNG encode: " + writer->geterror());
  if (!writer->write_image(OIIO::TypeDesc::UINT8, rgba8.data())) {
    std::string why = writer->geterror();
    writer->close();
    throw std::runtime_error("PNG encode: " + why);
  }
  if (!writer->close()) throw std::runtime_error("PNG encode: " + writer->geterror());
  return std::vector<uint8_t>(out.begin(), out.end());
}

std::string png_encoding_version() {
  // Bump the number whenever encode_png_rgba8 changes what it writes.
  return std::string("kiln png 1, OpenImageIO ") + OIIO_VERSION_STRING;
}

void write_png_rgba8(const std::filesystem::path& path, const uint16_t* rgba16, int width,
                     int height) {
  std::vector<uint8_t> png;
  try {
    png = encode_png_rgba8(rgba16, width, height);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path.string() + ": " + e.what());
  }
  write_file_atomic(path, std::span<const uint8_t>(png));
}

}  // namespace kiln
