#include <memory>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "support/op_harness.h"

namespace {

using kiln::Material;
using kiln::Texture;
using kiln::test::TestInputs;

const kiln::OpSpec& material_spec() {
  const kiln::OpSpec* spec = kiln::Registry::global().find("material");
  if (!spec) throw std::runtime_error("material op not registered");
  return *spec;
}

std::shared_ptr<Material> run_material(TestInputs& inputs, const nlohmann::json& overrides,
                                       const std::string& id = "mat") {
  return std::get<std::shared_ptr<Material>>(kiln::test::run_op("material", overrides, inputs, id));
}

TEST(MaterialOp, SpecDeclaresOptionalTextureInputs) {
  const kiln::OpSpec& spec = material_spec();
  EXPECT_EQ(spec.version, 3);
  EXPECT_EQ(spec.output, kiln::ValueType::material);
  std::vector<std::string> names;
  for (const kiln::InputSpec& in : spec.inputs) {
    names.push_back(in.name);
    EXPECT_TRUE(in.optional) << in.name;
    EXPECT_FALSE(in.variadic) << in.name;
    EXPECT_EQ(in.type, kiln::ValueType::texture) << in.name;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"base_color", "metallic_roughness", "normal",
                                             "occlusion", "emissive"}));
  for (const kiln::ParamSpec& p : spec.params) {
    EXPECT_FALSE(p.default_value.is_null()) << p.name;
    EXPECT_FALSE(p.doc.empty()) << p.name;
    if (p.type != kiln::ParamType::Bool && p.type != kiln::ParamType::Enum) {
      EXPECT_TRUE(p.min && p.max) << p.name;
    }
  }
}

TEST(MaterialOp, AutoAlphaIsBlendOnlyWhereTheBaseColourIsTranslucent) {
  TestInputs none;
  auto opaque = run_material(none, nlohmann::json::object());
  EXPECT_EQ(opaque->alpha_mode, Material::AlphaMode::auto_);
  EXPECT_EQ(kiln::resolved_alpha_mode(*opaque), Material::AlphaMode::opaque);
  auto faded = run_material(none, {{"base_color_factor", {1.0, 1.0, 1.0, 0.5}}});
  EXPECT_EQ(kiln::resolved_alpha_mode(*faded), Material::AlphaMode::blend);

  // A texel that stores 254/255 alpha or less makes it blend; one that
  // rounds to 255 at 8 bits does not.
  auto texture = std::make_shared<Texture>(2, 1);
  for (uint16_t& v : texture->rgba) v = 65535;
  texture->pixel(1, 0)[3] = 65535 - 100;
  TestInputs nearly;
  nearly.add("base_color", texture, {1, 1});
  EXPECT_EQ(kiln::resolved_alpha_mode(*run_material(nearly, nlohmann::json::object())),
            Material::AlphaMode::opaque);
  auto holed = std::make_shared<Texture>(*texture);
  holed->pixel(0, 0)[3] = 65535 - 257;  // 254 at 8 bits
  TestInputs with_hole;
  with_hole.add("base_color", holed, {2, 2});
  EXPECT_EQ(kiln::resolved_alpha_mode(*run_material(with_hole, nlohmann::json::object())),
            Material::AlphaMode::blend);

  // An explicit mode wins.
  auto masked = run_material(with_hole, {{"alpha_mode", "mask"}, {"alpha_cutoff", 0.25}});
  EXPECT_EQ(kiln::resolved_alpha_mode(*masked), Material::AlphaMode::mask);
  EXPECT_FLOAT_EQ(masked->alpha_cutoff, 0.25f);
  EXPECT_EQ(kiln::resolved_alpha_mode(*run_material(with_hole, {{"alpha_mode", "opaque"}})),
            Material::AlphaMode::opaque);
  EXPECT_STREQ(kiln::alpha_mode_name(Material::AlphaMode::blend), "BLEND");
  EXPECT_STREQ(kiln::alpha_mode_name(Material::AlphaMode::mask), "MASK");
  EXPECT_STREQ(kiln::alpha_mode_name(Material::AlphaMode::opaque), "OPAQUE");
}

// The lines the material op logs for `overrides` and a base colour texture
// whose texel alphas (8-bit) are `alphas`, or none without alphas.
std::vector<kiln::OpLogLine> alpha_warnings(const nlohmann::json& overrides,
                                            std::vector<int> alphas = {}) {
  TestInputs inputs;
  if (!alphas.empty()) {
    auto t = std::make_shared<Texture>(int(alphas.size()), 1);
    for (size_t i = 0; i < alphas.size(); ++i)
      for (int c = 0; c < 4; ++c)
        t->pixel(int(i), 0)[c] = uint16_t(c == 3 ? alphas[i] * 257 : 40000);
    inputs.add("base_color", t, {7, 7});
  }
  std::vector<kiln::OpLogLine> log;
  kiln::test::run_op("material", overrides, inputs, "mat", &log);
  return log;
}

TEST(MaterialOp, WarnsOfAMaskThatCutsNothingAwayOrEverything) {
  const nlohmann::json mask = {{"alpha_mode", "mask"}, {"alpha_cutoff", 0.5}};
  // Opaque everywhere: the quads render solid.
  std::vector<kiln::OpLogLine> log = alpha_warnings(mask, {255, 200, 128});
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0].param, "alpha_mode");
  EXPECT_NE(log[0].message.find("never drops below alpha_cutoff 0.5"), std::string::npos)
      << log[0].message;
  // One texel below the cutoff is a working mask.
  EXPECT_TRUE(alpha_warnings(mask, {255, 127}).empty());
  // The factor scales the texture's alpha as a renderer does.
  nlohmann::json faded = mask;
  faded["base_color_factor"] = {1.0, 1.0, 1.0, 0.4};
  log = alpha_warnings(faded, {255, 250});
  ASSERT_EQ(log.size(), 1u);
  EXPECT_NE(log[0].message.find("everything is cut away"), std::string::npos) << log[0].message;
  // Without a texture the factor alone decides.
  EXPECT_EQ(alpha_warnings(mask).size(), 1u);
}

TEST(MaterialOp, WarnsOfABlendThatIsOpaqueEverywhere) {
  const nlohmann::json blend = {{"alpha_mode", "blend"}};
  std::vector<kiln::OpLogLine> log = alpha_warnings(blend, {255, 255});
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0].param, "alpha_mode");
  EXPECT_TRUE(alpha_warnings(blend, {255, 254}).empty());
  EXPECT_EQ(alpha_warnings(blend).size(), 1u);
  EXPECT_TRUE(
      alpha_warnings({{"alpha_mode", "blend"}, {"base_color_factor", {1, 1, 1, 0.9}}}).empty());
  // Auto and opaque never warn: auto picks blend only where alpha drops.
  EXPECT_TRUE(alpha_warnings(nlohmann::json::object(), {255}).empty());
  EXPECT_TRUE(alpha_warnings({{"alpha_mode", "opaque"}}, {0}).empty());
}

TEST(MaterialOp, DefaultsAreGltfDefaultsWithNoTextures) {
  TestInputs none;
  auto m = run_material(none, nlohmann::json::object(), "plain");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->name, "plain");
  EXPECT_EQ(m->base_color_factor, glm::vec4(1.0f));
  EXPECT_EQ(m->metallic_factor, 0.0f);
  EXPECT_EQ(m->roughness_factor, 1.0f);
  EXPECT_EQ(m->emissive_factor, glm::vec3(0.0f));
  EXPECT_EQ(m->normal_scale, 1.0f);
  EXPECT_EQ(m->occlusion_strength, 1.0f);
  EXPECT_FALSE(m->double_sided);
  EXPECT_FALSE(m->base_color);
  EXPECT_FALSE(m->metallic_roughness);
  EXPECT_FALSE(m->normal);
  EXPECT_FALSE(m->occlusion);
  EXPECT_FALSE(m->emissive);
}

TEST(MaterialOp, BindsNamedTexturesAndFactors) {
  auto albedo = std::make_shared<Texture>(4, 4);
  auto normal = std::make_shared<Texture>(2, 2);
  auto emissive = std::make_shared<Texture>(1, 1);
  TestInputs inputs;
  inputs.add("base_color", albedo, {1, 11});
  inputs.add("normal", normal, {2, 22});
  inputs.add("emissive", emissive, {3, 33});
  auto m = run_material(inputs,
                        {{"base_color_factor", {0.5, 0.25, 1.0, 0.75}},
                         {"metallic_factor", 0.8},
                         {"roughness_factor", 0.3},
                         {"emissive_factor", {1.0, 0.5, 0.0}},
                         {"normal_scale", 2.5},
                         {"occlusion_strength", 0.4},
                         {"double_sided", true}},
                        "hull_paint");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->name, "hull_paint");
  // sRGB-encoded in the project, linear in the material (glTF's
  // baseColorFactor): 0.5 is 0.214 in linear light; alpha stays.
  EXPECT_NEAR(m->base_color_factor.r, 0.21404f, 1e-4f);
  EXPECT_NEAR(m->base_color_factor.g, 0.05088f, 1e-4f);
  EXPECT_FLOAT_EQ(m->base_color_factor.b, 1.0f);
  EXPECT_FLOAT_EQ(m->base_color_factor.a, 0.75f);
  EXPECT_FLOAT_EQ(m->metallic_factor, 0.8f);
  EXPECT_FLOAT_EQ(m->roughness_factor, 0.3f);
  EXPECT_EQ(m->emissive_factor, glm::vec3(1.0f, 0.5f, 0.0f));
  EXPECT_FLOAT_EQ(m->normal_scale, 2.5f);
  EXPECT_FLOAT_EQ(m->occlusion_strength, 0.4f);
  EXPECT_TRUE(m->double_sided);

  // Shared, not copied, each with its producer's hash.
  EXPECT_EQ(m->base_color.texture.get(), albedo.get());
  EXPECT_EQ(m->base_color.hash, (kiln::Hash128{1, 11}));
  EXPECT_EQ(m->normal.texture.get(), normal.get());
  EXPECT_EQ(m->normal.hash, (kiln::Hash128{2, 22}));
  EXPECT_EQ(m->emissive.texture.get(), emissive.get());
  EXPECT_EQ(m->emissive.hash, (kiln::Hash128{3, 33}));
  EXPECT_FALSE(m->metallic_roughness);
  EXPECT_FALSE(m->occlusion);
}

TEST(MaterialOp, EverySlotCanBeBound) {
  TestInputs inputs;
  std::vector<std::shared_ptr<Texture>> textures;
  const char* slots[] = {"base_color", "metallic_roughness", "normal", "occlusion", "emissive"};
  for (uint64_t i = 0; i < 5; ++i) {
    textures.push_back(std::make_shared<Texture>(1, 1));
    inputs.add(slots[i], textures.back(), {i, i + 100});
  }
  auto m = run_material(inputs, nlohmann::json::object());
  const kiln::MaterialTexture* bound[] = {&m->base_color, &m->metallic_roughness, &m->normal,
                                          &m->occlusion, &m->emissive};
  for (uint64_t i = 0; i < 5; ++i) {
    EXPECT_EQ(bound[i]->texture.get(), textures[i].get()) << slots[i];
    EXPECT_EQ(bound[i]->hash, (kiln::Hash128{i, i + 100})) << slots[i];
  }
}

}  // namespace
