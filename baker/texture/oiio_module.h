// The functions that need OpenImageIO, loaded on first use from the module
// libkiln_oiio.so (built from baker/oiio/).
//
// Why a module: OpenImageIO and the ~260 shared libraries it depends on take
// ~0.2 s to load and initialise, at every start of any program linked with
// them. Most kiln runs (`kiln --version`, `check`, cached bakes, bakes without
// image imports, resizes or text) never call into it, so the kiln binary does
// not link it: the first texture.import, texture.resize or texture.text of a
// process dlopen()s the module instead (docs/performance.md, "Start-up").
// Keep OpenImageIO, and anything else heavy, out of kiln_core's links.
//
// kiln looks for the module next to its own executable (the build tree:
// build/kiln and build/libkiln_oiio.so), then in ../lib/kiln/ from there (an
// installed kiln: <prefix>/bin/kiln and <prefix>/lib/kiln/libkiln_oiio.so).
// Programs that link baker/oiio's objects themselves (the tests) use those
// and load nothing.
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "baker/texture/texture.h"
#include "formats/io/limits.h"

namespace kiln {

struct TextParams;

// What the module hands kiln. Both sides are built from the same sources by
// the same compiler; the sizes guard against a module from another build.
struct OiioModuleApi {
  const char* abi;  // kOiioModuleAbi
  uint32_t sizeof_texture, sizeof_limits, sizeof_text_params, sizeof_string;
  Texture (*import_image)(const std::filesystem::path& path, const Limits& limits);
  Texture (*resize_texture)(const Texture& src, int width, int height, const std::string& filter);
  Texture (*render_text_texture)(const TextParams& p);
  const char* openimageio_version;
};

// Bump when OiioModuleApi or the meaning of its functions changes.
inline constexpr const char* kOiioModuleAbi = "kiln oiio module 1";
inline constexpr const char* kOiioModuleFile = "libkiln_oiio.so";
// The module's one exported symbol: extern "C" const OiioModuleApi* kiln_oiio_module_api().
inline constexpr const char* kOiioModuleSymbol = "kiln_oiio_module_api";

// The module could not be found or loaded; the message names the files tried.
class OiioModuleError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The module's functions, loaded by the first call (thread-safe); later calls
// return the same table or throw the same error.
const OiioModuleApi& oiio_module();

}  // namespace kiln
