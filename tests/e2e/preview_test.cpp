// End-to-end: the glTF previews `kiln bake` writes, read back from the files.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "formats/gltf/gltf_writer.h"
#include "formats/io/atomic_file.h"
#include "formats/pack/pack_reader.h"
#include "packer/pack_records.h"
#include "support/glb_reading.h"
#include "support/run_kiln.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using kiln::test::kiln;
using kiln::test::kSamples;
using kiln::test::parse_glb;
using kiln::test::RunResult;
using kiln::test::slurp;
using nlohmann::json;

const fs::path kAssets = fs::path(KILN_SOURCE_DIR) / "assets";

struct Bake {
  kiln::test::TempDir dir;
  json report;
  fs::path out() const { return dir.path() / "out"; }
  kiln::test::Glb glb(const std::string& name) const {
    return parse_glb(slurp(out() / (name + ".glb")));
  }
  // The report entry of export `name`.
  const json& export_entry(const std::string& name) const {
    for (const json& e : report["exports"])
      if (e["name"] == name) return e;
    throw std::runtime_error("no export " + name);
  }
};

// Bakes `project` with `flags`; fails the test when the bake fails.
void bake(Bake& b, const fs::path& project, std::vector<std::string> flags = {}) {
  std::vector<std::string> args = {"bake",
                                   project.string(),
                                   "--root",
                                   kSamples,
                                   "-q",
                                   "-o",
                                   b.out().string(),
                                   "--report",
                                   (b.dir.path() / "report.json").string()};
  args.insert(args.end(), flags.begin(), flags.end());
  RunResult r = kiln(args);
  ASSERT_EQ(r.code, 0) << r.err;
  b.report = json::parse(slurp(b.dir.path() / "report.json"));
}

std::map<std::string, std::string> programs_of(const fs::path& project) {
  std::map<std::string, std::string> out;
  const json doc = json::parse(slurp(project));
  for (const json& x : doc["exports"])
    if (x.contains("mesh")) out[x["name"]] = x.value("program", "static");
  return out;
}

bool contains(const json& array, const std::string& value) {
  return array.is_array() && std::find(array.begin(), array.end(), value) != array.end();
}

TEST(Preview, EveryProgramIsDrawnAsItsProgramMadeIt) {
  const fs::path project = kAssets / "programs/programs.kiln.json";
  Bake b;
  bake(b, project);
  std::map<std::string, std::string> op_hash;
  for (const json& op : b.report["ops"]) op_hash[op["id"]] = op["hash"];
  const auto programs = programs_of(project);
  ASSERT_EQ(programs.size(), 9u);
  for (const auto& [name, program] : programs) {
    SCOPED_TRACE(name);
    const kiln::test::Glb g = b.glb(name);
    ASSERT_EQ(g.json["meshes"].size(), 1u);
    const json& mesh = g.json["meshes"][0];
    EXPECT_EQ(mesh["name"], name);
    EXPECT_EQ(g.json["nodes"][0]["name"], name);
    EXPECT_EQ(mesh["extras"]["program"], program);
    const std::string op = mesh["extras"]["op"];
    EXPECT_EQ(mesh["extras"]["op_hash"], op_hash.at(op));
    const bool lines = program == "thicklines" || program == "outlines" || program == "finns";
    ASSERT_FALSE(mesh["primitives"].empty());
    for (const json& p : mesh["primitives"]) {
      EXPECT_EQ(p.value("mode", 4), lines ? 1 : 4);
      const json& attrs = p["attributes"];
      if (lines || program == "shadow") {
        EXPECT_FALSE(attrs.contains("NORMAL"));
      } else {
        EXPECT_TRUE(attrs.contains("NORMAL"));
      }
      if (program == "shadow") {
        EXPECT_FALSE(p.contains("material"));
      }
      const int64_t vertices = g.json["accessors"][attrs["POSITION"].get<int>()]["count"];
      const int64_t indices = g.json["accessors"][p["indices"].get<int>()]["count"];
      if (program == "sprites" || program == "trees") {
        EXPECT_EQ(vertices % 4, 0);
        EXPECT_EQ(indices, vertices / 4 * 6);  // two triangles per quad
      }
      if (lines) {
        EXPECT_EQ(indices % 2, 0);
      }
    }
  }
}

TEST(Preview, ReportBoundsAreThePositionBoundsOfThePreview) {
  Bake b;
  bake(b, kAssets / "demo/demo.kiln.json");
  for (const std::string name : {"ball", "plinth"}) {
    SCOPED_TRACE(name);
    const kiln::test::Glb g = b.glb(name);
    std::vector<double> lo(3, 1e30), hi(3, -1e30);
    for (const json& p : g.json["meshes"][0]["primitives"]) {
      const json& a = g.json["accessors"][p["attributes"]["POSITION"].get<int>()];
      for (int i = 0; i < 3; ++i) {
        lo[i] = std::min(lo[i], a["min"][i].get<double>());
        hi[i] = std::max(hi[i], a["max"][i].get<double>());
      }
    }
    const json& bounds = b.export_entry(name)["bounds"];
    EXPECT_EQ(bounds["min"].get<std::vector<double>>(), lo);
    EXPECT_EQ(bounds["max"].get<std::vector<double>>(), hi);
  }
}

// The scene shows what a game's colour pass draws: every mesh export but the
// shadow-volume input, which feeds a stencil pass and, drawn in place, would
// hide the meshes it shadows.
TEST(Preview, SceneHoldsEveryDrawnMeshExportAsANodeAndNoShadowInput) {
  const fs::path project = kAssets / "programs/programs.kiln.json";
  Bake b;
  bake(b, project);
  const auto programs = programs_of(project);
  const kiln::test::Glb g = b.glb("programs.scene");
  std::vector<std::string> nodes, expected;
  for (const json& n : g.json["nodes"]) nodes.push_back(n["name"]);
  std::vector<double> lo(3, 1e30), hi(3, -1e30);
  size_t shadows = 0;
  for (const json& e : b.report["exports"]) {
    if (!e.contains("bounds")) continue;
    if (programs.at(e["name"]) == "shadow") {
      ++shadows;
      // Still in its own file, for whoever builds shadow volumes from it.
      EXPECT_TRUE(fs::exists(b.out() / (e["name"].get<std::string>() + ".glb")));
      continue;
    }
    expected.push_back(e["name"]);
    for (int i = 0; i < 3; ++i) {
      lo[i] = std::min(lo[i], e["bounds"]["min"][i].get<double>());
      hi[i] = std::max(hi[i], e["bounds"]["max"][i].get<double>());
    }
  }
  EXPECT_EQ(shadows, 1u) << "the sample has one shadow export";
  EXPECT_EQ(nodes, expected);
  for (const json& m : g.json["meshes"]) EXPECT_NE(m["extras"]["program"], "shadow") << m["name"];
  EXPECT_EQ(g.json["scenes"][0]["nodes"].size(), expected.size());
  EXPECT_EQ(g.json["scenes"][0]["name"], "programs");
  const json& scene = b.report["projects"][0]["scene"];
  EXPECT_EQ(fs::path(scene["path"].get<std::string>()).filename(), "programs.scene.glb");
  EXPECT_EQ(scene["bounds"]["min"].get<std::vector<double>>(), lo);
  EXPECT_EQ(scene["bounds"]["max"].get<std::vector<double>>(), hi);
  // One material and its images, shared by every export that uses them.
  EXPECT_EQ(g.json["materials"].size(), b.glb("rock").json["materials"].size() + 1)
      << "stone, and stone_lines for the line programs";
}

// The bytes of every buffer view a primitive reads: its accessors' views in
// attribute order, then its indices' and its Draco blob's.
std::vector<std::string> primitive_bytes(const kiln::test::Glb& g, const json& prim) {
  auto view = [&](int index) {
    const json& v = g.json["bufferViews"].at(size_t(index));
    const size_t at = v.value("byteOffset", size_t(0)), n = v["byteLength"];
    return std::string(g.bin.begin() + long(at), g.bin.begin() + long(at + n));
  };
  std::vector<int> accessors;
  for (const auto& [semantic, index] : prim["attributes"].items()) accessors.push_back(index);
  accessors.push_back(prim["indices"]);
  std::vector<std::string> out;
  for (int a : accessors) {
    const json& accessor = g.json["accessors"].at(size_t(a));
    out.push_back(accessor.contains("bufferView") ? view(accessor["bufferView"]) : accessor.dump());
  }
  if (prim.contains("extensions"))
    out.push_back(view(prim["extensions"]["KHR_draco_mesh_compression"]["bufferView"]));
  return out;
}

TEST(Preview, TheSceneHoldsTheExportsEncodedMeshesByteForByte) {
  const fs::path project = kAssets / "programs/programs.kiln.json";
  for (const std::vector<std::string>& flags : {std::vector<std::string>{"--no-cache"},
                                                {"--no-cache", "--preview-draco"},
                                                {"--no-cache", "--preview-quantize"}}) {
    SCOPED_TRACE(flags.back());
    Bake b;
    bake(b, project, flags);
    const kiln::test::Glb scene = b.glb("programs.scene");
    size_t compared = 0;
    for (const json& mesh : scene.json["meshes"]) {
      const std::string name = mesh["name"];
      const kiln::test::Glb own = b.glb(name);
      ASSERT_EQ(own.json["meshes"].size(), 1u);
      const json& own_mesh = own.json["meshes"][0];
      ASSERT_EQ(mesh["primitives"].size(), own_mesh["primitives"].size()) << name;
      for (size_t k = 0; k < mesh["primitives"].size(); ++k) {
        EXPECT_EQ(primitive_bytes(scene, mesh["primitives"][k]),
                  primitive_bytes(own, own_mesh["primitives"][k]))
            << name << " primitive " << k;
        ++compared;
      }
    }
    EXPECT_GE(compared, 8u);
    // Each mesh export's preview mesh was encoded once, for its file and the scene.
    EXPECT_EQ(b.report["projects"][0]["preview_meshes_encoded"], programs_of(project).size());
  }
}

TEST(Preview, GltfFlagWritesGltfWithItsBinAndImages) {
  Bake b;
  bake(b, kAssets / "demo/demo.kiln.json", {"--gltf"});
  const json gltf = json::parse(slurp(b.out() / "ball.gltf"));
  const json& buffer = gltf["buffers"][0];
  const fs::path bin = b.out() / buffer["uri"].get<std::string>();
  EXPECT_EQ(bin.filename(), "ball.bin");
  EXPECT_EQ(fs::file_size(bin), buffer["byteLength"].get<uint64_t>());
  ASSERT_FALSE(gltf["images"].empty());
  std::set<std::string> listed;
  for (const json& f : b.export_entry("ball")["files"])
    listed.insert(fs::path(f["path"].get<std::string>()).filename().string());
  for (const json& image : gltf["images"]) {
    const std::string uri = image["uri"];
    EXPECT_TRUE(uri.starts_with("ball_")) << uri;
    EXPECT_EQ(slurp(b.out() / uri).substr(1, 3), "PNG") << uri;
    EXPECT_TRUE(listed.count(uri)) << uri << " is in the report";
  }
  EXPECT_TRUE(listed.count("ball.glb") && listed.count("ball.gltf") && listed.count("ball.bin"));
  EXPECT_TRUE(fs::exists(b.out() / "demo.scene.gltf"));
}

TEST(Preview, DracoAndQuantizeDeclareAndUseTheirExtensions) {
  Bake d;
  bake(d, kAssets / "demo/demo.kiln.json", {"--preview-draco"});
  const kiln::test::Glb draco = d.glb("ball");
  EXPECT_TRUE(contains(draco.json["extensionsRequired"], "KHR_draco_mesh_compression"));
  for (const json& p : draco.json["meshes"][0]["primitives"])
    EXPECT_TRUE(p["extensions"].contains("KHR_draco_mesh_compression"));

  Bake q;
  bake(q, kAssets / "demo/demo.kiln.json", {"--preview-quantize"});
  const kiln::test::Glb quant = q.glb("ball");
  EXPECT_TRUE(contains(quant.json["extensionsRequired"], "KHR_mesh_quantization"));
  const json& p = quant.json["meshes"][0]["primitives"][0];
  EXPECT_EQ(quant.json["accessors"][p["attributes"]["POSITION"].get<int>()]["componentType"], 5123);
  EXPECT_TRUE(quant.json["nodes"][0].contains("scale"));

  Bake plain;
  bake(plain, kAssets / "demo/demo.kiln.json");
  // The geometry is smaller either way (the images are the same bytes).
  EXPECT_LT(fs::file_size(d.out() / "ball.glb"), fs::file_size(plain.out() / "ball.glb"));
  EXPECT_LT(fs::file_size(q.out() / "ball.glb"), fs::file_size(plain.out() / "ball.glb"));
}

TEST(Preview, NormalMapsGetTangentsAndMaterialsTheirAlphaMode) {
  Bake b;
  bake(b, kAssets / "materials/materials.kiln.json");
  for (const std::string name : {"wall", "wall_tangents"}) {
    SCOPED_TRACE(name);
    const kiln::test::Glb g = b.glb(name);
    const json& material = g.json["materials"][0];
    EXPECT_TRUE(material.contains("normalTexture"));
    EXPECT_TRUE(material.contains("occlusionTexture"));
    EXPECT_TRUE(material["pbrMetallicRoughness"].contains("metallicRoughnessTexture"));
    const json& p = g.json["meshes"][0]["primitives"][0];
    ASSERT_TRUE(p["attributes"].contains("TANGENT"));
    const std::vector<float> t =
        kiln::test::read_float_accessor(g, p["attributes"]["TANGENT"].get<int>());
    ASSERT_FALSE(t.empty());
    for (size_t i = 0; i < t.size(); i += 4) {
      EXPECT_NEAR(std::sqrt(t[i] * t[i] + t[i + 1] * t[i + 1] + t[i + 2] * t[i + 2]), 1.0, 1e-4);
      EXPECT_EQ(std::abs(t[i + 3]), 1.0f);
    }
  }
  // The wall exported with the mesh's own MikkTSpace tangents and the one
  // whose preview computes them agree.
  const kiln::test::Glb a = b.glb("wall"), c = b.glb("wall_tangents");
  const json& pa = a.json["meshes"][0]["primitives"][0];
  const json& pc = c.json["meshes"][0]["primitives"][0];
  const auto ta = kiln::test::read_float_accessor(a, pa["attributes"]["TANGENT"].get<int>());
  const auto tc = kiln::test::read_float_accessor(c, pc["attributes"]["TANGENT"].get<int>());
  ASSERT_EQ(ta.size(), tc.size());
  for (size_t i = 0; i < ta.size(); ++i) EXPECT_NEAR(ta[i], tc[i], 1e-2) << i;

  EXPECT_FALSE(b.glb("wall").json["materials"][0].contains("alphaMode"));
  const json bubble = b.glb("bubble").json["materials"][0];
  EXPECT_EQ(bubble["alphaMode"], "BLEND");
  EXPECT_EQ(bubble["doubleSided"], true);
  const json fence = b.glb("fence").json["materials"][0];
  EXPECT_EQ(fence["alphaMode"], "MASK");
  EXPECT_EQ(fence["alphaCutoff"], 0.4);
  EXPECT_FALSE(b.glb("bubble").json["meshes"][0]["primitives"][0]["attributes"].contains("TANGENT"))
      << "no normal map, no tangents";
}

TEST(Preview, PreviewsAreByteIdenticalAcrossThreadCounts) {
  for (const fs::path& project :
       {kAssets / "programs/programs.kiln.json", kAssets / "materials/materials.kiln.json"}) {
    SCOPED_TRACE(project.string());
    Bake one, three;
    bake(one, project, {"-j", "1", "--gltf", "--preview-draco"});
    bake(three, project, {"-j", "3", "--gltf", "--preview-draco"});
    const auto files = kiln::test::files_in(one.out());
    ASSERT_EQ(files.size(), kiln::test::files_in(three.out()).size());
    for (const fs::path& f : files)
      EXPECT_TRUE(slurp(f) == slurp(three.out() / f.filename())) << f.filename();
  }
}

TEST(Preview, TwoOutputsOfOneNameAreAnErrorNamingTheExport) {
  kiln::test::TempDir dir;
  const fs::path project = dir.path() / "clash.kiln.json";
  std::ofstream(project) << R"({"kiln": 1, "name": "clash",
    "ops": [{"id": "box", "op": "mesh.cube"}, {"id": "t", "op": "texture.flat"}],
    "exports": [{"name": "box", "mesh": "box"}, {"name": "clash.scene", "mesh": "box"},
                {"name": "box_x", "texture": "t"}]})";
  RunResult r = kiln({"bake", project.string(), "-o", (dir.path() / "out").string()});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("/exports/1"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("clash.scene.glb would be written twice"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir.path() / "out" / "box.glb")) << "nothing is written";
}

// Looks that cannot work are warned of at the parameter or export to change,
// and the bake still succeeds: a mask whose alpha never drops below its
// cutoff (solid quads), a blend that is opaque everywhere, and textured
// materials on vertices without UVs (one texel everywhere), whether the mesh
// has none or the export's vertex layout leaves them out.
TEST(Preview, LooksThatCannotWorkAreWarnedAtTheirPointers) {
  kiln::test::TempDir dir;
  std::ofstream(dir.path() / "flat.obj") << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
  const fs::path project = dir.path() / "looks.kiln.json";
  std::ofstream(project) << R"({"kiln": 1, "name": "looks",
    "ops": [
      {"id": "opaque", "op": "texture.flat", "params": {"width": 8, "height": 8, "color": "#ff8800ff"}},
      {"id": "cutout", "op": "material", "in": {"base_color": "opaque"},
       "params": {"alpha_mode": "mask", "alpha_cutoff": 0.5}},
      {"id": "pane", "op": "material", "params": {"alpha_mode": "blend"}},
      {"id": "painted", "op": "material", "in": {"base_color": "opaque"}},
      {"id": "grid", "op": "mesh.grid"},
      {"id": "bare", "op": "mesh.import", "params": {"file": "flat.obj"}}
    ],
    "exports": [
      {"name": "fence", "mesh": "grid", "materials": ["cutout"]},
      {"name": "window", "mesh": "grid", "materials": ["pane"]},
      {"name": "bare", "mesh": "bare", "materials": ["painted"]},
      {"name": "stripped", "mesh": "grid", "materials": ["painted"],
       "vertex": {"attributes": ["position", "normal"]}}
    ]})";
  Bake b;
  std::vector<std::string> args = {"bake",     project.string(),
                                   "-o",       b.out().string(),
                                   "--report", (b.dir.path() / "report.json").string()};
  RunResult r = kiln(args);
  ASSERT_EQ(r.code, 0) << r.err;
  auto warned = [&](const std::string& where, const std::string& what) {
    for (size_t at = r.err.find(where); at != std::string::npos; at = r.err.find(where, at + 1)) {
      const size_t end = r.err.find('\n', at);
      const std::string line = r.err.substr(at, end == std::string::npos ? end : end - at);
      if (line.find(what) != std::string::npos) return true;
    }
    return false;
  };
  EXPECT_TRUE(warned("/ops/1/params/alpha_mode", "never drops below alpha_cutoff 0.5")) << r.err;
  EXPECT_TRUE(warned("/ops/2/params/alpha_mode", "opaque everywhere")) << r.err;
  EXPECT_TRUE(warned("/exports/2/materials/0", "mesh 'bare' has no UVs")) << r.err;
  EXPECT_TRUE(warned("/exports/3/materials/0", "leave out uv0")) << r.err;
  EXPECT_FALSE(warned("/exports/0/materials/0", "single texel")) << r.err;
  EXPECT_NE(r.err.find("looks.kiln.json:"), std::string::npos) << r.err;
  // The report carries the op's warning in its log, with the parameter.
  const json report = json::parse(slurp(b.dir.path() / "report.json"));
  bool logged = false;
  for (const json& op : report["ops"])
    if (op["id"] == "cutout")
      for (const json& line : op.value("log", json::array()))
        logged |= line.value("param", "") == "alpha_mode";
  EXPECT_TRUE(logged) << report.dump(2);
  EXPECT_TRUE(fs::exists(b.out() / "looks.kpack"));
}

// An export that sets nothing keeps every attribute the mesh has: an imported
// mesh with two UV sets, given ambient-occlusion colours and MikkTSpace
// tangents, reaches the pack as compact attributes stored meshopt_zstd and
// the preview (its material has a normal map) with all of them.
TEST(Preview, ADefaultExportKeepsEveryAttributeOfTheMesh) {
  kiln::test::TempDir dir;
  kiln::GltfPrimitive quad;
  quad.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  quad.normals.assign(4, glm::vec3(0, 0, 1));
  quad.uv0 = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  quad.uv1 = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  quad.indices = {0, 1, 2, 0, 2, 3};
  kiln::GltfDocument doc;
  doc.nodes.push_back({"quad", 0, nullptr});
  doc.meshes.push_back({"quad", {std::move(quad)}, nullptr});
  kiln::write_file_atomic(dir.path() / "quad.glb", std::span<const uint8_t>(kiln::build_glb(doc)));
  const fs::path project = dir.path() / "attrs.kiln.json";
  std::ofstream(project) << R"({"kiln": 1, "name": "attrs",
    "ops": [
      {"id": "height", "op": "texture.gradient", "params": {"width": 16, "height": 16}},
      {"id": "bumps", "op": "texture.normals", "in": {"in": "height"}},
      {"id": "bumpy", "op": "material", "in": {"normal": "bumps"}},
      {"id": "quad", "op": "mesh.import", "params": {"file": "quad.glb"}},
      {"id": "block", "op": "mesh.cube"},
      {"id": "shaded", "op": "mesh.ao", "in": {"in": "quad", "occluders": ["block"]}},
      {"id": "framed", "op": "mesh.tangents", "in": {"in": "shaded"}}
    ],
    "exports": [{"name": "quad", "mesh": "framed", "materials": ["bumpy"]}]})";
  Bake b;
  const RunResult r = kiln({"bake", project.string(), "-q", "-o", b.out().string()});
  ASSERT_EQ(r.code, 0) << r.err;

  const kiln::PackReader pack = kiln::PackReader::open(b.out() / "attrs.kpack");
  const size_t chunk = pack.find("geo/quad/0").value();
  EXPECT_EQ(pack.chunk(chunk).codec, kiln::Codec::MeshoptZstd);
  const kiln::GeoBuffer geo = kiln::decode_geobuffer(pack.decode(chunk));
  std::vector<std::pair<std::string, kiln::VertexFormat>> layout;
  for (const kiln::VertexAttribute& a : geo.layout.attributes)
    layout.emplace_back(a.semantic, a.format);
  const std::vector<std::pair<std::string, kiln::VertexFormat>> want = {
      {"position", kiln::VertexFormat::Unorm16x4}, {"normal", kiln::VertexFormat::Snorm16x2},
      {"tangent", kiln::VertexFormat::Snorm8x4},   {"uv0", kiln::VertexFormat::Float16x2},
      {"uv1", kiln::VertexFormat::Float16x2},      {"color0", kiln::VertexFormat::Unorm8x4}};
  EXPECT_EQ(layout, want);

  const kiln::test::Glb g = b.glb("quad");
  const json& attributes = g.json["meshes"][0]["primitives"][0]["attributes"];
  for (const char* a : {"POSITION", "NORMAL", "TANGENT", "TEXCOORD_0", "TEXCOORD_1", "COLOR_0"})
    EXPECT_TRUE(attributes.contains(a)) << a << " " << attributes.dump();
  // The block occludes a corner of the quad: the colours carry the occlusion.
  const std::vector<float> colors =
      kiln::test::read_float_accessor(g, attributes["COLOR_0"].get<int>());
  const std::vector<float> uv1 =
      kiln::test::read_float_accessor(g, attributes["TEXCOORD_1"].get<int>());
  EXPECT_LT(*std::min_element(colors.begin(), colors.end()), 0.95f);
  EXPECT_EQ(*std::max_element(uv1.begin(), uv1.end()), 2.0f);
}

}  // namespace
