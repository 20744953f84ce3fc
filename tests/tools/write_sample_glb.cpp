// Writes the sample documents into the directory given as the only argument,
// for the glTF validator test (tests/CMakeLists.txt): for each stem S,
// S.glb, S-draco.glb, S-quantized.glb, S-draco-quantized.glb and S.gltf with
// its .bin and PNG files.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <span>

#include "formats/gltf/gltf_writer.h"
#include "formats/io/atomic_file.h"
#include "tests/tools/sample_scenes.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: write_sample_glb OUTPUT_DIR\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  try {
    for (const kiln::samples::NamedDocument& d : kiln::samples::all_documents()) {
      const std::string stem = d.stem;
      const struct {
        const char* suffix;
        kiln::GltfWriteOptions options;
      } variants[] = {{"", {}},
                      {"-draco", {.draco = true}},
                      {"-quantized", {.quantize = true}},
                      {"-draco-quantized", {.draco = true, .quantize = true}}};
      for (const auto& v : variants)
        kiln::write_file_atomic(dir / (stem + v.suffix + ".glb"),
                                std::span<const uint8_t>(kiln::build_glb(d.document, v.options)));
      for (const kiln::GltfFile& f : kiln::build_gltf(d.document, stem))
        kiln::write_file_atomic(dir / f.name, std::span<const uint8_t>(f.bytes));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "write_sample_glb: %s\n", e.what());
    return 1;
  }
  return 0;
}
