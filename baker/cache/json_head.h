// Cache entries that start with a JSON table: a u64 little-endian length,
// the JSON text, then whatever the table describes.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace kiln {

// The entry's first bytes for `head`; the caller appends the rest.
std::vector<uint8_t> begin_json_headed(const nlohmann::json& head, size_t reserve_rest = 0);

// The table of an entry and the bytes after it, or nullopt with `why` when
// the bytes do not start with one.
struct JsonHeaded {
  nlohmann::json head;
  std::span<const uint8_t> rest;
};
std::optional<JsonHeaded> split_json_headed(std::span<const uint8_t> bytes, std::string& why);

}  // namespace kiln
