// End-to-end: the real `kiln` binary on real projects, as a user runs it.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/run_kiln.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using kiln::test::files_in;
using kiln::test::kiln;
using kiln::test::kSamples;
using kiln::test::quote;
using kiln::test::run_command;
using kiln::test::RunResult;
using kiln::test::slurp;

std::vector<fs::path> asset_projects() {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(fs::path(KILN_SOURCE_DIR) / "assets"))
    if (e.is_regular_file() && e.path().string().ends_with(".kiln.json")) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

const fs::path kDemo = fs::path(KILN_SOURCE_DIR) / "assets/demo/demo.kiln.json";

TEST(Cli, BakesEveryProjectUnderAssetsIntoValidFiles) {
  auto projects = asset_projects();
  ASSERT_GE(projects.size(), 2u);
  for (const fs::path& p : projects) {
    kiln::test::TempDir out;
    RunResult r = kiln({"bake", p.string(), "--root", kSamples, "-o", out.path().string(),
                        "--report", (out.path() / "report.json").string()});
    ASSERT_EQ(r.code, 0) << p << "\n" << r.err;
    json report = json::parse(slurp(out.path() / "report.json"));
    std::string name = report["projects"][0]["name"];
    EXPECT_TRUE(fs::exists(out.path() / (name + ".kpack"))) << p;
    RunResult inspect = kiln({"inspect", (out.path() / (name + ".kpack")).string(), "--json"});
    ASSERT_EQ(inspect.code, 0) << inspect.err;
    std::vector<std::string> glbs;
    for (const json& e : report["exports"])
      for (const json& f : e["files"]) {
        std::string path = f["path"];
        EXPECT_TRUE(fs::exists(path)) << path;
        EXPECT_EQ(fs::file_size(path), f["bytes"].get<uint64_t>());
        if (path.ends_with(".glb")) glbs.push_back(path);
      }
    if (glbs.empty()) continue;
    std::string cmd = quote(KILN_NODE) + " " + quote(KILN_VALIDATE_GLTF);
    for (const auto& g : glbs) {
      cmd += ' ';
      cmd += quote(g);
    }
    RunResult v = run_command(cmd);
    EXPECT_EQ(v.code, 0) << "glTF validator on " << p << ":\n" << v.out << v.err;
  }
}

TEST(Cli, DemoBakeWritesPackPreviewsAndPngs) {
  kiln::test::TempDir out;
  RunResult r = kiln({"bake", kDemo.string(), "--root", kSamples, "-o", out.path().string()});
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<std::string> names;
  for (const fs::path& f : files_in(out.path())) names.push_back(f.filename().string());
  EXPECT_EQ(names, (std::vector<std::string>{"ball.glb", "demo.kpack", "demo.scene.glb",
                                             "plinth.glb", "stone_albedo.png"}));
  EXPECT_TRUE(r.out.empty()) << "bake prints nothing on stdout: " << r.out;
  EXPECT_NE(r.err.find("kiln: baked demo"), std::string::npos) << r.err;
  // Off a terminal: no progress animation.
  EXPECT_EQ(r.err.find('\r'), std::string::npos);
}

TEST(Cli, OutputIsByteIdenticalAcrossRunsAndThreadCounts) {
  kiln::test::TempDir a, b, c;
  const fs::path textures = fs::path(KILN_SOURCE_DIR) / "assets/textures/textures.kiln.json";
  for (const fs::path& p : {kDemo, textures}) {
    ASSERT_EQ(
        kiln({"bake", p.string(), "--root", kSamples, "-o", a.path().string(), "-j", "1"}).code, 0);
    ASSERT_EQ(
        kiln({"bake", p.string(), "--root", kSamples, "-o", b.path().string(), "-j", "4"}).code, 0);
    ASSERT_EQ(
        kiln({"bake", p.string(), "--root", kSamples, "-o", c.path().string(), "-j", "4"}).code, 0);
  }
  auto fa = files_in(a.path());
  ASSERT_EQ(fa.size(), 16u);  // packs, previews, the demo scene and texture PNGs
  for (const fs::path& f : fa) {
    std::string bytes = slurp(f);
    EXPECT_EQ(bytes, slurp(b.path() / f.filename()))
        << f.filename() << " differs between -j 1 and -j 4";
    EXPECT_EQ(bytes, slurp(c.path() / f.filename())) << f.filename() << " differs between runs";
  }
}

const fs::path kMeshes = fs::path(KILN_SOURCE_DIR) / "assets/meshes/meshes.kiln.json";

TEST(Cli, MeshSampleIsByteIdenticalAcrossThreadCounts) {
  kiln::test::TempDir a, b;
  ASSERT_EQ(
      kiln({"bake", kMeshes.string(), "--root", kSamples, "-o", a.path().string(), "-j", "1"}).code,
      0);
  ASSERT_EQ(
      kiln({"bake", kMeshes.string(), "--root", kSamples, "-o", b.path().string(), "-j", "4"}).code,
      0);
  auto fa = files_in(a.path());
  ASSERT_GE(fa.size(), 10u);
  for (const fs::path& f : fa)
    EXPECT_EQ(slurp(f), slurp(b.path() / f.filename()))
        << f.filename() << " differs between -j 1 and -j 4";
}

TEST(Cli, MeshSampleUsesEveryMeshOp) {
  RunResult r = kiln({"ops", "--json"});
  ASSERT_EQ(r.code, 0);
  const json project = json::parse(slurp(kMeshes));
  std::set<std::string> used;
  for (const json& op : project["ops"]) used.insert(op["op"].get<std::string>());
  for (const json& op : json::parse(r.out)) {
    const std::string name = op["name"];
    EXPECT_TRUE(!name.starts_with("mesh.") || used.count(name)) << name << " is not in " << kMeshes;
  }
}

TEST(Cli, VerboseListsEveryOpOnItsOwnLine) {
  kiln::test::TempDir out;
  RunResult r =
      kiln({"bake", kDemo.string(), "--root", kSamples, "-o", out.path().string(), "--verbose"});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* id : {"ball", "plinth", "stone_noise", "stone_soft", "lava"})
    EXPECT_NE(r.err.find(std::string("] ") + id + " ("), std::string::npos) << id << "\n" << r.err;
  RunResult q =
      kiln({"bake", kDemo.string(), "--root", kSamples, "-o", out.path().string(), "--quiet"});
  ASSERT_EQ(q.code, 0);
  EXPECT_EQ(q.err, "");
}

TEST(Cli, ReportHasOpsExportsAndMemory) {
  kiln::test::TempDir out;
  fs::path rep = out.path() / "r.json";
  ASSERT_EQ(kiln({"bake", kDemo.string(), "--root", kSamples, "-o", out.path().string(), "--report",
                  rep.string()})
                .code,
            0);
  json j = json::parse(slurp(rep));
  ASSERT_TRUE(j["ops"].is_array());
  EXPECT_EQ(j["ops"].size(), 9u);
  for (const json& op : j["ops"]) {
    for (const char* k : {"id", "op", "hash", "ms", "peak_bytes"}) EXPECT_TRUE(op.contains(k)) << k;
    EXPECT_EQ(op["hash"].get<std::string>().size(), 32u);
  }
  EXPECT_EQ(j["exports"].size(), 3u);
  EXPECT_GT(j["peak_bytes"].get<uint64_t>(), 256u * 256u * 8u);
  EXPECT_TRUE(j["ms"].is_number());
}

// The stages of the report's first project, checked to lie within its bake.
std::map<std::string, double> stages_within_the_bake(const json& project) {
  std::map<std::string, double> out;
  const double total = project["ms"];
  for (const auto& [name, ms] : project["stages"].items()) {
    const json& span = project["stage_spans"][name];
    const double begin = span[0], end = span[1];
    EXPECT_GE(begin, 0.0) << name;
    EXPECT_LE(begin, end) << name;
    EXPECT_LE(end, total) << name;
    EXPECT_NEAR(ms.get<double>(), end - begin, 1e-6) << name;
    out[name] = ms;
  }
  return out;
}

TEST(Cli, ReportTimesEachStageWithinTheBake) {
  kiln::test::TempDir out;
  const fs::path rep = out.path() / "r.json";
  const std::vector<std::string> bake = {"bake",        kDemo.string(),
                                         "--root",      kSamples,
                                         "-o",          out.path().string(),
                                         "--report",    rep.string(),
                                         "--cache-dir", (out.path() / "cache").string()};
  ASSERT_EQ(kiln(bake).code, 0);
  const json cold = json::parse(slurp(rep))["projects"][0];
  std::set<std::string> names;
  for (const auto& [name, ms] : stages_within_the_bake(cold)) names.insert(name);
  EXPECT_EQ(names, (std::set<std::string>{"prepare", "evaluate", "exports", "encode", "write"}));
  // Exports are built beside the ops: they begin before the last op ends.
  EXPECT_LT(cold["stage_spans"]["exports"][0].get<double>(),
            cold["stage_spans"]["evaluate"][1].get<double>());
  EXPECT_GE(cold["stage_spans"]["encode"][0].get<double>(),
            cold["stage_spans"]["exports"][1].get<double>());
  // A bake of unchanged inputs replays its outputs: nothing is evaluated or encoded.
  ASSERT_EQ(kiln(bake).code, 0);
  const json warm = json::parse(slurp(rep))["projects"][0];
  names.clear();
  for (const auto& [name, ms] : stages_within_the_bake(warm)) names.insert(name);
  EXPECT_EQ(names, (std::set<std::string>{"prepare", "write"}));
}

TEST(Cli, FailedBakeExitsOneAndLeavesExistingFilesAlone) {
  kiln::test::TempDir dir;
  fs::path proj = dir.write(
      "bad.kiln.json",
      "{\"kiln\": 1, \"name\": \"demo\",\n"
      " \"ops\": [{\"id\": \"n\", \"op\": \"texture.perlin\", \"params\": {\"octaves\": 40}}],\n"
      " \"exports\": [{\"name\": \"n\", \"texture\": \"n\"}]}");
  fs::path out = dir.path() / "out";
  fs::create_directories(out);
  std::ofstream(out / "demo.kpack") << "previous pack";
  RunResult r = kiln({"bake", proj.string(), "-o", out.string()});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find(proj.string() + ":2:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("error: op 'n': /ops/0/params/octaves"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(out / "demo.kpack"), "previous pack");
  EXPECT_FALSE(fs::exists(out / "n.png"));
  EXPECT_EQ(files_in(out).size(), 1u) << "no temporary files left behind";
}

TEST(Cli, RuntimeOpErrorNamesTheParameter) {
  kiln::test::TempDir dir;
  fs::path proj = dir.write("p.kiln.json",
                            "{\"kiln\": 1, \"name\": \"p\",\n"
                            " \"ops\": [{\"id\": \"c\", \"op\": \"mesh.cube\"},\n"
                            "  {\"id\": \"t\", \"op\": \"mesh.transform\", \"in\": [\"c\"], "
                            "\"params\": {\"scale\": [0, 1, 1]}}],\n"
                            " \"exports\": [{\"name\": \"t\", \"mesh\": \"t\"}]}");
  RunResult r = kiln({"bake", proj.string(), "-o", (dir.path() / "out").string()});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find(proj.string() + ":3:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("op 't': /ops/1/params/scale: mesh.transform failed"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir.path() / "out" / "p.kpack"));
}

TEST(Cli, CheckListsEveryErrorAndExitsOne) {
  kiln::test::TempDir dir;
  fs::path proj = dir.write("p.kiln.json",
                            "{\"kiln\": 1, \"name\": \"p\",\n"
                            " \"ops\": [{\"id\": \"n\", \"op\": \"texture.perlni\"},\n"
                            "  {\"id\": \"b\", \"op\": \"texture.blur\", \"in\": [\"nn\"]}],\n"
                            " \"exports\": [{\"name\": \"b\", \"texture\": \"b\"}]}");
  RunResult r = kiln({"check", proj.string()});
  EXPECT_EQ(r.code, 1);
  std::regex line_re(R"(^.+p\.kiln\.json:\d+:\d+: error: )");
  int errors = 0;
  std::istringstream lines(r.err);
  for (std::string line; std::getline(lines, line);)
    if (std::regex_search(line, line_re)) ++errors;
  EXPECT_EQ(errors, 2) << r.err;
  EXPECT_NE(r.err.find("did you mean 'texture.perlin'?"), std::string::npos);
  EXPECT_NE(r.err.find("did you mean 'n'?"), std::string::npos);
  EXPECT_EQ(kiln({"check", kDemo.string(), "--root", kSamples}).code, 0);
}

TEST(Cli, MissingProjectIsAnErrorNotACrash) {
  RunResult r = kiln({"bake", "/nonexistent/x.kiln.json", "-o", "/tmp/kiln-never-written"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("/nonexistent/x.kiln.json:1:1: error: no such file"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists("/tmp/kiln-never-written"));
}

TEST(Cli, UsageErrorsExitTwo) {
  EXPECT_EQ(kiln({}).code, 2);
  EXPECT_EQ(kiln({"bake"}).code, 2);
  EXPECT_EQ(kiln({"bake", kDemo.string(), "--root", kSamples, "--no-such-flag"}).code, 2);
  EXPECT_EQ(kiln({"bake", kDemo.string(), "--root", kSamples, "-j", "0"}).code, 2);
  EXPECT_EQ(kiln({"frobnicate"}).code, 2);
  RunResult v = kiln({"--version"});
  EXPECT_EQ(v.code, 0);
  EXPECT_EQ(v.out.rfind("kiln ", 0), 0u) << v.out;
  for (const char* cmd : {"bake", "check", "ops", "schema", "inspect"}) {
    RunResult h = kiln({cmd, "--help"});
    EXPECT_EQ(h.code, 0) << cmd;
    EXPECT_NE(h.out.find("Usage"), std::string::npos) << cmd;
  }
}

TEST(Cli, OpsJsonDescribesEveryOp) {
  RunResult r = kiln({"ops", "--json"});
  ASSERT_EQ(r.code, 0);
  json ops = json::parse(r.out);
  ASSERT_TRUE(ops.is_array());
  std::vector<std::string> names;
  const std::vector<std::string> param_types{"int",   "float", "bool", "string", "enum",
                                             "color", "vec2",  "vec3", "file"};
  for (const json& op : ops) {
    names.push_back(op["name"]);
    EXPECT_FALSE(op["doc"].get<std::string>().empty()) << op["name"];
    EXPECT_TRUE(op["inputs"].is_array());
    EXPECT_TRUE(op["output"] == "texture" || op["output"] == "mesh" || op["output"] == "material");
    for (const json& p : op["params"]) {
      EXPECT_NE(std::find(param_types.begin(), param_types.end(), p["type"]), param_types.end())
          << p;
      EXPECT_TRUE(p.contains("default")) << p;
      EXPECT_FALSE(p["doc"].get<std::string>().empty()) << p;
      if (p["type"] == "enum") {
        EXPECT_FALSE(p["values"].empty()) << p;
      }
      if (p["type"] == "int" || p["type"] == "float") {
        EXPECT_TRUE(p.contains("min") && p.contains("max")) << p;
      }
    }
  }
  for (const char* want : {"texture.flat", "texture.perlin", "texture.blur", "mesh.cube",
                           "mesh.sphere", "mesh.transform", "material"})
    EXPECT_NE(std::find(names.begin(), names.end(), want), names.end()) << want;
  RunResult md = kiln({"ops", "--markdown"});
  EXPECT_EQ(md.code, 0);
  EXPECT_NE(md.out.find("## `texture.perlin`"), std::string::npos);
}

TEST(Cli, SchemaIsDraft202012AndKnowsEveryOp) {
  RunResult r = kiln({"schema"});
  ASSERT_EQ(r.code, 0);
  json s = json::parse(r.out);
  EXPECT_EQ(s["$schema"], "https://json-schema.org/draft/2020-12/schema");
  json ops = json::parse(kiln({"ops", "--json"}).out);
  const json& variants = s["properties"]["ops"]["items"]["oneOf"];
  ASSERT_EQ(variants.size(), ops.size());
  for (size_t i = 0; i < ops.size(); ++i) {
    EXPECT_EQ(variants[i]["properties"]["op"]["const"], ops[i]["name"]);
    EXPECT_EQ(variants[i]["properties"]["params"]["properties"].size(), ops[i]["params"].size());
  }
}

TEST(Cli, InspectSummarisesPackAndGlb) {
  kiln::test::TempDir out;
  ASSERT_EQ(kiln({"bake", kDemo.string(), "--root", kSamples, "-o", out.path().string()}).code, 0);
  RunResult r = kiln({"inspect", (out.path() / "demo.kpack").string(), "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  json s = json::parse(r.out);
  EXPECT_EQ(s["name"], "demo");
  EXPECT_EQ(s["geobuffers"].size(), 2u);
  EXPECT_EQ(s["exports"].size(), 3u);
  EXPECT_EQ(s["materials"].size(), 2u);
  // The shared stone texture is stored once although two exports use it.
  EXPECT_EQ(s["textures"].size(), 3u);
  RunResult g = kiln({"inspect", (out.path() / "ball.glb").string(), "--json"});
  ASSERT_EQ(g.code, 0) << g.err;
  json gs = json::parse(g.out);
  EXPECT_EQ(gs["primitives"], 1);
  EXPECT_GT(gs["triangles"].get<int>(), 1000);
  RunResult text = kiln({"inspect", (out.path() / "demo.kpack").string()});
  EXPECT_EQ(text.code, 0);
  EXPECT_NE(text.out.find("geobuffer geo/ball/0"), std::string::npos) << text.out;
}

TEST(Cli, InspectOfADamagedPackNamesTheChunk) {
  kiln::test::TempDir out;
  ASSERT_EQ(kiln({"bake", kDemo.string(), "--root", kSamples, "-o", out.path().string()}).code, 0);
  fs::path pack = out.path() / "demo.kpack";
  std::string bytes = slurp(pack);
  // Flip single bytes across the second half of the file (payloads); each
  // must be reported naming a chunk, unless it landed in alignment padding.
  bool named = false;
  for (size_t off = bytes.size() / 2; off < bytes.size() && !named; off += 997) {
    std::string damaged = bytes;
    damaged[off] = char(damaged[off] ^ 0x5a);
    fs::path bad = out.path() / "bad.kpack";
    std::ofstream(bad, std::ios::binary) << damaged;
    RunResult r = kiln({"inspect", bad.string()});
    if (r.code == 0) continue;
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("chunk "), std::string::npos) << r.err;
    named = r.err.find("checksum mismatch") != std::string::npos;
  }
  EXPECT_TRUE(named) << "no flipped payload byte was reported as a checksum mismatch";
  std::ofstream(out.path() / "short.kpack", std::ios::binary) << bytes.substr(0, 100);
  RunResult t = kiln({"inspect", (out.path() / "short.kpack").string()});
  EXPECT_EQ(t.code, 1);
  EXPECT_NE(t.err.find("short.kpack"), std::string::npos) << t.err;
}

const fs::path kPrograms = fs::path(KILN_SOURCE_DIR) / "assets/programs/programs.kiln.json";

// The GeoBuffers of `program` in an inspect --json summary.
std::vector<json> geobuffers_of(const json& summary, const std::string& program) {
  std::vector<json> out;
  for (const json& g : summary["geobuffers"])
    if (g["program"] == program) out.push_back(g);
  return out;
}

std::string formats_of(const json& layout) {
  std::string s;
  for (const json& a : layout)
    s += a["semantic"].get<std::string>() + ":" + a["format"].get<std::string>() + " ";
  return s;
}

TEST(Cli, ProgramsSamplePacksEveryProgramWithItsLayoutAndCodec) {
  kiln::test::TempDir out;
  RunResult b = kiln({"bake", kPrograms.string(), "--root", kSamples, "-o", out.path().string()});
  ASSERT_EQ(b.code, 0) << b.err;
  RunResult r = kiln({"inspect", (out.path() / "programs.kpack").string(), "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json s = json::parse(r.out);
  for (const char* p :
       {"static", "dynamic", "sprites", "trees", "thicklines", "outlines", "finns", "shadow"})
    EXPECT_FALSE(geobuffers_of(s, p).empty()) << p << " missing from the pack";

  const json rock = geobuffers_of(s, "static").at(0);
  EXPECT_EQ(formats_of(rock["layout"]), "position:unorm16x4 normal:snorm16x2 uv0:float16x2 ");
  EXPECT_TRUE(rock.contains("position_decode"));
  EXPECT_LT(rock["acmr"].get<double>(), 1.0);  // vertex-cache ordered
  std::map<std::string, std::string> codec;
  for (const json& c : s["chunks"]) codec[c["name"]] = c["codec"];
  EXPECT_EQ(codec["geo/rock/0"], "meshopt_zstd");
  EXPECT_EQ(codec["geo/rock_small/0"], "draco");
  EXPECT_EQ(codec["geo/flag/0"], "meshopt");
  EXPECT_EQ(codec["geo/ring_shadow/0"], "none");

  const json flag = geobuffers_of(s, "dynamic").at(0);
  EXPECT_TRUE(flag["dynamic"].get<bool>());
  // No "vertex": float32 positions (rewritten every frame), the grid's
  // normals and UVs compact beside them.
  EXPECT_EQ(formats_of(flag["layout"]), "position:float32x3 ");
  ASSERT_EQ(flag["streams"].size(), 1u);
  EXPECT_EQ(flag["streams"][0]["count"], flag["vertices"]);
  EXPECT_EQ(formats_of(flag["streams"][0]["layout"]), "normal:snorm16x2 uv0:float16x2 ");

  // 13 x 13 grid points, one quad each, over the shared quad indices.
  const json grass = geobuffers_of(s, "sprites").at(0);
  EXPECT_EQ(grass["vertices"], 4 * 169);
  EXPECT_EQ(grass["index_source"], "shared_quads");
  EXPECT_EQ(geobuffers_of(s, "trees").at(0)["vertices"], 4 * 144);  // one per face
  ASSERT_TRUE(s["shared_quads"].is_object());
  EXPECT_GE(s["shared_quads"]["quads"].get<int>(), 169);

  // A cube's 12 edges as quads; a 12 x 24 torus has 576 edges.
  EXPECT_EQ(geobuffers_of(s, "thicklines").at(0)["vertices"], 48);
  EXPECT_EQ(geobuffers_of(s, "outlines").at(0)["vertices"], 2 * 576);
  EXPECT_EQ(geobuffers_of(s, "outlines").at(0)["primitive"], "lines");
  EXPECT_EQ(geobuffers_of(s, "finns").at(0)["vertices"], 2 * 576);
  const json shadow = geobuffers_of(s, "shadow").at(0);
  EXPECT_EQ(shadow["vertices"], 2 * 288);
  ASSERT_EQ(shadow["streams"].size(), 2u);
  EXPECT_EQ(shadow["streams"][0]["count"], 288);  // a plane per face
  EXPECT_EQ(shadow["streams"][1]["count"], 576);  // a record per edge
}

// -j N runs a bake on N threads even past the machine's cores (TBB would cap
// it there), so the comparisons above compare 1 with 4 threads on a two-core
// CI machine too; the report says how many it ran on.
TEST(Cli, JobsAreHonouredPastTheCoreCountAndReported) {
  kiln::test::TempDir dir;
  const fs::path report = dir.path() / "r.json";
  ASSERT_EQ(kiln({"bake", kDemo.string(), "--root", kSamples, "-o", dir.path().string(), "-j", "6",
                  "--no-cache", "--report", report.string()})
                .code,
            0);
  EXPECT_EQ(json::parse(slurp(report))["projects"][0]["threads"], 6);
  ASSERT_EQ(kiln({"bake", kDemo.string(), "--root", kSamples, "-o", dir.path().string(),
                  "--no-cache", "--report", report.string()})
                .code,
            0);
  EXPECT_EQ(json::parse(slurp(report))["projects"][0]["threads"],
            int(std::thread::hardware_concurrency()));
}

TEST(Cli, ProgramsSampleIsByteIdenticalAcrossThreadCounts) {
  kiln::test::TempDir a, b;
  ASSERT_EQ(
      kiln({"bake", kPrograms.string(), "--root", kSamples, "-o", a.path().string(), "-j", "1"})
          .code,
      0);
  ASSERT_EQ(
      kiln({"bake", kPrograms.string(), "--root", kSamples, "-o", b.path().string(), "-j", "4"})
          .code,
      0);
  for (const fs::path& f : files_in(a.path()))
    EXPECT_EQ(slurp(f), slurp(b.path() / f.filename()))
        << f.filename() << " differs between -j 1 and -j 4";
}

TEST(Cli, BadExportSettingsNameTheExportAndPointer) {
  kiln::test::TempDir dir;
  const fs::path p = dir.path() / "p.kiln.json";
  std::ofstream(p) << R"({"kiln": 1, "name": "p",
    "ops": [{"id": "box", "op": "mesh.cube"}],
    "exports": [
      {"name": "a", "mesh": "box",
       "vertex": {"normal": "oct12", "attributes": ["uv0"], "precision": "half"}},
      {"name": "b", "mesh": "box", "program": "outlines", "vertex": {"position": "unorm16"}},
      {"name": "c", "mesh": "box", "compression": "lz4", "sprites": {"size": 2}}]})";
  RunResult r = kiln({"check", p.string()});
  EXPECT_EQ(r.code, 1);
  for (const char* want :
       {"/exports/0/vertex/normal", "/exports/0/vertex/attributes", "/exports/0/vertex/precision",
        "expected one of compact, float32", "/exports/1/vertex", "/exports/2/compression",
        "/exports/2/sprites", "export 'a'", "oct16", "meshopt_zstd"})
    EXPECT_NE(r.err.find(want), std::string::npos) << want << "\n" << r.err;
  kiln::test::TempDir out;
  EXPECT_EQ(kiln({"bake", p.string(), "-o", out.path().string()}).code, 1);
  EXPECT_TRUE(files_in(out.path()).empty());
}

TEST(Cli, ShadowOfAnOpenMeshNamesTheOpenEdges) {
  kiln::test::TempDir dir;
  const fs::path p = dir.path() / "p.kiln.json";
  std::ofstream(p) << R"({"kiln": 1, "name": "p",
    "ops": [{"id": "floor", "op": "mesh.grid", "params": {"segments": [2, 2]}}],
    "exports": [{"name": "floor", "mesh": "floor", "program": "shadow"}]})";
  kiln::test::TempDir out;
  RunResult r = kiln({"bake", p.string(), "-o", out.path().string()});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("export 'floor'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("8 open (boundary) edges"), std::string::npos) << r.err;
  EXPECT_TRUE(files_in(out.path()).empty());
}

TEST(Cli, TwoProjectsWritingTheSameFileIsAnError) {
  kiln::test::TempDir dir;
  fs::path a = dir.write(
      "a.kiln.json",
      R"({"kiln": 1, "name": "a", "ops": [{"id": "t", "op": "texture.flat"}], "exports": [{"name": "t", "texture": "t"}]})");
  fs::path b = dir.write(
      "b.kiln.json",
      R"({"kiln": 1, "name": "b", "ops": [{"id": "t", "op": "texture.flat"}], "exports": [{"name": "t", "texture": "t"}]})");
  RunResult r = kiln({"bake", a.string(), b.string(), "-o", (dir.path() / "out").string()});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("already written by another project"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(dir.path() / "out" / "a.kpack"));
  EXPECT_FALSE(fs::exists(dir.path() / "out" / "b.kpack"));
}

}  // namespace

namespace {

TEST(Cli, OperatorReferenceInDocsIsCurrent) {
  RunResult md = kiln({"ops", "--markdown"});
  ASSERT_EQ(md.code, 0);
  EXPECT_EQ(md.out, slurp(fs::path(KILN_SOURCE_DIR) / "docs/ops.md"))
      << "docs/ops.md is stale: run `build/kiln ops --markdown > docs/ops.md`";
}

}  // namespace

namespace {

// The schema is checked by an independent JSON Schema validator (Ajv): it
// must accept every sample project and reject the classes of mistakes the
// reader rejects.
TEST(Cli, SchemaAcceptsEverySampleAndRejectsMistakes) {
  kiln::test::TempDir dir;
  RunResult s = kiln({"schema"});
  ASSERT_EQ(s.code, 0);
  fs::path schema = dir.write("schema.json", s.out);
  std::string cmd = quote(KILN_NODE) + " " + quote(KILN_VALIDATE_SCHEMA) + " " + quote(schema);
  std::string all = cmd;
  for (const fs::path& p : asset_projects()) {
    all += ' ';
    all += quote(p);
  }
  RunResult ok = run_command(all);
  EXPECT_EQ(ok.code, 0) << ok.out << ok.err;
  const std::string head = R"({"kiln": 1, "name": "p", "ops": [)";
  const std::vector<std::string> bad = {
      head + R"({"id": "n", "op": "texture.perlin", "params": {"octavs": 3}}]})",
      head + R"({"id": "n", "op": "texture.perlin", "params": {"octaves": "4"}}]})",
      head + R"({"id": "n", "op": "texture.perlin", "params": {"octaves": 99}}]})",
      head + R"({"id": "n", "op": "texture.perlin", "params": {"mode": "ab"}}]})",
      head + R"({"id": "n", "op": "texture.perlni"}]})",
      head + R"({"id": "n", "op": "texture.flat", "colour": 1}]})",
      head + R"({"id": "b", "op": "texture.blur", "params": {"radius": [1, 2, 3]}}]})",
      R"({"kiln": 2, "name": "p"})",
  };
  for (size_t i = 0; i < bad.size(); ++i) {
    fs::path p = dir.write("bad" + std::to_string(i) + ".kiln.json", bad[i]);
    RunResult r = run_command(cmd + " " + quote(p));
    EXPECT_EQ(r.code, 1) << bad[i] << "\n" << r.out << r.err;
  }
}

}  // namespace
