// The entry point of libkiln_oiio.so: the table of kiln's OpenImageIO
// functions that baker/texture/oiio_module.cpp looks up.
#include <OpenImageIO/oiioversion.h>

#include "baker/oiio/oiio.h"
#include "baker/texture/oiio_module.h"

extern "C" __attribute__((visibility("default"))) const kiln::OiioModuleApi*
kiln_oiio_module_api() {
  static const kiln::OiioModuleApi api{
      kiln::kOiioModuleAbi,
      sizeof(kiln::Texture),
      sizeof(kiln::Limits),
      sizeof(kiln::TextParams),
      sizeof(std::string),
      &kiln::oiio::import_image,
      &kiln::oiio::resize_texture,
      &kiln::oiio::render_text_texture,
      OIIO_VERSION_STRING,
  };
  return &api;
}
