// Reading input files whole, with errors that quote the path.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace kiln {

// `s` in double quotes, for messages that name a file or a token.
std::string in_quotes(std::string_view s);

// Throws std::runtime_error `"PATH": file does not exist or is not a regular
// file` unless `path` names a regular file (checked before opening, so a
// directory is not read as an empty file).
void require_regular_file(const std::filesystem::path& path);

// The whole content of a regular file. Throws std::runtime_error starting
// with the quoted path when it is missing, not regular, unreadable, or larger
// than `max_bytes`.
std::string read_file_text(const std::filesystem::path& path, uint64_t max_bytes = uint64_t(1)
                                                                                   << 31);

}  // namespace kiln
