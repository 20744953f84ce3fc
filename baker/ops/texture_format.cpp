// Texture storage: texture.format.
#include <memory>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/texture.h"

namespace kiln {
namespace {

StorageFormat storage_format(const std::string& name) {
  if (name == "rgba8_srgb") return StorageFormat::rgba8_srgb;
  if (name == "rgba8_linear") return StorageFormat::rgba8_linear;
  if (name == "rgba16") return StorageFormat::rgba16;
  if (name == "bc1") return StorageFormat::bc1;
  if (name == "bc3") return StorageFormat::bc3;
  if (name == "bc4") return StorageFormat::bc4;
  if (name == "bc5") return StorageFormat::bc5;
  throw OpError("format", "unknown storage format '" + name + "'");
}

Value run_format(OpContext& ctx) {
  std::shared_ptr<Texture> tex = ctx.take_as<Texture>(0);
  tex->storage.format = storage_format(ctx.param_string("format"));
  tex->storage.mips = ctx.param_bool("mips");
  return tex;
}

OpSpec format_spec() {
  OpSpec s;
  s.name = "texture.format";
  s.version = 1;
  s.doc = "Chooses how packs store the texture (pixel format, mip chain); pixels are unchanged.";
  s.inputs = {InputSpec{"in", ValueType::texture}};
  s.output = ValueType::texture;
  s.params = {
      ParamSpec::Choice(
          "format", {"rgba8_srgb", "rgba8_linear", "rgba16", "bc1", "bc3", "bc4", "bc5"},
          "rgba8_srgb", "Stored format: 8-bit sRGB or linear, 16-bit, or BC1/BC3/BC4/BC5 blocks."),
      ParamSpec::Boolean("mips", true, "Store a box-filtered mip chain down to 1x1."),
  };
  s.run = run_format;
  return s;
}

const OpRegistration format_reg{format_spec()};

}  // namespace
}  // namespace kiln
