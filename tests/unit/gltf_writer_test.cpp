#include "formats/gltf/gltf_writer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <draco/compression/decode.h>
#include <draco/mesh/mesh.h>
#include <gtest/gtest.h>
#include <tiny_gltf.h>
#include <nlohmann/json.hpp>

#include "formats/gltf/glb_summary.h"
#include "tests/tools/sample_scenes.h"

namespace {

using json = nlohmann::json;
using kiln::GltfAlphaMode;
using kiln::GltfDocument;
using kiln::GltfFile;
using kiln::GltfMaterial;
using kiln::GltfMesh;
using kiln::GltfMode;
using kiln::GltfNode;
using kiln::GltfPrimitive;
using kiln::GltfWriteOptions;

constexpr GltfWriteOptions kDraco{.draco = true};
constexpr GltfWriteOptions kQuantize{.quantize = true};
constexpr GltfWriteOptions kBoth{.draco = true, .quantize = true};

uint32_t u32(const std::vector<uint8_t>& b, size_t at) {
  uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

// A GLB's JSON and BIN chunks, after checking its framing.
struct Glb {
  json j;
  std::vector<uint8_t> bin;  // the BIN chunk with its padding; empty when absent
};

Glb split(const std::vector<uint8_t>& glb) {
  Glb out;
  EXPECT_GE(glb.size(), 20u);
  if (glb.size() < 20) return out;
  EXPECT_EQ(0, std::memcmp(glb.data(), "glTF", 4));
  EXPECT_EQ(u32(glb, 4), 2u);
  EXPECT_EQ(u32(glb, 8), glb.size());
  EXPECT_EQ(glb.size() % 4, 0u);
  const uint32_t json_len = u32(glb, 12);
  EXPECT_EQ(json_len % 4, 0u);
  EXPECT_EQ(u32(glb, 16), 0x4E4F534Au);  // "JSON"
  out.j = json::parse(glb.begin() + 20, glb.begin() + 20 + json_len);
  const size_t bin_at = 20 + json_len;
  if (bin_at < glb.size()) {
    const uint32_t bin_len = u32(glb, bin_at);
    EXPECT_EQ(u32(glb, bin_at + 4), 0x004E4942u);  // "BIN\0"
    EXPECT_EQ(bin_at + 8 + bin_len, glb.size());
    out.bin.assign(glb.begin() + long(bin_at) + 8, glb.end());
    // The buffer covers the chunk up to its padding.
    const uint64_t length = out.j["buffers"][0]["byteLength"];
    EXPECT_LE(length, out.bin.size());
    EXPECT_GT(length + 4, out.bin.size());
  } else {
    EXPECT_FALSE(out.j.contains("buffers"));
  }
  return out;
}

Glb build(const GltfDocument& d, const GltfWriteOptions& o = {}) {
  return split(kiln::build_glb(d, o));
}

std::vector<uint8_t> view_bytes(const Glb& g, int view) {
  const json& v = g.j["bufferViews"].at(size_t(view));
  const size_t offset = v["byteOffset"], length = v["byteLength"];
  return std::vector<uint8_t>(g.bin.begin() + long(offset), g.bin.begin() + long(offset + length));
}

size_t component_count(const std::string& type) {
  return type == "SCALAR" ? 1 : type == "VEC2" ? 2 : type == "VEC3" ? 3 : 4;
}

size_t component_size(int component_type) {
  switch (component_type) {
    case 5120:
    case 5121:
      return 1;
    case 5122:
    case 5123:
      return 2;
    default:
      return 4;
  }
}

// An accessor's elements, one row of components each: floats as they are,
// integers as their stored values (normalised ones are not scaled).
std::vector<std::vector<double>> rows(const Glb& g, int accessor) {
  const json& a = g.j["accessors"].at(size_t(accessor));
  const json& v = g.j["bufferViews"].at(a["bufferView"].get<size_t>());
  const int ct = a["componentType"];
  const size_t n = component_count(a["type"]), cs = component_size(ct);
  const size_t stride = v.value("byteStride", n * cs);
  const size_t base = v["byteOffset"].get<size_t>() + a.value("byteOffset", size_t(0));
  const size_t count = a["count"];
  EXPECT_LE((count - 1) * stride + n * cs, v["byteLength"].get<size_t>());
  std::vector<std::vector<double>> out(count, std::vector<double>(n));
  for (size_t i = 0; i < count; ++i)
    for (size_t c = 0; c < n; ++c) {
      const uint8_t* p = g.bin.data() + base + i * stride + c * cs;
      double& d = out[i][c];
      switch (ct) {
        case 5121:
          d = *p;
          break;
        case 5122: {
          int16_t s;
          std::memcpy(&s, p, 2);
          d = s;
          break;
        }
        case 5123: {
          uint16_t s;
          std::memcpy(&s, p, 2);
          d = s;
          break;
        }
        case 5125: {
          uint32_t s;
          std::memcpy(&s, p, 4);
          d = s;
          break;
        }
        default: {
          float f;
          std::memcpy(&f, p, 4);
          d = f;
        }
      }
    }
  return out;
}

std::vector<uint32_t> indices_of(const Glb& g, const json& prim) {
  std::vector<uint32_t> out;
  for (const auto& r : rows(g, prim["indices"])) out.push_back(uint32_t(r[0]));
  return out;
}

template <class V>
std::vector<std::vector<double>> as_rows(const std::vector<V>& values) {
  std::vector<std::vector<double>> out;
  for (const V& v : values) {
    std::vector<double> r;
    for (int c = 0; c < V::length(); ++c) r.push_back(v[c]);
    out.push_back(r);
  }
  return out;
}

const json& primitive(const Glb& g, size_t mesh, size_t prim) {
  return g.j["meshes"].at(mesh)["primitives"].at(prim);
}

const json& accessor_of(const Glb& g, const json& prim, const char* semantic) {
  return g.j["accessors"].at(prim["attributes"][semantic].get<size_t>());
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

bool keep_image(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                const unsigned char*, int, void*) {
  return true;
}

// Parses GLB bytes with tinygltf (images left undecoded), as an independent
// reader; fails the test on any error.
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

GltfDocument one_mesh(std::vector<GltfPrimitive> prims, std::string name = "m") {
  return kiln::samples::one_node_per_mesh("", {{name, std::move(prims), nullptr}});
}

// A primitive with `n` vertices whose indices reach n - 1.
GltfPrimitive wide_primitive(uint32_t n) {
  GltfPrimitive p;
  for (uint32_t i = 0; i < n; ++i) p.positions.push_back({float(i % 256), float(i / 256), 0.0f});
  p.indices = {0, 1, n - 1, 0, n - 1, n - 2};
  return p;
}

TEST(GltfWriter, TexturedCubeRoundTrips) {
  GltfDocument doc = kiln::samples::textured_cube();
  const GltfPrimitive& in = doc.meshes[0].primitives[0];
  std::vector<uint8_t> bytes = kiln::build_glb(doc);
  Glb g = split(bytes);
  EXPECT_EQ(g.j["asset"], json({{"generator", "kiln"}, {"version", "2.0"}}));
  EXPECT_EQ(g.j["scene"], 0);
  EXPECT_EQ(g.j["scenes"], json::parse(R"([{"name": "cube", "nodes": [0]}])"));
  EXPECT_EQ(g.j["nodes"], json::parse(R"([{"name": "cube", "mesh": 0}])"));
  ASSERT_EQ(g.j["meshes"].size(), 1u);
  EXPECT_EQ(g.j["meshes"][0]["name"], "cube");
  EXPECT_FALSE(g.j.contains("extensionsUsed"));
  EXPECT_FALSE(g.j.contains("extensionsRequired"));

  const json& prim = primitive(g, 0, 0);
  EXPECT_EQ(prim["mode"], 4);
  EXPECT_EQ(prim["material"], 0);
  const json& pos = accessor_of(g, prim, "POSITION");
  EXPECT_EQ(pos["componentType"], 5126);
  EXPECT_EQ(pos["type"], "VEC3");
  EXPECT_EQ(pos["count"], 24);
  EXPECT_EQ(pos["min"], json({-0.5, -0.5, -0.5}));
  EXPECT_EQ(pos["max"], json({0.5, 0.5, 0.5}));
  EXPECT_FALSE(pos.contains("normalized"));
  EXPECT_EQ(rows(g, prim["attributes"]["POSITION"]), as_rows(in.positions));
  EXPECT_EQ(rows(g, prim["attributes"]["NORMAL"]), as_rows(in.normals));
  EXPECT_EQ(rows(g, prim["attributes"]["TEXCOORD_0"]), as_rows(in.uv0));
  EXPECT_EQ(prim["attributes"].size(), 3u);
  const json& idx = g.j["accessors"][prim["indices"].get<size_t>()];
  EXPECT_EQ(idx["componentType"], 5123);
  EXPECT_EQ(idx["count"], 36);
  EXPECT_EQ(indices_of(g, prim), in.indices);

  // Vertex data in ARRAY_BUFFER views, indices in an ELEMENT_ARRAY_BUFFER
  // view, images in an untargeted view after all geometry; all 4-byte aligned.
  const json& views = g.j["bufferViews"];
  EXPECT_EQ(views[pos["bufferView"].get<size_t>()]["target"], 34962);
  EXPECT_EQ(views[idx["bufferView"].get<size_t>()]["target"], 34963);
  for (const json& v : views) {
    EXPECT_EQ(v["byteOffset"].get<size_t>() % 4, 0u);
    EXPECT_EQ(v["buffer"], 0);
    EXPECT_FALSE(v.contains("byteStride"));  // float rows are multiples of 4 bytes
  }
  ASSERT_EQ(g.j["images"].size(), 1u);
  const json& image = g.j["images"][0];
  EXPECT_EQ(image["mimeType"], "image/png");
  EXPECT_EQ(image["name"], "checker");
  EXPECT_FALSE(image.contains("uri"));
  EXPECT_EQ(image["bufferView"], views.size() - 1);
  EXPECT_FALSE(views.back().contains("target"));
  EXPECT_EQ(view_bytes(g, image["bufferView"]), doc.images[0].png);  // embedded as given

  EXPECT_EQ(g.j["materials"], json::parse(R"([{"name": "checker", "pbrMetallicRoughness": {
              "baseColorFactor": [0.8, 0.9, 1.0, 1.0], "metallicFactor": 0.25,
              "roughnessFactor": 0.6, "baseColorTexture": {"index": 0}}}])"));
  EXPECT_EQ(g.j["textures"], json::parse(R"([{"sampler": 0, "source": 0}])"));
  EXPECT_EQ(g.j["samplers"], json::parse(R"([{"magFilter": 9729, "minFilter": 9987,
                                              "wrapS": 10497, "wrapT": 10497}])"));

  // tinygltf reads it the same way.
  tinygltf::Model m = parse(bytes);
  ASSERT_EQ(m.meshes.size(), 1u);
  EXPECT_EQ(m.materials.at(0).pbrMetallicRoughness.baseColorFactor,
            (std::vector<double>{0.8, 0.9, 1.0, 1.0}));
  EXPECT_EQ(m.images.at(0).mimeType, "image/png");
}

TEST(GltfWriter, Deterministic) {
  for (const kiln::samples::NamedDocument& d : kiln::samples::all_documents())
    for (const GltfWriteOptions& o : {GltfWriteOptions{}, kDraco, kQuantize, kBoth}) {
      EXPECT_EQ(kiln::build_glb(d.document, o), kiln::build_glb(GltfDocument(d.document), o))
          << d.stem;
      std::vector<GltfFile> a = kiln::build_gltf(d.document, d.stem, o);
      std::vector<GltfFile> b = kiln::build_gltf(d.document, d.stem, o);
      ASSERT_EQ(a.size(), b.size());
      for (size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a[i].name, b[i].name);
        EXPECT_EQ(a[i].bytes, b[i].bytes) << a[i].name;
      }
    }
}

TEST(GltfWriter, IndexTypeSwitchesAt65535) {
  // n vertices: largest index n - 1.
  for (uint32_t n : {65534u, 65535u, 65536u, 70000u}) {
    GltfDocument doc = one_mesh({wide_primitive(n)});
    Glb g = build(doc);
    const json& prim = primitive(g, 0, 0);
    const json& idx = g.j["accessors"][prim["indices"].get<size_t>()];
    // 65535 is the restart value of 16-bit indices: an index of 65535 needs 32 bits.
    EXPECT_EQ(idx["componentType"], n - 1 <= 65534 ? 5123 : 5125) << n;
    EXPECT_EQ(indices_of(g, prim), doc.meshes[0].primitives[0].indices) << n;
    EXPECT_EQ(accessor_of(g, prim, "POSITION")["count"], n);
  }
}

TEST(GltfWriter, NormalisesNormalsAndTangents) {
  GltfPrimitive p;
  p.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  p.normals = {{0, 0, 2}, {3, 4, 0}, {0, 0, 0}};
  p.tangents = {{2, 0, 0, 1}, {0, 0, 0, -1}, {0, 3, 4, -0.5f}};
  p.indices = {0, 1, 2};
  Glb g = build(one_mesh({p}));
  const json& prim = primitive(g, 0, 0);
  auto n = rows(g, prim["attributes"]["NORMAL"]);
  EXPECT_EQ(n[0], (std::vector<double>{0, 0, 1}));
  EXPECT_NEAR(n[1][0], 0.6, 1e-6);
  EXPECT_NEAR(n[1][1], 0.8, 1e-6);
  EXPECT_EQ(n[2], (std::vector<double>{0, 0, 1}));  // no direction: +Z stands in
  const json& t = accessor_of(g, prim, "TANGENT");
  EXPECT_EQ(t["type"], "VEC4");
  EXPECT_EQ(t["componentType"], 5126);
  auto tr = rows(g, prim["attributes"]["TANGENT"]);
  EXPECT_EQ(tr[0], (std::vector<double>{1, 0, 0, 1}));
  EXPECT_EQ(tr[1], (std::vector<double>{1, 0, 0, -1}));  // no direction: +X
  EXPECT_NEAR(tr[2][1], 0.6, 1e-6);
  EXPECT_NEAR(tr[2][2], 0.8, 1e-6);
  EXPECT_EQ(tr[2][3], -1.0);  // w is the sign
}

TEST(GltfWriter, WritesEveryAttribute) {
  GltfDocument doc = kiln::samples::features_scene();
  Glb g = build(doc);
  // panel: normals, tangents, uv0 and uv1.
  const GltfPrimitive& panel = doc.meshes[4].primitives[0];
  ASSERT_EQ(g.j["meshes"].size(), 5u);
  const json& p = primitive(g, 4, 0);
  EXPECT_EQ(g.j["meshes"][4]["name"], "panel");
  EXPECT_EQ(rows(g, p["attributes"]["TANGENT"]), as_rows(panel.tangents));
  EXPECT_EQ(rows(g, p["attributes"]["TEXCOORD_0"]), as_rows(panel.uv0));
  EXPECT_EQ(rows(g, p["attributes"]["TEXCOORD_1"]), as_rows(panel.uv1));
  EXPECT_EQ(rows(g, p["attributes"]["NORMAL"]), as_rows(panel.normals));
  // glass_cube: COLOR_0 as float RGBA.
  const GltfPrimitive& glass = doc.meshes[2].primitives[0];
  const json& c = accessor_of(g, primitive(g, 2, 0), "COLOR_0");
  EXPECT_EQ(c["type"], "VEC4");
  EXPECT_EQ(c["componentType"], 5126);
  EXPECT_EQ(rows(g, primitive(g, 2, 0)["attributes"]["COLOR_0"]), as_rows(glass.colors));
}

TEST(GltfWriter, LinePrimitives) {
  GltfDocument doc = kiln::samples::features_scene();
  Glb g = build(doc);
  const json& wire = primitive(g, 0, 0);
  EXPECT_EQ(wire["mode"], 1);
  EXPECT_FALSE(wire.contains("material"));
  EXPECT_EQ(indices_of(g, wire), doc.meshes[0].primitives[0].indices);
  EXPECT_EQ(g.j["accessors"][wire["indices"].get<size_t>()]["count"], 24);
  EXPECT_EQ(rows(g, wire["attributes"]["COLOR_0"]), as_rows(doc.meshes[0].primitives[0].colors));
  // Triangles and lines in one mesh.
  EXPECT_EQ(primitive(g, 1, 0)["mode"], 4);
  EXPECT_EQ(primitive(g, 1, 1)["mode"], 1);

  GltfPrimitive odd = kiln::samples::cube_edges();
  odd.indices.pop_back();
  EXPECT_EQ(error_of([&] { kiln::build_glb(one_mesh({odd}, "wire")); }),
            "glTF: mesh 'wire' primitive 0: 23 indices is not a whole number of lines");
}

TEST(GltfWriter, MeshesNodesAndExtras) {
  Glb g = build(kiln::samples::features_scene());
  // "ghost" has nothing to draw: not written, its node stays empty.
  std::vector<std::string> meshes;
  for (const json& m : g.j["meshes"]) meshes.push_back(m["name"]);
  EXPECT_EQ(meshes,
            (std::vector<std::string>{"wire", "outlined", "glass_cube", "leaves", "panel"}));
  EXPECT_EQ(g.j["nodes"], json::parse(R"([
    {"name": "wire", "mesh": 0},
    {"name": "outlined", "mesh": 1},
    {"name": "glass_cube", "mesh": 2, "extras": {"note": "shares its mesh with glass_cube_again"}},
    {"name": "glass_cube_again", "mesh": 2},
    {"name": "leaves", "mesh": 3},
    {"name": "panel", "mesh": 4},
    {"name": "ghost"},
    {"name": "marker", "extras": {"kind": "spawn point"}}])"));
  EXPECT_EQ(g.j["scenes"],
            json::parse(R"([{"name": "features", "nodes": [0, 1, 2, 3, 4, 5, 6, 7]}])"));
  EXPECT_EQ(g.j["meshes"][2]["extras"],
            json::parse(R"({"tags": ["glass", "coloured"], "lod": 0})"));
  EXPECT_EQ(g.j["meshes"][3]["extras"], json::parse(R"({"tiling": 3})"));
  EXPECT_FALSE(g.j["meshes"][0].contains("extras"));

  // Unnamed nodes and meshes: no name member; a bare node is {}, never null.
  GltfDocument doc;
  doc.meshes.push_back({"", {kiln::samples::cube_primitive(-1)}, nullptr});
  doc.nodes.push_back({"", 0, nullptr});
  doc.nodes.push_back({"", -1, nullptr});
  Glb u = build(doc);
  EXPECT_EQ(u.j["nodes"], json::parse(R"([{"mesh": 0}, {}])"));
  EXPECT_FALSE(u.j["meshes"][0].contains("name"));
  EXPECT_FALSE(u.j["scenes"][0].contains("name"));
}

TEST(GltfWriter, SkipsPrimitivesWithoutIndices) {
  GltfPrimitive vertices_only;
  vertices_only.positions = {{0, 0, 0}};
  GltfDocument doc =
      one_mesh({vertices_only, kiln::samples::cube_primitive(-1), GltfPrimitive{}}, "m");
  Glb g = build(doc);
  ASSERT_EQ(g.j["meshes"][0]["primitives"].size(), 1u);
  // No materials: the primitive has none.
  EXPECT_FALSE(primitive(g, 0, 0).contains("material"));
  EXPECT_FALSE(g.j.contains("materials"));
  EXPECT_FALSE(g.j.contains("textures"));
  EXPECT_FALSE(g.j.contains("samplers"));
  EXPECT_FALSE(g.j.contains("images"));
}

TEST(GltfWriter, EmptyDocumentIsValid) {
  std::vector<uint8_t> bytes = kiln::build_glb(GltfDocument{});
  Glb g = split(bytes);
  EXPECT_TRUE(g.bin.empty());
  // Nothing but the asset and one empty scene: glTF forbids empty arrays.
  EXPECT_EQ(g.j, json::parse(R"({"asset": {"generator": "kiln", "version": "2.0"},
                                 "scene": 0, "scenes": [{}]})"));
  tinygltf::Model m = parse(bytes);
  EXPECT_TRUE(m.meshes.empty());
  EXPECT_EQ(m.scenes.size(), 1u);

  // Nodes whose meshes have nothing to draw.
  GltfDocument doc = one_mesh({GltfPrimitive{}}, "nothing");
  Glb n = build(doc);
  EXPECT_EQ(n.j["nodes"], json::parse(R"([{"name": "nothing"}])"));
  EXPECT_FALSE(n.j.contains("meshes"));
  EXPECT_FALSE(n.j.contains("accessors"));
  EXPECT_FALSE(n.j.contains("bufferViews"));
}

TEST(GltfWriter, AllDefaultMaterialIsAnObject) {
  GltfDocument doc = one_mesh({kiln::samples::cube_primitive(0)});
  GltfMaterial m;
  m.metallic_factor = 1.0f;  // with roughness 1 and white, all glTF defaults
  doc.materials.push_back(m);
  std::vector<uint8_t> bytes = kiln::build_glb(doc);
  EXPECT_EQ(split(bytes).j["materials"], json::parse("[{}]"));
  tinygltf::Model model = parse(bytes);
  ASSERT_EQ(model.materials.size(), 1u);
  EXPECT_EQ(model.materials[0].pbrMetallicRoughness.metallicFactor, 1.0);
}

TEST(GltfWriter, WritesEveryMaterialProperty) {
  Glb g = build(kiln::samples::mixed_scene());
  // Defaults are left out; factors are the shortest decimals of the floats.
  // One texture per used image, in order of first use; all share sampler 0.
  EXPECT_EQ(g.j["materials"], json::parse(R"([
    {"name": "full", "doubleSided": true, "emissiveFactor": [0.1, 0.2, 0.3],
     "emissiveTexture": {"index": 0}, "normalTexture": {"index": 2, "scale": 0.5},
     "occlusionTexture": {"index": 1, "strength": 0.75},
     "pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.5, 0.25, 1.0],
       "baseColorTexture": {"index": 0}, "metallicRoughnessTexture": {"index": 1},
       "roughnessFactor": 0.3}},
    {"name": "plain", "pbrMetallicRoughness": {"metallicFactor": 0.0}},
    {}])"));
  EXPECT_EQ(g.j["textures"], json::parse(R"([{"sampler": 0, "source": 0},
    {"sampler": 0, "source": 1}, {"sampler": 0, "source": 2}])"));
  EXPECT_EQ(g.j["samplers"].size(), 1u);
}

TEST(GltfWriter, AlphaModes) {
  Glb g = build(kiln::samples::features_scene());
  const json& mats = g.j["materials"];
  EXPECT_EQ(mats[0]["alphaMode"], "BLEND");
  EXPECT_FALSE(mats[0].contains("alphaCutoff"));
  EXPECT_EQ(mats[1]["alphaMode"], "MASK");
  EXPECT_EQ(mats[1]["alphaCutoff"], 0.3);
  EXPECT_FALSE(mats[2].contains("alphaMode"));  // OPAQUE, glTF's default

  GltfDocument doc = one_mesh({kiln::samples::cube_primitive(0)});
  GltfMaterial mask;
  mask.alpha_mode = GltfAlphaMode::mask;  // cutoff 0.5, the default
  mask.alpha_cutoff = 0.5f;
  GltfMaterial opaque;
  opaque.alpha_cutoff = 0.2f;  // ignored unless mask
  doc.materials = {mask, opaque};
  Glb d = build(doc);
  EXPECT_EQ(d.j["materials"][0]["alphaMode"], "MASK");
  EXPECT_FALSE(d.j["materials"][0].contains("alphaCutoff"));
  EXPECT_FALSE(d.j["materials"][1].contains("alphaMode"));
  EXPECT_FALSE(d.j["materials"][1].contains("alphaCutoff"));
}

// A quantised primitive's positions in the mesh's space, through the node's
// translation and uniform scale.
std::vector<glm::dvec3> dequantised_positions(const Glb& g, const json& node, const json& prim) {
  const json& t = node["translation"];
  const double s = node["scale"][0];
  std::vector<glm::dvec3> out;
  for (const auto& r : rows(g, prim["attributes"]["POSITION"]))
    out.push_back(glm::dvec3(t[0].get<double>() + s * r[0], t[1].get<double>() + s * r[1],
                             t[2].get<double>() + s * r[2]));
  return out;
}

size_t view_stride(const Glb& g, const json& accessor) {
  return g.j["bufferViews"][accessor["bufferView"].get<size_t>()].value("byteStride", size_t(0));
}

TEST(GltfWriter, QuantizedRoundTrip) {
  GltfDocument doc = kiln::samples::features_scene();
  Glb g = build(doc, kQuantize);
  EXPECT_EQ(g.j["extensionsUsed"], json({"KHR_mesh_quantization"}));
  EXPECT_EQ(g.j["extensionsRequired"], json({"KHR_mesh_quantization"}));
  const std::vector<size_t> node_of_mesh = {0, 1, 2, 4, 5};  // written mesh -> a node using it
  for (size_t m = 0; m < 5; ++m) {
    const GltfMesh& mesh = doc.meshes[m];
    const json& node = g.j["nodes"][node_of_mesh[m]];
    ASSERT_TRUE(node.contains("translation")) << mesh.name;
    const double s = node["scale"][0];
    EXPECT_EQ(node["scale"], json({s, s, s})) << mesh.name;
    // One grid per mesh: offset = the mesh's minimum, scale = its largest extent / 65535.
    glm::vec3 lo(1e30f), hi(-1e30f);
    for (const GltfPrimitive& p : mesh.primitives)
      for (const glm::vec3& v : p.positions) {
        lo = glm::min(lo, v);
        hi = glm::max(hi, v);
      }
    const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
    EXPECT_EQ(node["translation"], json({lo.x, lo.y, lo.z})) << mesh.name;
    EXPECT_NEAR(s, extent / 65535.0, 1e-6 * s) << mesh.name;
    for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
      const GltfPrimitive& in = mesh.primitives[pi];
      const json& prim = primitive(g, m, pi);
      const json& pos = accessor_of(g, prim, "POSITION");
      EXPECT_EQ(pos["componentType"], 5123);
      EXPECT_FALSE(pos.value("normalized", false));
      // glTF wants vertex strides that are multiples of 4: 6-byte rows are padded.
      EXPECT_EQ(view_stride(g, pos), 8u);
      std::vector<glm::dvec3> back = dequantised_positions(g, node, prim);
      ASSERT_EQ(back.size(), in.positions.size());
      for (size_t i = 0; i < back.size(); ++i)
        for (int c = 0; c < 3; ++c)
          EXPECT_NEAR(back[i][c], in.positions[i][c], extent / 65535.0) << mesh.name << " " << i;
      // min/max are the stored integers.
      std::vector<double> qlo(3, 1e9), qhi(3, -1e9);
      for (const auto& r : rows(g, prim["attributes"]["POSITION"]))
        for (int c = 0; c < 3; ++c) {
          qlo[c] = std::min(qlo[c], r[c]);
          qhi[c] = std::max(qhi[c], r[c]);
        }
      EXPECT_EQ(pos["min"], json(qlo));
      EXPECT_EQ(pos["max"], json(qhi));
      EXPECT_TRUE(pos["min"][0].is_number_integer());

      if (!in.normals.empty()) {
        const json& a = accessor_of(g, prim, "NORMAL");
        EXPECT_EQ(a["componentType"], 5122);
        EXPECT_EQ(a["normalized"], true);
        EXPECT_EQ(a["type"], "VEC3");
        EXPECT_EQ(view_stride(g, a), 8u);
        auto r = rows(g, prim["attributes"]["NORMAL"]);
        for (size_t i = 0; i < r.size(); ++i) {
          const glm::vec3 n = glm::normalize(in.normals[i]);
          for (int c = 0; c < 3; ++c) EXPECT_NEAR(r[i][c] / 32767.0, n[c], 1e-4);
        }
      }
      if (!in.tangents.empty()) {
        const json& a = accessor_of(g, prim, "TANGENT");
        EXPECT_EQ(a["componentType"], 5122);
        EXPECT_EQ(a["normalized"], true);
        EXPECT_EQ(a["type"], "VEC4");
        EXPECT_EQ(view_stride(g, a), 0u);  // 8-byte rows need no padding
        auto r = rows(g, prim["attributes"]["TANGENT"]);
        for (size_t i = 0; i < r.size(); ++i) {
          for (int c = 0; c < 3; ++c) EXPECT_NEAR(r[i][c] / 32767.0, in.tangents[i][c], 1e-4);
          EXPECT_EQ(r[i][3], in.tangents[i].w < 0 ? -32767 : 32767);
        }
      }
      for (auto [semantic, uvs] : {std::pair{"TEXCOORD_0", &in.uv0}, {"TEXCOORD_1", &in.uv1}}) {
        const std::vector<glm::vec2>& uv = *uvs;
        if (uv.empty()) continue;
        const bool unit = std::all_of(uv.begin(), uv.end(), [](glm::vec2 v) {
          return v.x >= 0 && v.x <= 1 && v.y >= 0 && v.y <= 1;
        });
        const json& a = accessor_of(g, prim, semantic);
        auto r = rows(g, prim["attributes"][semantic]);
        if (unit) {
          EXPECT_EQ(a["componentType"], 5123) << mesh.name;
          EXPECT_EQ(a["normalized"], true);
          for (size_t i = 0; i < r.size(); ++i)
            for (int c = 0; c < 2; ++c) EXPECT_NEAR(r[i][c] / 65535.0, uv[i][c], 0.5 / 65535.0);
        } else {  // tiled UVs stay float
          EXPECT_EQ(a["componentType"], 5126) << mesh.name;
          EXPECT_EQ(r, as_rows(uv));
        }
      }
      if (!in.colors.empty()) {
        const json& a = accessor_of(g, prim, "COLOR_0");
        EXPECT_EQ(a["componentType"], 5121);
        EXPECT_EQ(a["normalized"], true);
        EXPECT_EQ(a["type"], "VEC4");
        auto r = rows(g, prim["attributes"]["COLOR_0"]);
        for (size_t i = 0; i < r.size(); ++i)
          for (int c = 0; c < 4; ++c) EXPECT_NEAR(r[i][c] / 255.0, in.colors[i][c], 0.5 / 255.0);
      }
      EXPECT_EQ(indices_of(g, prim), in.indices);
    }
  }
  // Both nodes of glass_cube carry the grid of their mesh.
  EXPECT_EQ(g.j["nodes"][3]["translation"], g.j["nodes"][2]["translation"]);
  EXPECT_EQ(g.j["nodes"][3]["scale"], g.j["nodes"][2]["scale"]);
  // Nodes without a written mesh have none.
  EXPECT_FALSE(g.j["nodes"][6].contains("translation"));
  EXPECT_FALSE(g.j["nodes"][7].contains("scale"));
}

TEST(GltfWriter, QuantizedDegenerateMeshHasUnitScale) {
  GltfPrimitive p;
  p.positions = {{1, 2, 3}, {1, 2, 3}, {1, 2, 3}};
  p.indices = {0, 1, 2};
  Glb g = build(one_mesh({p}), kQuantize);
  EXPECT_EQ(g.j["nodes"][0]["translation"], json({1.0, 2.0, 3.0}));
  EXPECT_EQ(g.j["nodes"][0]["scale"], json({1.0, 1.0, 1.0}));
  for (const auto& r : rows(g, primitive(g, 0, 0)["attributes"]["POSITION"]))
    EXPECT_EQ(r, (std::vector<double>{0, 0, 0}));
}

std::unique_ptr<draco::Mesh> decode_draco(const Glb& g, const json& prim) {
  const json& ext = prim["extensions"]["KHR_draco_mesh_compression"];
  std::vector<uint8_t> blob = view_bytes(g, ext["bufferView"]);
  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(blob.data()), blob.size());
  draco::Decoder decoder;
  auto result = decoder.DecodeMeshFromBuffer(&buffer);
  EXPECT_TRUE(result.ok()) << result.status().error_msg_string();
  if (!result.ok()) return nullptr;
  return std::move(result).value();
}

std::vector<float> draco_value(const draco::PointAttribute& a, uint32_t point) {
  std::vector<float> v(size_t(a.num_components()));
  a.ConvertValue<float>(a.mapped_index(draco::PointIndex(point)), int8_t(v.size()), v.data());
  return v;
}

// Checks one Draco primitive against its input: the accessors describe the
// decoded mesh (counts, POSITION bounds, no bufferView), every decoded vertex
// is an input vertex within Draco's quantisation steps (positions 14 bits
// over `to_local(positions)`), and the triangles are the input's.
void expect_draco_matches(const Glb& g, const json& prim, const GltfPrimitive& in,
                          const std::function<glm::vec3(glm::vec3)>& to_local) {
  std::unique_ptr<draco::Mesh> mesh = decode_draco(g, prim);
  ASSERT_TRUE(mesh);
  const json& ext = prim["extensions"]["KHR_draco_mesh_compression"];
  EXPECT_EQ(ext["attributes"].size(), prim["attributes"].size());
  const uint32_t points = mesh->num_points();
  std::map<std::string, const draco::PointAttribute*> atts;
  const std::map<std::string, draco::GeometryAttribute::Type> types = {
      {"POSITION", draco::GeometryAttribute::POSITION},
      {"NORMAL", draco::GeometryAttribute::NORMAL},
      {"TEXCOORD_0", draco::GeometryAttribute::TEX_COORD},
      {"TEXCOORD_1", draco::GeometryAttribute::TEX_COORD},
      {"COLOR_0", draco::GeometryAttribute::COLOR},
      {"TANGENT", draco::GeometryAttribute::GENERIC}};
  for (auto& [semantic, id] : ext["attributes"].items()) {
    const draco::PointAttribute* a = mesh->GetAttributeByUniqueId(id.get<uint32_t>());
    ASSERT_TRUE(a) << semantic;
    EXPECT_EQ(a->attribute_type(), types.at(semantic)) << semantic;
    atts[semantic] = a;
    const json& acc = accessor_of(g, prim, semantic.c_str());
    EXPECT_FALSE(acc.contains("bufferView"));
    EXPECT_EQ(acc["count"], points) << semantic;
    EXPECT_EQ(acc["componentType"], 5126);
    EXPECT_EQ(component_count(acc["type"]), size_t(a->num_components()));
  }
  const json& idx = g.j["accessors"][prim["indices"].get<size_t>()];
  EXPECT_FALSE(idx.contains("bufferView"));
  EXPECT_EQ(idx["count"], mesh->num_faces() * 3);
  EXPECT_EQ(idx["componentType"], points - 1 < 65535 ? 5123 : 5125);

  // POSITION bounds: exactly those of the decoded positions.
  const draco::PointAttribute* pos = atts.at("POSITION");
  std::vector<double> lo(3, 1e30), hi(3, -1e30);
  for (uint32_t i = 0; i < points; ++i) {
    std::vector<float> v = draco_value(*pos, i);
    for (int c = 0; c < 3; ++c) {
      lo[c] = std::min(lo[c], double(v[c]));
      hi[c] = std::max(hi[c], double(v[c]));
    }
  }
  const json& pa = accessor_of(g, prim, "POSITION");
  EXPECT_EQ(pa["min"], json(lo));
  EXPECT_EQ(pa["max"], json(hi));

  // Each decoded point is one input vertex, all attributes within their steps.
  std::vector<glm::vec3> local;
  glm::vec3 llo(1e30f), lhi(-1e30f);
  for (const glm::vec3& p : in.positions) {
    local.push_back(to_local(p));
    llo = glm::min(llo, local.back());
    lhi = glm::max(lhi, local.back());
  }
  const glm::vec3 range = lhi - llo;
  const double step = std::max({range.x, range.y, range.z}) / ((1 << 14) - 1);
  auto close = [](const std::vector<float>& a, const float* b, size_t n, double tol) {
    for (size_t c = 0; c < n; ++c)
      if (std::abs(double(a[c]) - double(b[c])) > tol) return false;
    return true;
  };
  std::vector<uint32_t> input_of(points);
  for (uint32_t i = 0; i < points; ++i) {
    std::vector<float> p = draco_value(*pos, i);
    int found = -1;
    for (size_t v = 0; v < local.size() && found < 0; ++v) {
      bool same = close(p, &local[v].x, 3, step);
      if (same && atts.count("NORMAL"))
        same = close(draco_value(*atts["NORMAL"], i), &glm::normalize(in.normals[v])[0], 3, 0.01);
      if (same && atts.count("TEXCOORD_0"))
        same = close(draco_value(*atts["TEXCOORD_0"], i), &in.uv0[v].x, 2, 4.0 / 4095);
      if (same && atts.count("TEXCOORD_1"))
        same = close(draco_value(*atts["TEXCOORD_1"], i), &in.uv1[v].x, 2, 4.0 / 4095);
      if (same && atts.count("COLOR_0"))
        same = close(draco_value(*atts["COLOR_0"], i), &in.colors[v].x, 4, 1.0 / 255);
      if (same && atts.count("TANGENT"))
        same = close(draco_value(*atts["TANGENT"], i), &in.tangents[v].x, 4, 0.01);
      if (same) found = int(v);
    }
    ASSERT_GE(found, 0) << "decoded point " << i << " matches no input vertex";
    input_of[i] = uint32_t(found);
  }
  // The same triangles, each with its winding (Draco may rotate corners).
  auto normalised = [](uint32_t a, uint32_t b, uint32_t c) {
    std::tuple<uint32_t, uint32_t, uint32_t> t{a, b, c};
    for (int r = 0; r < 2; ++r) {
      std::tie(a, b, c) = std::make_tuple(b, c, a);
      t = std::min(t, std::make_tuple(a, b, c));
    }
    return t;
  };
  std::multiset<std::tuple<uint32_t, uint32_t, uint32_t>> want, got;
  for (size_t f = 0; f < in.indices.size(); f += 3)
    want.insert(normalised(in.indices[f], in.indices[f + 1], in.indices[f + 2]));
  for (uint32_t f = 0; f < mesh->num_faces(); ++f) {
    const draco::Mesh::Face& face = mesh->face(draco::FaceIndex(f));
    got.insert(normalised(input_of[face[0].value()], input_of[face[1].value()],
                          input_of[face[2].value()]));
  }
  EXPECT_EQ(got, want);
}

TEST(GltfWriter, DracoRoundTrip) {
  GltfDocument doc = kiln::samples::features_scene();
  Glb g = build(doc, kDraco);
  EXPECT_EQ(g.j["extensionsUsed"], json({"KHR_draco_mesh_compression"}));
  EXPECT_EQ(g.j["extensionsRequired"], json({"KHR_draco_mesh_compression"}));
  auto identity = [](glm::vec3 p) { return p; };
  // outlined (plain triangles), glass_cube (colours), leaves (UVs beyond 1),
  // panel (tangents, uv1).
  for (auto [m, p] : {std::pair{1, 0}, {2, 0}, {3, 0}, {4, 0}}) {
    SCOPED_TRACE(doc.meshes[size_t(m)].name);
    const json& prim = primitive(g, size_t(m), size_t(p));
    EXPECT_EQ(prim["mode"], 4);
    expect_draco_matches(g, prim, doc.meshes[size_t(m)].primitives[size_t(p)], identity);
  }
  // Lines stay plain, as does everything of the node.
  for (auto [m, p] : {std::pair{0, 0}, {1, 1}}) {
    const json& prim = primitive(g, size_t(m), size_t(p));
    EXPECT_FALSE(prim.contains("extensions"));
    EXPECT_EQ(prim["mode"], 1);
    EXPECT_EQ(indices_of(g, prim), doc.meshes[size_t(m)].primitives[size_t(p)].indices);
  }
  EXPECT_FALSE(g.j["nodes"][1].contains("translation"));
  EXPECT_EQ(primitive(g, 3, 0)["material"], 1);
}

TEST(GltfWriter, DracoCountsAreThoseOfTheDecodedMesh) {
  // Only 4 of the 70000 vertices are used: Draco drops the others, so the
  // accessors count 4 and the indices fit 16 bits.
  GltfPrimitive wide = wide_primitive(70000);
  Glb g = build(one_mesh({wide}), kDraco);
  const json& prim = primitive(g, 0, 0);
  EXPECT_EQ(accessor_of(g, prim, "POSITION")["count"], 4);
  EXPECT_EQ(g.j["accessors"][prim["indices"].get<size_t>()]["componentType"], 5123);
  expect_draco_matches(g, prim, wide, [](glm::vec3 p) { return p; });
}

TEST(GltfWriter, DracoWithQuantizationSharesTheMeshGrid) {
  GltfDocument doc = kiln::samples::features_scene();
  Glb g = build(doc, kBoth);
  EXPECT_EQ(g.j["extensionsUsed"], json({"KHR_draco_mesh_compression", "KHR_mesh_quantization"}));
  EXPECT_EQ(g.j["extensionsRequired"], g.j["extensionsUsed"]);
  // "outlined": triangles through Draco, lines quantised; the node's grid
  // applies to both, so Draco is given the positions in grid units.
  const json& node = g.j["nodes"][1];
  ASSERT_TRUE(node.contains("scale"));
  const glm::vec3 offset(node["translation"][0].get<float>(), node["translation"][1].get<float>(),
                         node["translation"][2].get<float>());
  const float s = node["scale"][0];
  expect_draco_matches(g, primitive(g, 1, 0), doc.meshes[1].primitives[0],
                       [&](glm::vec3 p) { return (p - offset) / s; });
  EXPECT_EQ(accessor_of(g, primitive(g, 1, 1), "POSITION")["componentType"], 5123);
  // Meshes Draco compresses whole keep their own space: no grid.
  EXPECT_FALSE(g.j["nodes"][2].contains("scale"));
  EXPECT_EQ(accessor_of(g, primitive(g, 2, 0), "POSITION")["componentType"], 5126);
  // Only Draco used: no quantisation extension.
  Glb cube = build(kiln::samples::textured_cube(), kBoth);
  EXPECT_EQ(cube.j["extensionsUsed"], json({"KHR_draco_mesh_compression"}));
  EXPECT_FALSE(cube.j["nodes"][0].contains("scale"));
}

TEST(GltfWriter, GltfFiles) {
  GltfDocument doc = kiln::samples::features_scene();
  for (const GltfWriteOptions& o : {GltfWriteOptions{}, kBoth}) {
    std::vector<GltfFile> files = kiln::build_gltf(doc, "features", o);
    std::vector<std::string> names;
    for (const GltfFile& f : files) names.push_back(f.name);
    EXPECT_EQ(names, (std::vector<std::string>{"features.gltf", "features.bin", "features_leaf.png",
                                               "features_bumps.png", "features_ao.png"}));
    for (size_t i = 0; i < doc.images.size(); ++i) EXPECT_EQ(files[2 + i].bytes, doc.images[i].png);

    // The same JSON as the GLB's but for where the buffer and images are:
    // the GLB's image bufferViews are its last ones, after all geometry, so
    // every other index is the same and the .bin is the GLB's BIN chunk up
    // to the first image.
    json gltf = json::parse(files[0].bytes.begin(), files[0].bytes.end());
    Glb glb = build(doc, o);
    json want = glb.j;
    size_t first_image_view = want["bufferViews"].size();
    for (json& image : want["images"]) {
      first_image_view = std::min(first_image_view, image["bufferView"].get<size_t>());
      image.erase("bufferView");
    }
    EXPECT_EQ(first_image_view, want["bufferViews"].size() - doc.images.size());
    const size_t bin_size = want["bufferViews"][first_image_view]["byteOffset"];
    want["bufferViews"].erase(want["bufferViews"].begin() + long(first_image_view),
                              want["bufferViews"].end());
    want["images"][0]["uri"] = "features_leaf.png";
    want["images"][1]["uri"] = "features_bumps.png";
    want["images"][2]["uri"] = "features_ao.png";
    want["buffers"] = json::parse(R"([{"uri": "features.bin"}])");
    want["buffers"][0]["byteLength"] = files[1].bytes.size();
    EXPECT_EQ(gltf, want);
    EXPECT_LE(files[1].bytes.size(), bin_size);
    EXPECT_GT(files[1].bytes.size() + 4, bin_size);
    EXPECT_EQ(files[1].bytes,
              std::vector<uint8_t>(glb.bin.begin(), glb.bin.begin() + long(files[1].bytes.size())));
  }

  // No binary data: no .bin and no buffer.
  std::vector<GltfFile> empty = kiln::build_gltf(GltfDocument{}, "empty");
  ASSERT_EQ(empty.size(), 1u);
  EXPECT_EQ(empty[0].name, "empty.gltf");
  EXPECT_FALSE(json::parse(empty[0].bytes.begin(), empty[0].bytes.end()).contains("buffers"));
  // Images only: the PNGs, still no .bin.
  GltfDocument images;
  images.images.push_back({"a", kiln::samples::checker_png(4, {0, 0, 0}, {1, 1, 1})});
  std::vector<GltfFile> only = kiln::build_gltf(images, "i");
  ASSERT_EQ(only.size(), 2u);
  EXPECT_EQ(only[1].name, "i_a.png");
  json j = json::parse(only[0].bytes.begin(), only[0].bytes.end());
  EXPECT_FALSE(j.contains("buffers"));
  EXPECT_EQ(j["images"],
            json::parse(R"([{"mimeType": "image/png", "name": "a", "uri": "i_a.png"}])"));
  // A stem that is not URI-safe is escaped in the URIs, not in the file names.
  std::vector<GltfFile> spaced = kiln::build_gltf(kiln::samples::textured_cube(), "my cube");
  ASSERT_EQ(spaced.size(), 3u);
  EXPECT_EQ(spaced[1].name, "my cube.bin");
  EXPECT_EQ(spaced[2].name, "my cube_checker.png");
  json s = json::parse(spaced[0].bytes.begin(), spaced[0].bytes.end());
  EXPECT_EQ(s["buffers"][0]["uri"], "my%20cube.bin");
  EXPECT_EQ(s["images"][0]["uri"], "my%20cube_checker.png");
}

TEST(GltfWriter, GltfRejectsBadNames) {
  GltfDocument doc = kiln::samples::textured_cube();
  auto err = [&](const GltfDocument& d, const std::string& stem) {
    return error_of([&] { kiln::build_gltf(d, stem); });
  };
  EXPECT_EQ(err(doc, ""), "glTF: stem '' is not a file name");
  EXPECT_EQ(err(doc, "a/b"), "glTF: stem 'a/b' is not a file name");
  GltfDocument d = doc;
  d.images[0].name = "";
  EXPECT_EQ(err(d, "cube"), "glTF: image 0 has no name, which .gltf output needs");
  d.images[0].name = "check er";
  EXPECT_EQ(err(d, "cube"),
            "glTF: image 'check er': names are made of A-Z, a-z, 0-9, '_', '.' and '-'");
  d.images[0].name = "a/b";
  EXPECT_NE(err(d, "cube").find("names are made of"), std::string::npos);
  d.images[0].name = "Ok_1.2-3";
  EXPECT_EQ(err(d, "cube"), "(no error)");
  d.images.push_back(d.images[0]);
  EXPECT_EQ(err(d, "cube"), "glTF: two images are named 'Ok_1.2-3'");
  // GLB output does not need image names.
  EXPECT_EQ(error_of([&] { kiln::build_glb(d); }), "(no error)");
}

TEST(GltfWriter, RejectsInconsistentDocuments) {
  GltfDocument base = kiln::samples::one_node_per_mesh(
      "",
      {{"ball", {GltfPrimitive{}, GltfPrimitive{}, kiln::samples::cube_primitive(-1)}, nullptr}});
  auto err = [](const GltfDocument& d) { return error_of([&] { kiln::build_glb(d); }); };
  auto edit = [&](const std::function<void(GltfPrimitive&)>& f) {
    GltfDocument d = base;
    f(d.meshes[0].primitives[2]);
    return err(d);
  };
  const std::string at = "glTF: mesh 'ball' primitive 2: ";
  EXPECT_EQ(err(base), "(no error)");
  EXPECT_EQ(edit([](GltfPrimitive& p) { p.indices.back() = 24; }),
            at + "index 24 out of range for 24 positions");
  EXPECT_EQ(edit([](GltfPrimitive& p) { p.indices.pop_back(); }),
            at + "35 indices is not a whole number of triangles");
  EXPECT_EQ(edit([](GltfPrimitive& p) { p.normals.pop_back(); }),
            at + "23 normals for 24 positions");
  EXPECT_EQ(edit([](GltfPrimitive& p) { p.tangents.resize(2); }),
            at + "2 tangents for 24 positions");
  EXPECT_EQ(edit([](GltfPrimitive& p) { p.uv0.push_back({}); }),
            at + "25 uv0 values for 24 positions");
  EXPECT_EQ(edit([](GltfPrimitive& p) { p.uv1.resize(3); }), at + "3 uv1 values for 24 positions");
  EXPECT_EQ(edit([](GltfPrimitive& p) { p.colors.resize(1); }), at + "1 colors for 24 positions");
  EXPECT_EQ(edit([](GltfPrimitive& p) {
              p.uv1 = p.uv0;
              p.uv0.clear();
            }),
            at + "uv1 without uv0");
  EXPECT_EQ(edit([](GltfPrimitive& p) { p.material = 0; }), at + "material 0 does not exist");
  EXPECT_EQ(edit([](GltfPrimitive& p) { p.material = -2; }), at + "material -2 does not exist");
  EXPECT_EQ(edit([](GltfPrimitive& p) { p.positions[3].y = std::nanf(""); }),
            at + "position of vertex 3 is not finite");
  EXPECT_EQ(edit([](GltfPrimitive& p) { p.uv0[5].x = INFINITY; }),
            at + "uv0 of vertex 5 is not finite");
  EXPECT_EQ(edit([](GltfPrimitive& p) {
              p.uv1 = p.uv0;
              p.uv1[7].y = std::nanf("");
            }),
            at + "uv1 of vertex 7 is not finite");
  EXPECT_EQ(edit([](GltfPrimitive& p) {
              p.colors.assign(24, glm::vec4(1.0f));
              p.colors[1].a = -INFINITY;
            }),
            at + "color of vertex 1 is not finite");
  // Primitives without indices are checked all the same.
  {
    GltfDocument d = base;
    d.meshes[0].primitives[0].normals.resize(1);
    EXPECT_EQ(err(d), "glTF: mesh 'ball' primitive 0: 1 normals for 0 positions");
  }
  // Unnamed meshes, nodes and materials go by their index.
  {
    GltfDocument d = base;
    d.meshes.insert(d.meshes.begin(), GltfMesh{"", {wide_primitive(3)}, nullptr});
    d.meshes[0].primitives[0].indices[0] = 9;
    EXPECT_EQ(err(d), "glTF: mesh 0 primitive 0: index 9 out of range for 3 positions");
  }
  {
    GltfDocument d = base;
    d.nodes.push_back({"spare", 1, nullptr});
    EXPECT_EQ(err(d), "glTF: node 'spare': mesh 1 does not exist");
    d.nodes.back() = {"", -3, nullptr};
    EXPECT_EQ(err(d), "glTF: node 1: mesh -3 does not exist");
  }
  {
    GltfDocument d = base;
    GltfMaterial m;
    m.name = "stone";
    m.normal_image = 0;
    d.materials.push_back(m);
    EXPECT_EQ(err(d), "glTF: material 'stone': normal image 0 does not exist");
    d.materials[0] = GltfMaterial{};
    d.materials[0].base_color_image = -2;
    EXPECT_EQ(err(d), "glTF: material 0: base color image -2 does not exist");
    for (auto [slot, name] : std::vector<std::pair<int GltfMaterial::*, std::string>>{
             {&GltfMaterial::metallic_roughness_image, "metallic-roughness"},
             {&GltfMaterial::occlusion_image, "occlusion"},
             {&GltfMaterial::emissive_image, "emissive"}}) {
      d.materials[0] = GltfMaterial{};
      d.materials[0].*slot = 4;
      EXPECT_EQ(err(d), "glTF: material 0: " + name + " image 4 does not exist");
    }
  }
  {
    GltfDocument d = base;
    d.images.push_back({"", {}});
    EXPECT_EQ(err(d), "glTF: image 0 has no data");
    d.images[0].name = "bark";
    EXPECT_EQ(err(d), "glTF: image 'bark' has no data");
    EXPECT_EQ(error_of([&] { kiln::build_gltf(d, "x"); }), "glTF: image 'bark' has no data");
  }
  // Lines are whole pairs of indices.
  EXPECT_EQ(edit([](GltfPrimitive& p) {
              p.mode = GltfMode::lines;
              p.indices.resize(35);
            }),
            at + "35 indices is not a whole number of lines");
}

TEST(GltfWriter, DracoRejectsAllDegenerateTriangles) {
  GltfPrimitive p;
  p.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  p.indices = {0, 0, 1, 1, 2, 2};
  GltfDocument d = one_mesh({p}, "flat");
  EXPECT_EQ(error_of([&] { kiln::build_glb(d); }), "(no error)");
  EXPECT_EQ(error_of([&] { kiln::build_glb(d, kDraco); }),
            "glTF: mesh 'flat' primitive 0: Draco could not encode: All triangles are degenerate.");
}

TEST(GlbSummary, CountsTheCube) {
  std::vector<uint8_t> glb = kiln::build_glb(kiln::samples::textured_cube());
  nlohmann::json s = kiln::summarize_glb(glb);
  EXPECT_EQ(s, nlohmann::json({{"meshes", 1},
                               {"primitives", 1},
                               {"vertices", 24},
                               {"triangles", 12},
                               {"lines", 0},
                               {"materials", {"checker"}},
                               {"images", 1},
                               {"bytes", glb.size()},
                               {"generator", "kiln"}}));
}

TEST(GlbSummary, CountsTheMixedScene) {
  nlohmann::json s = kiln::summarize_glb(kiln::build_glb(kiln::samples::mixed_scene()));
  EXPECT_EQ(s["meshes"], 3);
  EXPECT_EQ(s["primitives"], 3);  // the empty primitive is not written
  EXPECT_EQ(s["vertices"], 24 + 257 * 257 + 3);
  EXPECT_EQ(s["triangles"], 12 + 256 * 256 * 2 + 1);
  EXPECT_EQ(s["materials"], nlohmann::json({"full", "plain", ""}));
  EXPECT_EQ(s["images"], 3);
}

TEST(GlbSummary, CountsQuantizedAndDracoPreviews) {
  nlohmann::json q =
      kiln::summarize_glb(kiln::build_glb(kiln::samples::textured_cube(), kQuantize));
  EXPECT_EQ(q["vertices"], 24);
  EXPECT_EQ(q["triangles"], 12);
  // Lines are not triangles.
  nlohmann::json s = kiln::summarize_glb(kiln::build_glb(kiln::samples::features_scene()));
  EXPECT_EQ(s["primitives"], 6);
  EXPECT_EQ(s["triangles"], 12 + 12 + 32 + 8);
  EXPECT_GT(s["lines"].get<int>(), 0);
  // Draco primitives have accessors without data; the counts are still theirs.
  nlohmann::json d = kiln::summarize_glb(kiln::build_glb(kiln::samples::features_scene(), kDraco));
  EXPECT_EQ(d["primitives"], s["primitives"]);
  EXPECT_EQ(d["triangles"], s["triangles"]);
  EXPECT_EQ(d["lines"], s["lines"]);
}

TEST(GlbSummary, EmptyScene) {
  nlohmann::json s = kiln::summarize_glb(kiln::build_glb(GltfDocument{}));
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

namespace {

// `d` with every mesh replaced by its encode_gltf_mesh, materials as they were.
GltfDocument with_encoded_meshes(GltfDocument d, const GltfWriteOptions& o) {
  for (GltfMesh& m : d.meshes) {
    auto encoded = std::make_shared<const kiln::GltfEncodedMesh>(
        kiln::encode_gltf_mesh(m, d.materials.size(), o));
    m.encoded_materials = encoded->materials;
    m.encoded = std::move(encoded);
    m.primitives.clear();
  }
  return d;
}

TEST(GltfEncodedMesh, PlacingEncodedMeshesWritesTheSameBytesAsEncodingThemInPlace) {
  for (const kiln::samples::NamedDocument& d : kiln::samples::all_documents())
    for (const GltfWriteOptions& o : {GltfWriteOptions{}, kDraco, kQuantize, kBoth}) {
      SCOPED_TRACE(std::string(d.stem) + (o.draco ? " draco" : "") +
                   (o.quantize ? " quantize" : ""));
      EXPECT_EQ(kiln::build_glb(with_encoded_meshes(d.document, o), o),
                kiln::build_glb(d.document, o));
    }
}

TEST(GltfEncodedMesh, OneEncodedMeshInTwoDocumentsKeepsItsBytesAndTakesEachOnesMaterials) {
  const GltfDocument cube = kiln::samples::textured_cube();
  auto encoded = std::make_shared<const kiln::GltfEncodedMesh>(
      kiln::encode_gltf_mesh(cube.meshes.at(0), cube.materials.size(), kDraco));
  // A second document: another mesh first and a material before the cube's.
  GltfDocument other;
  other.materials = {GltfMaterial{.name = "first"}, GltfMaterial{.name = "second"}};
  other.meshes.push_back(GltfMesh{"wire", {kiln::samples::cube_edges()}, nullptr});
  GltfMesh placed{"cube", {}, nullptr};
  placed.encoded = encoded;
  placed.encoded_materials = {1};
  other.meshes.push_back(placed);
  other.nodes = {GltfNode{"wire", 0, nullptr}, GltfNode{"cube", 1, nullptr}};
  const Glb g = build(other, kDraco);
  const json& prim = g.j["meshes"][1]["primitives"][0];
  EXPECT_EQ(prim["material"], 1);
  // The Draco blob is the encoded mesh's, byte for byte, wherever it went.
  const int view = prim["extensions"]["KHR_draco_mesh_compression"]["bufferView"];
  const json& ev = encoded->views.at(0);
  const std::vector<uint8_t> blob(encoded->bytes.begin() + long(ev["byteOffset"].get<size_t>()),
                                  encoded->bytes.begin() + long(ev["byteOffset"].get<size_t>() +
                                                                ev["byteLength"].get<size_t>()));
  EXPECT_EQ(view_bytes(g, view), blob);
  // Materials must exist in the document that places the mesh.
  other.meshes[1].encoded_materials = {2};
  EXPECT_THROW(kiln::build_glb(other, kDraco), std::runtime_error);
  other.meshes[1].encoded_materials = {};
  EXPECT_THROW(kiln::build_glb(other, kDraco), std::runtime_error);
}

}  // namespace
