#include "packer/geobuffer.h"

namespace kiln {

const VertexAttribute* VertexLayout::find(std::string_view semantic) const {
  for (const VertexAttribute& a : attributes)
    if (a.semantic == semantic) return &a;
  return nullptr;
}

}  // namespace kiln
