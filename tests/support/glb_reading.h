// Reading GLB files back in tests: the JSON chunk as JSON, the BIN chunk as
// bytes, and accessors of plain (non-Draco) float data.
#pragma once

#include <cstdint>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace kiln::test {

struct Glb {
  nlohmann::json json;
  std::vector<uint8_t> bin;
};

// Splits GLB bytes into their JSON and BIN chunks; throws on a malformed file.
inline Glb parse_glb(const std::string& bytes) {
  auto u32 = [&](size_t at) {
    uint32_t v;
    std::memcpy(&v, bytes.data() + at, 4);
    return v;
  };
  if (bytes.size() < 20 || bytes.compare(0, 4, "glTF") != 0 || u32(8) != bytes.size())
    throw std::runtime_error("not a GLB file");
  const uint32_t json_len = u32(12);
  if (u32(16) != 0x4E4F534Au || 20 + size_t(json_len) > bytes.size())
    throw std::runtime_error("bad GLB JSON chunk");
  Glb g;
  g.json = nlohmann::json::parse(bytes.begin() + 20, bytes.begin() + 20 + json_len);
  const size_t bin_at = 20 + size_t(json_len);
  if (bin_at + 8 <= bytes.size()) {
    const uint32_t bin_len = u32(bin_at);
    if (u32(bin_at + 4) != 0x004E4942u || bin_at + 8 + bin_len > bytes.size())
      throw std::runtime_error("bad GLB BIN chunk");
    g.bin.assign(bytes.begin() + bin_at + 8, bytes.begin() + bin_at + 8 + bin_len);
  }
  return g;
}

// The float components of accessor `index` (componentType 5126 only).
inline std::vector<float> read_float_accessor(const Glb& g, int index) {
  const nlohmann::json& a = g.json["accessors"][index];
  if (a.value("componentType", 0) != 5126) throw std::runtime_error("accessor is not float");
  static const std::map<std::string, int> kWidth = {
      {"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4}};
  const int width = kWidth.at(a["type"].get<std::string>());
  const nlohmann::json& view = g.json["bufferViews"][a["bufferView"].get<int>()];
  const size_t stride = view.value("byteStride", size_t(width) * 4);
  const size_t base = view.value("byteOffset", size_t(0)) + a.value("byteOffset", size_t(0));
  std::vector<float> out;
  for (size_t i = 0; i < a["count"].get<size_t>(); ++i)
    for (int c = 0; c < width; ++c) {
      float f;
      std::memcpy(&f, g.bin.data() + base + i * stride + size_t(c) * 4, 4);
      out.push_back(f);
    }
  return out;
}

}  // namespace kiln::test
