#include "packer/geobuffer.h"

namespace kiln {

uint32_t vertex_format_size(VertexFormat format) {
  switch (format) {
    case VertexFormat::Float32x2:
      return 8;
    case VertexFormat::Float32x3:
      return 12;
    case VertexFormat::Float32x4:
      return 16;
    case VertexFormat::Float32x1:
      return 4;
    case VertexFormat::Float16x2:
      return 4;
    case VertexFormat::Float16x4:
      return 8;
    case VertexFormat::Unorm16x4:
      return 8;
    case VertexFormat::Snorm16x2:
      return 4;
    case VertexFormat::Snorm8x4:
      return 4;
    case VertexFormat::Unorm8x4:
      return 4;
    case VertexFormat::Uint32x1:
      return 4;
    case VertexFormat::Uint32x4:
      return 16;
  }
  return 0;
}

const VertexAttribute* VertexLayout::find(std::string_view semantic) const {
  for (const VertexAttribute& a : attributes)
    if (a.semantic == semantic) return &a;
  return nullptr;
}

}  // namespace kiln
