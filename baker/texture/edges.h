// What texture ops read beyond a texture's borders: one rule shared by the
// filters (blur, sharpen, normals) and the samplers (transform, distort, ...).
#pragma once

#include <string>

namespace kiln {

enum class Edges {
  wrap,  // the opposite side: keeps tiling textures tiling
  clamp  // the nearest border pixel
};

// Parses "wrap" or "clamp"; false for any other name.
inline bool parse_edges(const std::string& name, Edges& out) {
  if (name == "wrap")
    out = Edges::wrap;
  else if (name == "clamp")
    out = Edges::clamp;
  else
    return false;
  return true;
}

// Maps a pixel index onto [0, len) by the edge rule. len must be >= 1.
inline int edge_index(int i, int len, Edges edges) {
  if (edges == Edges::clamp) return i < 0 ? 0 : (i >= len ? len - 1 : i);
  const int r = i % len;
  return r < 0 ? r + len : r;
}

}  // namespace kiln
