#include "baker/texture/oiio_module.h"

#include <dlfcn.h>

#include <cstring>
#include <mutex>
#include <string>
#include <system_error>
#include <vector>

#include "baker/texture/text.h"

// Defined by baker/oiio/module.cpp. Weak: in the kiln binary nothing defines
// it and it is null, so the module is loaded; programs that link the module's
// objects directly (the tests) get theirs.
extern "C" const kiln::OiioModuleApi* kiln_oiio_module_api() __attribute__((weak));

namespace kiln {
namespace {

struct Loaded {
  const OiioModuleApi* api = nullptr;
  std::string error;
};

// Where the module may be: next to the executable, then <prefix>/lib/kiln/.
std::vector<std::filesystem::path> candidates() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const std::filesystem::path dir = exe.parent_path();
  return {dir / kOiioModuleFile, dir.parent_path() / "lib" / "kiln" / kOiioModuleFile};
}

std::string check(const OiioModuleApi* api) {
  if (!api) return "it returned no function table";
  if (std::strcmp(api->abi, kOiioModuleAbi) != 0 || api->sizeof_texture != sizeof(Texture) ||
      api->sizeof_limits != sizeof(Limits) || api->sizeof_text_params != sizeof(TextParams) ||
      api->sizeof_string != sizeof(std::string))
    return std::string("it is from another build of kiln (\"") + api->abi + "\", want \"" +
           kOiioModuleAbi + "\"); rebuild it with this kiln";
  return {};
}

Loaded load() {
  Loaded l;
  if (&kiln_oiio_module_api != nullptr) {
    l.api = kiln_oiio_module_api();
    l.error = check(l.api);
    if (!l.error.empty()) l.api = nullptr;
    return l;
  }
  std::string tried;
  std::error_code ec;
  for (const std::filesystem::path& path : candidates()) {
    if (!std::filesystem::exists(path, ec)) {
      tried += "\n  " + path.string() + ": no such file";
      continue;
    }
    // RTLD_LOCAL: OpenImageIO's symbols stay the module's own.
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = dlerror();
      tried += "\n  " + path.string() + ": " + (why ? why : "dlopen failed");
      continue;
    }
    using Entry = const OiioModuleApi* (*)();
    auto entry = reinterpret_cast<Entry>(dlsym(handle, kOiioModuleSymbol));
    std::string why = entry ? check(entry()) : std::string("it has no ") + kOiioModuleSymbol;
    if (why.empty()) {
      l.api = entry();
      return l;  // never unloaded: its functions are used until the process ends
    }
    dlclose(handle);
    tried += "\n  " + path.string() + ": " + why;
  }
  if (tried.empty()) tried = "\n  (cannot read /proc/self/exe to find kiln's folder)";
  l.error = std::string("kiln loads its OpenImageIO module ") + kOiioModuleFile +
            " on first use (for texture.import, texture.resize and texture.text) and could not:" + tried +
            "\nIt is built with kiln (cmake --build build --target kiln) and installed beside it "
            "(cmake --install); see docs/performance.md, \"Start-up\".";
  return l;
}

}  // namespace

const OiioModuleApi& oiio_module() {
  static const Loaded loaded = load();
  if (!loaded.api) throw OiioModuleError(loaded.error);
  return *loaded.api;
}

}  // namespace kiln
