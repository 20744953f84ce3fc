#include "formats/gltf/glb_summary.h"

#include <cstring>
#include <stdexcept>
#include <string>

namespace kiln {

namespace {

[[noreturn]] void fail(const std::string& why) {
  throw std::runtime_error("GLB: " + why);
}

uint32_t u32_at(const std::vector<uint8_t>& b, size_t at) {
  uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;  // glTF is little-endian, as every machine kiln builds for
}

// The count of accessor `index`, checked against the document.
uint64_t accessor_count(const nlohmann::json& doc, const nlohmann::json& index) {
  const nlohmann::json& accessors = doc.value("accessors", nlohmann::json::array());
  if (!index.is_number_unsigned() || index.get<size_t>() >= accessors.size())
    fail("accessor " + index.dump() + " does not exist");
  const nlohmann::json& count = accessors[index.get<size_t>()].value("count", nlohmann::json());
  if (!count.is_number_unsigned()) fail("accessor " + index.dump() + " has no count");
  return count.get<uint64_t>();
}

}  // namespace

// Read from the JSON chunk alone rather than through tinygltf, whose Debian
// build has no Draco and rejects the bufferView-less accessors of Draco
// previews; counts are all in the accessors, and no data needs decoding.
nlohmann::json summarize_glb(const std::vector<uint8_t>& bytes) {
  if (bytes.size() < 20 || std::memcmp(bytes.data(), "glTF", 4) != 0)
    fail("not a binary glTF file (no glTF magic)");
  if (u32_at(bytes, 4) != 2) fail("version " + std::to_string(u32_at(bytes, 4)) + ", not 2");
  if (u32_at(bytes, 8) != bytes.size())
    fail("header says " + std::to_string(u32_at(bytes, 8)) + " bytes, the file has " +
         std::to_string(bytes.size()) + " (truncated?)");
  const size_t json_len = u32_at(bytes, 12);
  if (u32_at(bytes, 16) != 0x4E4F534Au || 20 + json_len > bytes.size())
    fail("the first chunk is not a whole JSON chunk");
  nlohmann::json doc =
      nlohmann::json::parse(bytes.begin() + 20, bytes.begin() + 20 + json_len, nullptr, false);
  if (doc.is_discarded() || !doc.is_object()) fail("the JSON chunk is not a JSON object");
  if (!doc.contains("asset") || !doc["asset"].is_object()) fail("no asset object");

  uint64_t primitives = 0, vertices = 0, triangles = 0, lines = 0;
  for (const nlohmann::json& mesh : doc.value("meshes", nlohmann::json::array())) {
    for (const nlohmann::json& prim : mesh.value("primitives", nlohmann::json::array())) {
      ++primitives;
      const nlohmann::json& attributes = prim.value("attributes", nlohmann::json::object());
      const uint64_t count =
          attributes.contains("POSITION") ? accessor_count(doc, attributes["POSITION"]) : 0;
      vertices += count;
      // Without indices, the vertices are drawn in order.
      const uint64_t elements =
          prim.contains("indices") ? accessor_count(doc, prim["indices"]) : count;
      const int mode = prim.value("mode", 4);  // glTF's default: triangles
      if (mode == 4) triangles += elements / 3;
      if (mode == 1) lines += elements / 2;
    }
  }
  nlohmann::json materials = nlohmann::json::array();
  for (const nlohmann::json& m : doc.value("materials", nlohmann::json::array()))
    materials.push_back(m.value("name", ""));

  return {{"meshes", doc.value("meshes", nlohmann::json::array()).size()},
          {"primitives", primitives},
          {"vertices", vertices},
          {"triangles", triangles},
          {"lines", lines},
          {"materials", std::move(materials)},
          {"images", doc.value("images", nlohmann::json::array()).size()},
          {"bytes", bytes.size()},
          {"generator", doc["asset"].value("generator", "")}};
}

}  // namespace kiln
