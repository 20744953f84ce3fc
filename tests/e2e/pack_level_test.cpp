// End-to-end: `kiln bake --pack-level` and the project's "pack": {"level"}.
// Every level bakes the same chunks, byte-identically on 1 and 4 threads;
// the command line overrides the project; bad levels are errors naming
// where they are.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "formats/pack/pack_reader.h"
#include "support/run_kiln.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using kiln::test::files_in;
using kiln::test::kiln;
using kiln::test::RunResult;
using kiln::test::slurp;

const char* const kLevels[] = {"fast", "default", "max"};

// A project with a float32 GeoBuffer of more than one zstd frame (an
// icosphere of 81,920 triangles, every attribute), a meshopt_zstd one and a
// BC1 texture; `pack`
// is the project's "pack" member, or empty.
fs::path write_project(const kiln::test::TempDir& dir, const std::string& pack = "") {
  const fs::path p = dir.path() / "levels.kiln.json";
  std::ofstream(p) << R"({"kiln": 1, "name": "levels",)" << (pack.empty() ? "" : pack + ",") << R"(
    "ops": [{"id": "sphere", "op": "mesh.icosphere", "params": {"level": 6}},
            {"id": "noise", "op": "texture.perlin", "params": {"width": 512, "height": 512}},
            {"id": "bc1", "op": "texture.format", "in": ["noise"], "params": {"format": "bc1"}}],
    "exports": [
      {"name": "float", "mesh": "sphere", "compression": "zstd",
       "vertex": {"attributes": ["position", "normal", "tangent", "uv0", "uv1", "color0"]}},
      {"name": "small", "mesh": "sphere", "compression": "meshopt_zstd",
       "vertex": {"position": "unorm16", "normal": "oct16", "uv": "float16"}},
      {"name": "tex", "texture": "bc1"}]})";
  return p;
}

std::vector<std::vector<uint8_t>> decoded_chunks(const fs::path& pack) {
  const kiln::PackReader r = kiln::PackReader::open(pack);
  std::vector<std::vector<uint8_t>> out;
  for (size_t i = 0; i < r.chunk_count(); ++i) out.push_back(r.decode(i));
  return out;
}

RunResult bake(const fs::path& project, const fs::path& out, std::vector<std::string> extra) {
  std::vector<std::string> args{"bake", project.string(), "-o", out.string()};
  args.insert(args.end(), extra.begin(), extra.end());
  return kiln(args);
}

TEST(PackLevel, EveryLevelIsByteIdenticalOnOneAndFourThreadsAndDecodesAlike) {
  kiln::test::TempDir dir;
  const fs::path project = write_project(dir);
  std::vector<std::vector<uint8_t>> first;
  std::vector<std::string> packs;
  for (const char* level : kLevels) {
    kiln::test::TempDir a, b;
    ASSERT_EQ(bake(project, a.path(), {"--pack-level", level, "-j", "1"}).code, 0) << level;
    ASSERT_EQ(bake(project, b.path(), {"--pack-level", level, "-j", "4"}).code, 0) << level;
    for (const fs::path& f : files_in(a.path()))
      EXPECT_EQ(slurp(f), slurp(b.path() / f.filename()))
          << f.filename() << " at " << level << " differs between -j 1 and -j 4";
    const std::vector<std::vector<uint8_t>> chunks = decoded_chunks(a.path() / "levels.kpack");
    if (first.empty()) first = chunks;
    EXPECT_TRUE(chunks == first) << level << " decodes to other chunks than fast";
    packs.push_back(slurp(a.path() / "levels.kpack"));
  }
  EXPECT_NE(packs[0], packs[1]);
  EXPECT_NE(packs[1], packs[2]);
  EXPECT_LT(packs[2].size(), packs[0].size());  // max is smaller than fast
}

// The pack level the report of a bake gives.
std::string reported_level(const fs::path& project, std::vector<std::string> extra,
                           std::string* pack = nullptr) {
  kiln::test::TempDir out;
  const fs::path report = out.path() / "report.json";
  extra.insert(extra.end(), {"--report", report.string()});
  EXPECT_EQ(bake(project, out.path() / "o", extra).code, 0);
  if (pack) *pack = slurp(out.path() / "o" / "levels.kpack");
  return json::parse(slurp(report))["projects"][0]["pack"].value("level", "(none)");
}

TEST(PackLevel, TheCommandLineOverridesTheProject) {
  kiln::test::TempDir plain_dir, max_dir;
  const fs::path plain = write_project(plain_dir);
  const fs::path max = write_project(max_dir, R"("pack": {"level": "max"})");
  std::string plain_max, project_max, overridden;
  EXPECT_EQ(reported_level(plain, {}), "default");
  EXPECT_EQ(reported_level(plain, {"--pack-level", "max"}, &plain_max), "max");
  EXPECT_EQ(reported_level(max, {}, &project_max), "max");
  EXPECT_EQ(reported_level(max, {"--pack-level", "fast"}, &overridden), "fast");
  EXPECT_EQ(project_max, plain_max);
  EXPECT_NE(overridden, project_max);
}

TEST(PackLevel, BadLevelsAreErrors) {
  kiln::test::TempDir dir, out;
  const fs::path project = write_project(dir);
  for (const char* cmd : {"bake", "watch"}) {
    const RunResult r =
        kiln({cmd, project.string(), "-o", out.path().string(), "--pack-level", "medium"});
    EXPECT_EQ(r.code, 2) << cmd;
    EXPECT_NE(r.err.find("--pack-level"), std::string::npos) << r.err;
  }
  EXPECT_TRUE(files_in(out.path()).empty());

  kiln::test::TempDir bad_dir;
  const fs::path bad = write_project(bad_dir, R"("pack": {"level": "fastest"})");
  for (const RunResult& r :
       {kiln({"check", bad.string()}), kiln({"bake", bad.string(), "-o", out.path().string()})}) {
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("levels.kiln.json:1:"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("/pack/level"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("unknown pack level 'fastest'"), std::string::npos) << r.err;
  }
  EXPECT_TRUE(files_in(out.path()).empty());
}

}  // namespace
