#include "formats/gltf/glb_writer.h"

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tiny_gltf.h>
#include <nlohmann/json.hpp>

#include "formats/gltf/glb_summary.h"
#include "formats/io/atomic_file.h"
#include "tests/tools/sample_scenes.h"

namespace {

using kiln::GltfMaterial;
using kiln::GltfPrimitive;
using kiln::GltfScene;

bool keep_image(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                const unsigned char*, int, void*) {
  return true;
}

// Parses GLB bytes with tinygltf (images left undecoded); fails the test on
// any error.
tinygltf::Model parse(const std::vector<uint8_t>& glb) {
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&keep_image, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  bool ok = loader.LoadBinaryFromMemory(&model, &err, &warn, glb.data(), unsigned(glb.size()));
  EXPECT_TRUE(ok) << err;
  EXPECT_EQ(err, "");
  return model;
}

// The JSON chunk of a GLB.
nlohmann::json json_chunk(const std::vector<uint8_t>& glb) {
  uint32_t len;
  std::memcpy(&len, glb.data() + 12, 4);
  return nlohmann::json::parse(glb.begin() + 20, glb.begin() + 20 + len);
}

// The bytes of a bufferView.
std::vector<uint8_t> view_bytes(const tinygltf::Model& m, int view) {
  const tinygltf::BufferView& v = m.bufferViews.at(size_t(view));
  const auto& data = m.buffers.at(size_t(v.buffer)).data;
  return std::vector<uint8_t>(data.begin() + long(v.byteOffset),
                              data.begin() + long(v.byteOffset + v.byteLength));
}

// The elements of a tightly packed accessor.
template <typename T>
std::vector<T> read_accessor(const tinygltf::Model& m, int accessor) {
  const tinygltf::Accessor& a = m.accessors.at(size_t(accessor));
  std::vector<uint8_t> bytes = view_bytes(m, a.bufferView);
  EXPECT_EQ(bytes.size(), a.count * sizeof(T));
  std::vector<T> out(a.count);
  std::memcpy(out.data(), bytes.data() + a.byteOffset, a.count * sizeof(T));
  return out;
}

// A triangle strip-like primitive with `n` vertices whose indices reach n - 1.
GltfPrimitive wide_primitive(uint32_t n) {
  GltfPrimitive p;
  for (uint32_t i = 0; i < n; ++i) p.positions.push_back({float(i % 256), float(i / 256), 0.0f});
  p.indices = {0, 1, n - 1, 0, n - 1, n - 2};
  return p;
}

TEST(GlbWriter, TexturedCubeRoundTrips) {
  GltfScene scene = kiln::samples::textured_cube();
  std::vector<uint8_t> glb = kiln::build_glb(scene);
  ASSERT_GE(glb.size(), 20u);
  EXPECT_EQ(0, std::memcmp(glb.data(), "glTF", 4));
  EXPECT_EQ(glb.size() % 4, 0u);

  tinygltf::Model m = parse(glb);
  EXPECT_EQ(m.asset.version, "2.0");
  EXPECT_EQ(m.asset.generator, "kiln");
  ASSERT_EQ(m.meshes.size(), 1u);
  ASSERT_EQ(m.nodes.size(), 1u);
  ASSERT_EQ(m.scenes.size(), 1u);
  EXPECT_EQ(m.defaultScene, 0);
  EXPECT_EQ(m.nodes[0].mesh, 0);
  EXPECT_EQ(m.scenes[0].nodes, std::vector<int>{0});
  EXPECT_EQ(m.meshes[0].name, "cube");
  ASSERT_EQ(m.buffers.size(), 1u);

  ASSERT_EQ(m.meshes[0].primitives.size(), 1u);
  const tinygltf::Primitive& prim = m.meshes[0].primitives[0];
  EXPECT_EQ(prim.mode, TINYGLTF_MODE_TRIANGLES);
  EXPECT_EQ(prim.material, 0);

  const tinygltf::Accessor& pos = m.accessors.at(size_t(prim.attributes.at("POSITION")));
  EXPECT_EQ(pos.count, 24u);
  EXPECT_EQ(pos.type, TINYGLTF_TYPE_VEC3);
  EXPECT_EQ(pos.componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
  EXPECT_EQ(pos.minValues, (std::vector<double>{-0.5, -0.5, -0.5}));
  EXPECT_EQ(pos.maxValues, (std::vector<double>{0.5, 0.5, 0.5}));
  EXPECT_EQ(read_accessor<glm::vec3>(m, prim.attributes.at("POSITION")),
            scene.primitives[0].positions);
  EXPECT_EQ(read_accessor<glm::vec3>(m, prim.attributes.at("NORMAL")), scene.primitives[0].normals);
  EXPECT_EQ(read_accessor<glm::vec2>(m, prim.attributes.at("TEXCOORD_0")), scene.primitives[0].uv0);

  const tinygltf::Accessor& idx = m.accessors.at(size_t(prim.indices));
  EXPECT_EQ(idx.count, 36u);
  EXPECT_EQ(idx.componentType, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT);
  std::vector<uint16_t> indices = read_accessor<uint16_t>(m, prim.indices);
  EXPECT_EQ(std::vector<uint32_t>(indices.begin(), indices.end()), scene.primitives[0].indices);

  // Vertex data in ARRAY_BUFFER views, indices in an ELEMENT_ARRAY_BUFFER
  // view, images in an untargeted view; all 4-byte aligned.
  EXPECT_EQ(m.bufferViews.at(size_t(pos.bufferView)).target, TINYGLTF_TARGET_ARRAY_BUFFER);
  EXPECT_EQ(m.bufferViews.at(size_t(idx.bufferView)).target, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  for (const tinygltf::BufferView& v : m.bufferViews) EXPECT_EQ(v.byteOffset % 4, 0u);

  ASSERT_EQ(m.materials.size(), 1u);
  const tinygltf::Material& mat = m.materials[0];
  EXPECT_EQ(mat.name, "checker");
  // Factors are written as the shortest decimal of the float.
  EXPECT_EQ(mat.pbrMetallicRoughness.baseColorFactor, (std::vector<double>{0.8, 0.9, 1.0, 1.0}));
  EXPECT_EQ(mat.pbrMetallicRoughness.metallicFactor, 0.25);
  EXPECT_EQ(mat.pbrMetallicRoughness.roughnessFactor, 0.6);
  EXPECT_EQ(mat.emissiveFactor, (std::vector<double>{0.0, 0.0, 0.0}));
  EXPECT_FALSE(mat.doubleSided);
  EXPECT_EQ(mat.pbrMetallicRoughness.baseColorTexture.index, 0);
  EXPECT_EQ(mat.normalTexture.index, -1);

  ASSERT_EQ(m.textures.size(), 1u);
  EXPECT_EQ(m.textures[0].source, 0);
  EXPECT_EQ(m.textures[0].sampler, 0);
  ASSERT_EQ(m.samplers.size(), 1u);
  EXPECT_EQ(m.samplers[0].minFilter, TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR);
  EXPECT_EQ(m.samplers[0].magFilter, TINYGLTF_TEXTURE_FILTER_LINEAR);
  EXPECT_EQ(m.samplers[0].wrapS, TINYGLTF_TEXTURE_WRAP_REPEAT);
  EXPECT_EQ(m.samplers[0].wrapT, TINYGLTF_TEXTURE_WRAP_REPEAT);

  ASSERT_EQ(m.images.size(), 1u);
  EXPECT_EQ(m.images[0].mimeType, "image/png");
  EXPECT_EQ(m.images[0].uri, "");
  ASSERT_GE(m.images[0].bufferView, 0);
  EXPECT_EQ(m.bufferViews.at(size_t(m.images[0].bufferView)).target, 0);
  // Embedded as given, not re-encoded.
  EXPECT_EQ(view_bytes(m, m.images[0].bufferView), scene.images[0].png);
}

TEST(GlbWriter, Deterministic) {
  EXPECT_EQ(kiln::build_glb(kiln::samples::textured_cube()),
            kiln::build_glb(kiln::samples::textured_cube()));
  GltfScene mixed = kiln::samples::mixed_scene();
  EXPECT_EQ(kiln::build_glb(mixed), kiln::build_glb(GltfScene(mixed)));
}

TEST(GlbWriter, IndexTypeSwitchesAfter65535Vertices) {
  for (uint32_t n : {65535u, 65536u, 70000u}) {
    GltfScene scene;
    scene.primitives.push_back(wide_primitive(n));
    tinygltf::Model m = parse(kiln::build_glb(scene));
    const tinygltf::Primitive& prim = m.meshes.at(0).primitives.at(0);
    const tinygltf::Accessor& idx = m.accessors.at(size_t(prim.indices));
    std::vector<uint32_t> got;
    if (n <= 65535) {
      // Largest index 65534: fits 16 bits without the restart value 65535.
      EXPECT_EQ(idx.componentType, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) << n;
      for (uint16_t v : read_accessor<uint16_t>(m, prim.indices)) got.push_back(v);
    } else {
      EXPECT_EQ(idx.componentType, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) << n;
      got = read_accessor<uint32_t>(m, prim.indices);
    }
    EXPECT_EQ(got, scene.primitives[0].indices) << n;
    EXPECT_EQ(m.accessors.at(size_t(prim.attributes.at("POSITION"))).count, n);
  }
}

TEST(GlbWriter, NormalisesNormals) {
  GltfScene scene;
  GltfPrimitive p;
  p.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  p.normals = {{0, 0, 2}, {3, 4, 0}, {0, 0, 0}};
  p.indices = {0, 1, 2};
  scene.primitives.push_back(p);
  tinygltf::Model m = parse(kiln::build_glb(scene));
  auto n = read_accessor<glm::vec3>(m, m.meshes.at(0).primitives.at(0).attributes.at("NORMAL"));
  ASSERT_EQ(n.size(), 3u);
  EXPECT_EQ(n[0], glm::vec3(0, 0, 1));
  EXPECT_NEAR(n[1].x, 0.6f, 1e-6f);
  EXPECT_NEAR(n[1].y, 0.8f, 1e-6f);
  EXPECT_EQ(n[2], glm::vec3(0, 0, 1));  // no direction: +Z stands in
}

TEST(GlbWriter, SkipsPrimitivesWithoutTriangles) {
  GltfScene scene;
  GltfPrimitive empty;
  empty.positions = {{0, 0, 0}};
  scene.primitives.push_back(empty);
  scene.primitives.push_back(kiln::samples::cube_primitive(-1));
  scene.primitives.push_back(GltfPrimitive{});
  tinygltf::Model m = parse(kiln::build_glb(scene));
  ASSERT_EQ(m.meshes.size(), 1u);
  ASSERT_EQ(m.meshes[0].primitives.size(), 1u);
  // No materials: the primitive has none.
  EXPECT_EQ(m.meshes[0].primitives[0].material, -1);
  EXPECT_TRUE(m.materials.empty());
  EXPECT_TRUE(m.textures.empty());
  EXPECT_TRUE(m.samplers.empty());
  EXPECT_FALSE(
      json_chunk(kiln::build_glb(scene))["meshes"][0]["primitives"][0].contains("material"));
}

TEST(GlbWriter, EmptySceneIsValid) {
  std::vector<uint8_t> glb = kiln::build_glb(GltfScene{});
  tinygltf::Model m = parse(glb);
  EXPECT_TRUE(m.meshes.empty());
  EXPECT_TRUE(m.buffers.empty());
  ASSERT_EQ(m.nodes.size(), 1u);
  EXPECT_EQ(m.nodes[0].mesh, -1);
  ASSERT_EQ(m.scenes.size(), 1u);
  // A bare node is an empty object, never null.
  nlohmann::json j = json_chunk(glb);
  EXPECT_EQ(j["nodes"], nlohmann::json::parse("[{}]"));
  EXPECT_FALSE(j.contains("buffers"));
}

TEST(GlbWriter, AllDefaultMaterialIsAnObject) {
  GltfScene scene;
  GltfMaterial m;
  m.metallic_factor = 1.0f;  // with roughness 1 and white, all glTF defaults
  scene.materials.push_back(m);
  scene.primitives.push_back(kiln::samples::cube_primitive(0));
  std::vector<uint8_t> glb = kiln::build_glb(scene);
  EXPECT_EQ(json_chunk(glb)["materials"], nlohmann::json::parse("[{}]"));
  tinygltf::Model model = parse(glb);
  ASSERT_EQ(model.materials.size(), 1u);
  EXPECT_EQ(model.materials[0].pbrMetallicRoughness.metallicFactor, 1.0);
}

TEST(GlbWriter, WritesEveryMaterialProperty) {
  tinygltf::Model m = parse(kiln::build_glb(kiln::samples::mixed_scene()));
  ASSERT_EQ(m.materials.size(), 3u);
  const tinygltf::Material& full = m.materials[0];
  EXPECT_EQ(full.name, "full");
  EXPECT_EQ(full.pbrMetallicRoughness.baseColorFactor, (std::vector<double>{1.0, 0.5, 0.25, 1.0}));
  EXPECT_EQ(full.pbrMetallicRoughness.metallicFactor, 1.0);
  EXPECT_EQ(full.pbrMetallicRoughness.roughnessFactor, 0.3);
  EXPECT_EQ(full.emissiveFactor, (std::vector<double>{0.1, 0.2, 0.3}));
  EXPECT_EQ(full.normalTexture.scale, 0.5);
  EXPECT_EQ(full.occlusionTexture.strength, 0.75);
  EXPECT_TRUE(full.doubleSided);
  // One texture per used image, in order of first use; all share sampler 0.
  ASSERT_EQ(m.textures.size(), 3u);
  EXPECT_EQ(full.pbrMetallicRoughness.baseColorTexture.index, 0);
  EXPECT_EQ(full.pbrMetallicRoughness.metallicRoughnessTexture.index, 1);
  EXPECT_EQ(full.normalTexture.index, 2);
  EXPECT_EQ(full.occlusionTexture.index, 1);
  EXPECT_EQ(full.emissiveTexture.index, 0);
  EXPECT_EQ(m.textures[0].source, 0);
  EXPECT_EQ(m.textures[1].source, 1);
  EXPECT_EQ(m.textures[2].source, 2);
  ASSERT_EQ(m.samplers.size(), 1u);
  EXPECT_EQ(m.materials[1].name, "plain");
  EXPECT_EQ(m.materials[1].pbrMetallicRoughness.metallicFactor, 0.0);
  EXPECT_EQ(m.materials[1].pbrMetallicRoughness.baseColorTexture.index, -1);
}

TEST(GlbWriter, RejectsInconsistentScenes) {
  auto expect_throw = [](GltfScene s, const char* what) {
    EXPECT_THROW(kiln::build_glb(s), std::runtime_error) << what;
  };
  GltfScene base;
  base.primitives.push_back(kiln::samples::cube_primitive(-1));

  GltfScene s = base;
  s.primitives[0].indices.back() = 24;
  expect_throw(s, "index out of range");
  s = base;
  s.primitives[0].indices.pop_back();
  expect_throw(s, "not whole triangles");
  s = base;
  s.primitives[0].normals.pop_back();
  expect_throw(s, "normal count");
  s = base;
  s.primitives[0].uv0.push_back({});
  expect_throw(s, "uv count");
  s = base;
  s.primitives[0].material = 0;
  expect_throw(s, "material missing");
  s = base;
  s.primitives[0].positions[3].y = std::nanf("");
  expect_throw(s, "non-finite position");
  s = base;
  s.materials.push_back(GltfMaterial{});
  s.materials[0].normal_image = 0;
  expect_throw(s, "image missing");
  s = base;
  s.images.push_back({});
  expect_throw(s, "empty image");
}

TEST(GlbWriter, WriteGlbWritesTheSameBytes) {
  std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("kiln_glb_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  GltfScene scene = kiln::samples::textured_cube();
  kiln::write_glb(dir / "cube.glb", scene);
  EXPECT_EQ(kiln::read_file_bytes(dir / "cube.glb"), kiln::build_glb(scene));
  std::filesystem::remove_all(dir);
}

TEST(GlbSummary, CountsTheCube) {
  std::vector<uint8_t> glb = kiln::build_glb(kiln::samples::textured_cube());
  nlohmann::json s = kiln::summarize_glb(glb);
  EXPECT_EQ(s, nlohmann::json({{"meshes", 1},
                               {"primitives", 1},
                               {"vertices", 24},
                               {"triangles", 12},
                               {"materials", {"checker"}},
                               {"images", 1},
                               {"bytes", glb.size()},
                               {"generator", "kiln"}}));
}

TEST(GlbSummary, CountsTheMixedScene) {
  nlohmann::json s = kiln::summarize_glb(kiln::build_glb(kiln::samples::mixed_scene()));
  EXPECT_EQ(s["meshes"], 1);
  EXPECT_EQ(s["primitives"], 3);  // the empty primitive is not written
  EXPECT_EQ(s["vertices"], 24 + 257 * 257 + 3);
  EXPECT_EQ(s["triangles"], 12 + 256 * 256 * 2 + 1);
  EXPECT_EQ(s["materials"], nlohmann::json({"full", "plain", ""}));
  EXPECT_EQ(s["images"], 3);
}

TEST(GlbSummary, EmptyScene) {
  nlohmann::json s = kiln::summarize_glb(kiln::build_glb(GltfScene{}));
  EXPECT_EQ(s["meshes"], 0);
  EXPECT_EQ(s["vertices"], 0);
  EXPECT_EQ(s["materials"], nlohmann::json::array());
}

TEST(GlbSummary, RejectsBadBytes) {
  std::vector<uint8_t> junk = {'n', 'o', 'p', 'e'};
  EXPECT_THROW(kiln::summarize_glb(junk), std::runtime_error);
  std::vector<uint8_t> glb = kiln::build_glb(kiln::samples::textured_cube());
  glb.resize(glb.size() / 2);
  try {
    kiln::summarize_glb(glb);
    FAIL() << "truncated GLB accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("GLB: "), std::string::npos);
    EXPECT_GT(std::string(e.what()).size(), 5u);
  }
}

}  // namespace
