// The exports stage: what each export turns into before anything is
// encoded into the pack or written.
#pragma once

#include <cstddef>

#include "baker/bake/bake_run.h"

namespace kiln {

// Builds export `i` into run.outputs[i] from run.root_values: a mesh export's
// GeoBuffers (its program) and encoded preview mesh, from the cache when
// nothing it reads changed, and its preview files; a texture export's PNG.
// Safe for different exports at once; a failure goes to outputs[i].error.
void build_export(BakeRun& run, size_t i);

// After every export is built: their errors and warnings into the
// diagnostics, in export order. Returns false when one failed.
bool check_built_exports(BakeRun& run);

// The preview files of a document named `stem`: the .glb, then with
// BakeOptions::gltf_files the .gltf and the files it references.
std::vector<GltfFile> preview_files(const GltfDocument& doc, const std::string& stem,
                                    const BakeOptions& opts);

// The PNGs of every texture `materials` use, for a preview of them.
PreviewImages preview_images(PngCache& pngs, const std::vector<const Material*>& materials);

}  // namespace kiln
