// End-to-end: incremental bakes through the result cache (docs/cache.md).
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/run_kiln.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using kiln::test::files_below;
using kiln::test::kiln;
using kiln::test::quote;
using kiln::test::run_command;
using kiln::test::RunResult;
using kiln::test::slurp;
using nlohmann::json;

// A project of two texture chains, a mesh and a material; `noise_seed` is a
// leaf parameter that only `noise` and its downstream depend on.
std::string project_text(int noise_seed) {
  return R"({
  "kiln": 1, "name": "inc",
  "ops": [
    {"id": "noise", "op": "texture.perlin", "params": {"width": 64, "height": 64, "seed": )" +
         std::to_string(noise_seed) + R"(}},
    {"id": "soft", "op": "texture.blur", "in": ["noise"], "params": {"radius": 2}},
    {"id": "bricks", "op": "texture.bricks", "params": {"width": 64, "height": 64}},
    {"id": "mat", "op": "material", "in": {"base_color": "bricks", "occlusion": "soft"}},
    {"id": "ball", "op": "mesh.sphere", "params": {"segments": 12, "rings": 6}},
    {"id": "bumpy", "op": "mesh.noise", "in": ["ball"], "params": {"amplitude": 0.05}}
  ],
  "exports": [
    {"name": "ball", "mesh": "bumpy", "materials": ["mat"]},
    {"name": "soft", "texture": "soft"}
  ]
})";
}

struct Bake {
  RunResult run;
  json report;
  std::map<std::string, bool> cached;  // by op id
};

Bake bake(const fs::path& project, const fs::path& out, const std::vector<std::string>& extra) {
  std::vector<std::string> args{"bake",     project.string(),
                                "-o",       out.string(),
                                "--report", (out.parent_path() / "report.json").string()};
  args.insert(args.end(), extra.begin(), extra.end());
  Bake b;
  b.run = kiln(args);
  if (b.run.code == 0) {
    b.report = json::parse(slurp(out.parent_path() / "report.json"));
    for (const json& op : b.report["ops"]) b.cached[op["id"]] = op["cached"];
  }
  return b;
}

std::map<std::string, fs::file_time_type> times_of(const fs::path& dir) {
  std::map<std::string, fs::file_time_type> out;
  for (const auto& e : fs::directory_iterator(dir))
    out[e.path().filename().string()] = fs::last_write_time(e.path());
  return out;
}

class Incremental : public ::testing::Test {
 protected:
  void SetUp() override {
    project = dir.path() / "inc.kiln.json";
    std::ofstream(project) << project_text(1);
    cache = dir.path() / "cache";
    out = dir.path() / "out" / "files";
  }
  kiln::test::TempDir dir;
  fs::path project, cache, out;
};

TEST_F(Incremental, ARebakeWithNothingChangedRunsNoOpAndRewritesNoFile) {
  const Bake cold = bake(project, out, {"--cache-dir", cache.string()});
  ASSERT_EQ(cold.run.code, 0) << cold.run.err;
  ASSERT_EQ(cold.cached.size(), 6u);
  for (const auto& [id, c] : cold.cached) EXPECT_FALSE(c) << id;
  const auto files = files_below(out);
  // Old enough that a rewrite would show.
  for (const auto& e : fs::directory_iterator(out))
    fs::last_write_time(e.path(), fs::file_time_type::clock::now() - std::chrono::hours(1));
  const auto times = times_of(out);

  const Bake warm = bake(project, out, {"--cache-dir", cache.string()});
  ASSERT_EQ(warm.run.code, 0) << warm.run.err;
  EXPECT_FALSE(warm.cached.empty());
  for (const auto& [id, c] : warm.cached) EXPECT_TRUE(c) << id;
  // Only what the exports need directly is loaded: the roots.
  EXPECT_EQ(warm.cached.count("noise"), 0u);
  EXPECT_EQ(files_below(out), files);
  EXPECT_EQ(times_of(out), times);
  for (const json& e : warm.report["exports"])
    for (const json& f : e["files"]) EXPECT_FALSE(f["written"].get<bool>()) << f.dump();
  EXPECT_FALSE(warm.report["projects"][0]["pack"]["written"].get<bool>());
  EXPECT_NE(warm.run.err.find("cached"), std::string::npos) << warm.run.err;
}

TEST_F(Incremental, AChangedLeafParameterRerunsOnlyThatOpAndItsDownstream) {
  ASSERT_EQ(bake(project, out, {"--cache-dir", cache.string()}).run.code, 0);
  std::ofstream(project) << project_text(2);
  const Bake b = bake(project, out, {"--cache-dir", cache.string()});
  ASSERT_EQ(b.run.code, 0) << b.run.err;
  EXPECT_EQ(
      b.cached,
      (std::map<std::string, bool>{
          {"noise", false}, {"soft", false}, {"mat", false}, {"bricks", true}, {"bumpy", true}}));
  // The unchanged export's pack chunks were kept to be used again, and the
  // report says how many came from there.
  EXPECT_GT(b.report["projects"][0]["pack"]["chunks_cached"].get<int>(), 0);
  EXPECT_GT(b.report["projects"][0]["pack"]["chunks_encoded"].get<int>(), 0);
  EXPECT_FALSE(fs::is_empty(cache / "v1" / "chunk"));
  // So were the PNGs of textures, and the GeoBuffers and previews of mesh exports.
  EXPECT_FALSE(fs::is_empty(cache / "v1" / "png"));
  EXPECT_FALSE(fs::is_empty(cache / "v1" / "export"));
  // The same files as a bake from scratch.
  const fs::path fresh = dir.path() / "fresh" / "files";
  ASSERT_EQ(bake(project, fresh, {"--no-cache"}).run.code, 0);
  EXPECT_EQ(files_below(out), files_below(fresh));
}

TEST_F(Incremental, NoCacheBakesEverythingAndStoresNothing) {
  const Bake b = bake(project, out, {"--cache-dir", cache.string(), "--no-cache"});
  ASSERT_EQ(b.run.code, 0) << b.run.err;
  for (const auto& [id, c] : b.cached) EXPECT_FALSE(c) << id;
  EXPECT_FALSE(fs::exists(cache));
}

// Flips a byte in the middle of every entry of `kind`; returns how many.
size_t damage(const fs::path& cache, const std::string& kind) {
  size_t damaged = 0;
  for (const auto& e : fs::recursive_directory_iterator(cache / "v1" / kind)) {
    if (!e.is_regular_file()) continue;
    std::string bytes = slurp(e.path());
    bytes[bytes.size() / 2] ^= 0x40;
    std::ofstream(e.path(), std::ios::binary) << bytes;
    ++damaged;
  }
  return damaged;
}

TEST_F(Incremental, DamagedOutputsAreAWarningAndComeFromTheCachedResults) {
  ASSERT_EQ(bake(project, out, {"--cache-dir", cache.string()}).run.code, 0);
  const auto files = files_below(out);
  ASSERT_EQ(damage(cache, "output"), 1u);
  const Bake b = bake(project, out, {"--cache-dir", cache.string()});
  ASSERT_EQ(b.run.code, 0) << b.run.err;
  EXPECT_NE(b.run.err.find("warning"), std::string::npos) << b.run.err;
  EXPECT_EQ(files_below(out), files);
  ASSERT_FALSE(b.cached.empty());
  for (const auto& [id, c] : b.cached) EXPECT_TRUE(c) << id;
}

TEST_F(Incremental, DamagedEntriesAreAWarningAndFreshResults) {
  ASSERT_EQ(bake(project, out, {"--cache-dir", cache.string()}).run.code, 0);
  const auto files = files_below(out);
  ASSERT_GT(damage(cache, "value"), 0u);
  ASSERT_EQ(damage(cache, "output"), 1u);
  const Bake b = bake(project, out, {"--cache-dir", cache.string()});
  ASSERT_EQ(b.run.code, 0) << b.run.err;
  EXPECT_NE(b.run.err.find("warning"), std::string::npos) << b.run.err;
  EXPECT_EQ(files_below(out), files);
  ASSERT_EQ(b.cached.size(), 6u);
  for (const auto& [id, c] : b.cached) EXPECT_FALSE(c) << id;
  // The bake stored good entries again.
  const Bake again = bake(project, out, {"--cache-dir", cache.string()});
  EXPECT_EQ(again.run.err.find("warning"), std::string::npos) << again.run.err;
}

TEST_F(Incremental, ExplainSaysWhyEachOpWouldRun) {
  auto explain = [&] {
    RunResult r = kiln({"explain", project.string(), "--cache-dir", cache.string(), "--json"});
    EXPECT_EQ(r.code, 0) << r.err;
    std::map<std::string, json> by_id;
    const json doc = json::parse(r.out);
    for (const json& op : doc["ops"]) by_id[op["id"]] = op;
    return by_id;
  };
  auto before = explain();
  ASSERT_EQ(before.size(), 6u);
  for (const auto& [id, op] : before) {
    EXPECT_EQ(op["status"], "runs") << id;
    EXPECT_EQ(op["why"][0], "not baked before with this cache") << id;
  }
  ASSERT_EQ(bake(project, out, {"--cache-dir", cache.string()}).run.code, 0);
  auto warm = explain();
  for (const char* id : {"soft", "mat", "bumpy"}) EXPECT_EQ(warm[id]["status"], "cached") << id;
  for (const char* id : {"noise", "bricks", "ball"}) EXPECT_EQ(warm[id]["status"], "skipped") << id;

  std::ofstream(project) << project_text(2);
  auto changed = explain();
  EXPECT_EQ(changed["noise"]["status"], "runs");
  EXPECT_EQ(changed["noise"]["why"][0], "parameter /params/seed changed: 1 -> 2");
  EXPECT_EQ(changed["soft"]["status"], "runs");
  EXPECT_EQ(changed["soft"]["why"][0], "input 'in' (op 'noise') changed");
  EXPECT_EQ(changed["mat"]["why"][0], "input 'occlusion' (op 'soft') changed");
  EXPECT_EQ(changed["bricks"]["status"], "cached");
  EXPECT_EQ(changed["bumpy"]["status"], "cached");
  // Plain text names the same reasons.
  RunResult text = kiln({"explain", project.string(), "--cache-dir", cache.string()});
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(
      text.out.find("runs     noise (texture.perlin): parameter /params/seed changed: 1 -> 2"),
      std::string::npos)
      << text.out;
  EXPECT_NE(text.out.find("3 ops would run, 2 would be loaded"), std::string::npos) << text.out;
  // Without a cache there is nothing to explain: a usage error, not a list of ops that run.
  RunResult off = kiln({"explain", project.string(), "--no-cache"});
  EXPECT_EQ(off.code, 2);
  EXPECT_NE(off.err.find("--no-cache leaves nothing to explain"), std::string::npos) << off.err;
  EXPECT_EQ(off.out, "");
}

TEST_F(Incremental, TwoBakesSharingOneCacheAtOnceBothSucceed) {
  const fs::path a = dir.path() / "a" / "files", b = dir.path() / "b" / "files";
  const std::string one = quote(KILN_BINARY) + " bake " + quote(project.string()) + " -q -o ";
  const std::string cache_arg = " --cache-dir " + quote(cache.string());
  const RunResult r =
      run_command("(" + one + quote(a.string()) + cache_arg + " & p1=$!; " + one +
                  quote(b.string()) + cache_arg + " & p2=$!; wait $p1 && wait $p2)");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(files_below(a), files_below(b));
  const Bake warm = bake(project, out, {"--cache-dir", cache.string()});
  ASSERT_EQ(warm.run.code, 0) << warm.run.err;
  for (const auto& [id, c] : warm.cached) EXPECT_TRUE(c) << id;
  EXPECT_EQ(files_below(out), files_below(a));
}

}  // namespace
