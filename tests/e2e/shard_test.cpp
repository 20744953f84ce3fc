// End-to-end: `kiln bake --shard K/N` fills the caches, a whole bake then
// only assembles (docs/ci.md).
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/run_kiln.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using kiln::test::files_below;
using kiln::test::kiln;
using kiln::test::RunResult;
using kiln::test::slurp;
using nlohmann::json;

constexpr const char* kProject = R"({
  "kiln": 1, "name": "sharded",
  "ops": [
    {"id": "noise", "op": "texture.perlin", "params": {"width": 64, "height": 64}},
    {"id": "soft", "op": "texture.blur", "in": ["noise"], "params": {"radius": 2}},
    {"id": "bricks", "op": "texture.bricks", "params": {"width": 64, "height": 64}},
    {"id": "mat", "op": "material", "in": {"base_color": "bricks", "occlusion": "soft"}},
    {"id": "ball", "op": "mesh.sphere", "params": {"segments": 12, "rings": 6}},
    {"id": "box", "op": "mesh.cube"}
  ],
  "exports": [
    {"name": "ball", "mesh": "ball", "materials": ["mat"]},
    {"name": "box", "mesh": "box", "materials": ["mat"]},
    {"name": "soft", "texture": "soft"},
    {"name": "bricks", "texture": "bricks"}
  ]
})";

class Shards : public ::testing::Test {
 protected:
  void SetUp() override {
    project = dir.path() / "sharded.kiln.json";
    std::ofstream(project) << kProject;
    cache = dir.path() / "cache";
  }
  // A bake into dir/<name>, its report parsed (null when it failed).
  json bake(const std::string& name, std::vector<std::string> extra, RunResult* run = nullptr) {
    const fs::path report = dir.path() / (name + ".json");
    std::vector<std::string> args{"bake",     project.string(), "-o", (dir.path() / name).string(),
                                  "--report", report.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    RunResult r = kiln(args);
    if (run) *run = r;
    EXPECT_EQ(r.code, 0) << r.err;
    return r.code == 0 ? json::parse(slurp(report)) : json();
  }
  kiln::test::TempDir dir;
  fs::path project, cache;
};

TEST_F(Shards, SharesCoverEveryExportOnceThenAWholeBakeRunsNothing) {
  std::multiset<std::string> exports;
  for (int k = 1; k <= 3; ++k) {
    RunResult run;
    const json r = bake("shard" + std::to_string(k),
                        {"--shard", std::to_string(k) + "/3", "--cache-dir", cache.string()}, &run);
    EXPECT_EQ(r["shard"], (json{{"index", k}, {"count", 3}}));
    for (const json& e : r["exports"]) {
      exports.insert(e["name"].get<std::string>());
      EXPECT_TRUE(e["files"].empty()) << e.dump();
    }
    EXPECT_FALSE(fs::exists(dir.path() / ("shard" + std::to_string(k))))
        << "a share writes nothing";
    EXPECT_NE(run.err.find("nothing written"), std::string::npos) << run.err;
  }
  EXPECT_EQ(exports, (std::multiset<std::string>{"ball", "box", "bricks", "soft"}));

  const json whole = bake("whole", {"--cache-dir", cache.string()});
  ASSERT_FALSE(whole["ops"].empty());
  for (const json& op : whole["ops"]) EXPECT_TRUE(op["cached"].get<bool>()) << op.dump();
  bake("fresh", {"--no-cache"});
  EXPECT_EQ(files_below(dir.path() / "whole"), files_below(dir.path() / "fresh"));
}

TEST_F(Shards, CostsFromEarlierReportsBalanceTheShares) {
  const json earlier = bake("earlier", {"--no-cache"});
  // Make `bricks` look expensive: alone on one share, whatever else there is.
  json edited = earlier;
  for (json& op : edited["projects"][0]["ops"]) op["ms"] = op["id"] == "bricks" ? 1e6 : 1.0;
  const fs::path costs = dir.path() / "costs.json";
  std::ofstream(costs) << edited.dump();
  std::vector<std::set<std::string>> shares;
  for (int k = 1; k <= 2; ++k) {
    const json r =
        bake("share" + std::to_string(k), {"--shard", std::to_string(k) + "/2", "--shard-costs",
                                           costs.string(), "--cache-dir", cache.string()});
    std::set<std::string> names;
    for (const json& e : r["exports"]) names.insert(e["name"].get<std::string>());
    shares.push_back(names);
  }
  // ball and box need bricks through their material, so each costs about what
  // bricks alone does: ball and box go to different shares, bricks (tied)
  // joins the first, and the cheap soft the second.
  EXPECT_EQ(shares[0], (std::set<std::string>{"ball", "bricks"}));
  EXPECT_EQ(shares[1], (std::set<std::string>{"box", "soft"}));
}

TEST_F(Shards, BadShardsAreUsageErrors) {
  for (const char* bad : {"0/2", "3/2", "1", "x/y"}) {
    RunResult r = kiln({"bake", project.string(), "--shard", bad});
    EXPECT_EQ(r.code, 2) << bad;
    EXPECT_NE(r.err.find("--shard"), std::string::npos) << r.err;
  }
  RunResult r = kiln({"bake", project.string(), "--shard", "1/2", "--no-cache"});
  EXPECT_EQ(r.code, 2);
  const fs::path missing = dir.path() / "missing.json";
  r = kiln({"bake", project.string(), "--shard", "1/2", "--shard-costs", missing.string()});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find(missing.string()), std::string::npos) << r.err;
}

}  // namespace
