// Writes the sample scenes as GLB files into the directory given as the only
// argument, for the glTF validator test (tests/CMakeLists.txt).
#include <cstdio>
#include <exception>
#include <filesystem>

#include "formats/gltf/glb_writer.h"
#include "tests/tools/sample_scenes.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: write_sample_glb OUTPUT_DIR\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  try {
    kiln::write_glb(dir / "cube.glb", kiln::samples::textured_cube());
    kiln::write_glb(dir / "mixed.glb", kiln::samples::mixed_scene());
    kiln::write_glb(dir / "empty.glb", kiln::GltfScene{});
  } catch (const std::exception& e) {
    std::fprintf(stderr, "write_sample_glb: %s\n", e.what());
    return 1;
  }
  return 0;
}
