#include "formats/gltf/glb_summary.h"

#include <limits>
#include <stdexcept>
#include <string>

#include <tiny_gltf.h>

namespace kiln {

namespace {

// Keeps image bytes as they are: a summary only counts images, so decoding
// them would cost time and fail on formats tinygltf cannot decode.
bool keep_image_undecoded(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                          const unsigned char*, int, void*) {
  return true;
}

}  // namespace

nlohmann::json summarize_glb(const std::vector<uint8_t>& bytes) {
  if (bytes.size() > size_t(std::numeric_limits<unsigned int>::max()))
    throw std::runtime_error("GLB: file too large");
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&keep_image_undecoded, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  bool ok = loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(),
                                        static_cast<unsigned int>(bytes.size()));
  if (!ok) throw std::runtime_error("GLB: " + (err.empty() ? std::string("cannot parse") : err));

  uint64_t primitives = 0, vertices = 0, triangles = 0, lines = 0;
  for (const tinygltf::Mesh& mesh : model.meshes) {
    for (const tinygltf::Primitive& prim : mesh.primitives) {
      ++primitives;
      uint64_t count = 0;
      auto pos = prim.attributes.find("POSITION");
      if (pos != prim.attributes.end() && pos->second >= 0 &&
          size_t(pos->second) < model.accessors.size())
        count = model.accessors[size_t(pos->second)].count;
      vertices += count;
      uint64_t elements = count;  // indices, or vertices when there are none
      if (prim.indices >= 0 && size_t(prim.indices) < model.accessors.size())
        elements = model.accessors[size_t(prim.indices)].count;
      // mode -1 is tinygltf's "absent", which glTF defines as triangles.
      if (prim.mode == TINYGLTF_MODE_TRIANGLES || prim.mode == -1) triangles += elements / 3;
      if (prim.mode == TINYGLTF_MODE_LINE) lines += elements / 2;
    }
  }
  nlohmann::json materials = nlohmann::json::array();
  for (const tinygltf::Material& m : model.materials) materials.push_back(m.name);

  return {{"meshes", model.meshes.size()},
          {"primitives", primitives},
          {"vertices", vertices},
          {"triangles", triangles},
          {"lines", lines},
          {"materials", std::move(materials)},
          {"images", model.images.size()},
          {"bytes", bytes.size()},
          {"generator", model.asset.generator}};
}

}  // namespace kiln
