// Turns an export's GeoBuffers and materials into a glTF preview scene.
#pragma once

#include <string>
#include <vector>

#include "baker/material/material.h"
#include "formats/gltf/gltf_writer.h"
#include "packer/geobuffer.h"

namespace kiln {

// One primitive per GeoBuffer, one glTF material per material slot used, and
// one PNG image per distinct texture (by content hash). Slots without a
// material get none (glTF's default material). Attributes are read back from
// the interleaved vertex bytes, so the preview shows exactly what the pack holds.
GltfDocument preview_scene(const std::string& name, const std::vector<GeoBuffer>& geobuffers,
                           const std::vector<const Material*>& materials);

}  // namespace kiln
