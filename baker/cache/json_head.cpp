#include "baker/cache/json_head.h"

namespace kiln {

std::vector<uint8_t> begin_json_headed(const nlohmann::json& head, size_t reserve_rest) {
  const std::string text = head.dump();
  std::vector<uint8_t> out;
  out.reserve(8 + text.size() + reserve_rest);
  for (int i = 0; i < 8; ++i) out.push_back(uint8_t(uint64_t(text.size()) >> (8 * i)));
  out.insert(out.end(), text.begin(), text.end());
  return out;
}

std::optional<JsonHeaded> split_json_headed(std::span<const uint8_t> bytes, std::string& why) {
  if (bytes.size() < 8) {
    why = "shorter than its header";
    return std::nullopt;
  }
  uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= uint64_t(bytes[size_t(i)]) << (8 * i);
  if (n > bytes.size() - 8) {
    why = "its table runs past the end";
    return std::nullopt;
  }
  JsonHeaded h;
  h.head = nlohmann::json::parse(bytes.begin() + 8, bytes.begin() + 8 + long(n), nullptr, false);
  if (h.head.is_discarded()) {
    why = "its table is not JSON";
    return std::nullopt;
  }
  h.rest = bytes.subspan(8 + n);
  return h;
}

}  // namespace kiln
