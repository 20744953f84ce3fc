// Files answered over HTTP by `kiln view` and `kiln serve`: media types, the
// names a request may use, and whole-file answers.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <httplib.h>

namespace kiln {

// The media type of a file by its extension (case-insensitive);
// application/octet-stream for one kiln does not know.
const char* content_type(const std::filesystem::path& p);

// One file name as a request gives it: never a path, a way up or a hidden
// file, so that nothing outside the served folder can be named.
bool plain_name(const std::string& name);

// A regular file directly in `dir`, named by a plain name. Symbolic links
// are refused: one could lead out of the folder.
std::optional<std::filesystem::path> file_in(const std::filesystem::path& dir,
                                             const std::string& name);

// Answers with the whole file at `p`, read now, with its media type. A
// content provider of known length is what keeps httplib from compressing
// the answer (packs and PNGs are compressed already; Brotli takes seconds
// over three.js). Returns false, leaving `res` alone, when it cannot be read.
bool send_file(const std::filesystem::path& p, httplib::Response& res);

}  // namespace kiln
