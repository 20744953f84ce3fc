// JSON parsing that remembers where every value came from, so errors can name
// FILE:LINE:COL. nlohmann-json 3.11 (Debian 12) reports no source positions,
// hence this small parser; it builds ordinary nlohmann::json values.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

#include <nlohmann/json.hpp>

namespace kiln {

struct SourcePos {
  int line = 1;  // 1-based
  int col = 1;   // 1-based, in characters (UTF-8 code points)
};

struct JsonLimits {
  size_t max_bytes = 16u << 20;  // a project file larger than this is refused
  int max_depth = 64;            // deeper nesting is refused (no stack exhaustion)
};

// A parsed JSON text with the position of every value and object key, keyed
// by JSON pointer ("" is the root, "/ops/0/params/seed" a member).
struct JsonDocument {
  std::string file;  // as given to the parser, used in messages
  nlohmann::json value;
  std::unordered_map<std::string, SourcePos> value_pos;
  std::unordered_map<std::string, SourcePos> key_pos;  // members only

  // Position of the value at `pointer`; for a pointer that names no value,
  // the position of its nearest existing ancestor.
  SourcePos at(const std::string& pointer) const;
  // Position of the member's key (for "unknown key" errors), else of its value.
  SourcePos key_at(const std::string& pointer) const;
};

struct JsonSyntaxError {
  SourcePos pos;
  std::string message;
};

// Parses `text` into `out` (out.file is left as set by the caller). Rejects
// duplicate object keys, invalid UTF-8, control characters in strings,
// trailing content, nesting past `limits.max_depth` and texts past
// `limits.max_bytes`. Returns the first syntax error, or nullopt on success.
std::optional<JsonSyntaxError> parse_json(std::string_view text, JsonDocument& out,
                                          const JsonLimits& limits = {});

// Appends one reference token to a JSON pointer, escaping '~' and '/'.
std::string json_pointer_append(const std::string& pointer, std::string_view token);
std::string json_pointer_append(const std::string& pointer, size_t index);

}  // namespace kiln
