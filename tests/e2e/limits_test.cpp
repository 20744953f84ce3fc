// End-to-end: the caps of docs/limits.md as `kiln bake` applies them to
// projects that ask for too much, each error naming the op, the JSON pointer
// of what asked and the flag that raises the cap.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/run_kiln.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;

using kiln::test::kiln;
using kiln::test::RunResult;

const fs::path kPngBomb = fs::path(KILN_TEST_DATA) / "hostile/png_bomb_100000.png";

// Writes project `name`.kiln.json with `ops` (JSON text) exporting `exports`.
fs::path write_project(const kiln::test::TempDir& dir, const std::string& name,
                       const std::string& ops, const std::string& exports) {
  const fs::path path = dir.path() / (name + ".kiln.json");
  std::ofstream(path) << "{\"kiln\": 1, \"name\": \"" << name << "\", \"ops\": " << ops
                      << ", \"exports\": " << exports << "}";
  return path;
}

RunResult bake(const kiln::test::TempDir& dir, const fs::path& project,
               std::vector<std::string> flags = {}) {
  std::vector<std::string> args = {"bake", project.string(), "-o", (dir.path() / "out").string()};
  args.insert(args.end(), flags.begin(), flags.end());
  return kiln(args);
}

bool has(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

TEST(Limits, TextureSideOverTheCapNamesOpPointerAndFlag) {
  kiln::test::TempDir dir;
  const fs::path project =
      write_project(dir, "wide",
                    R"([{"id": "small", "op": "texture.flat", "params": {"width": 4, "height": 4}},
                        {"id": "strip", "op": "texture.gradient",
                         "params": {"width": 16384, "height": 1}}])",
                    R"([{"name": "strip", "texture": "strip"}])");
  RunResult r = bake(dir, project);
  EXPECT_NE(r.code, 0);
  EXPECT_TRUE(has(r.err, "wide.kiln.json:")) << r.err;
  EXPECT_TRUE(has(r.err, "error: op 'strip'")) << r.err;
  EXPECT_TRUE(has(r.err, "/ops/1/params/width")) << r.err;
  EXPECT_TRUE(has(r.err, "16384")) << r.err;
  EXPECT_TRUE(has(r.err, "--max-texture-side")) << r.err;
  EXPECT_FALSE(fs::exists(dir.path() / "out/strip.png"));

  RunResult raised = bake(dir, project, {"--max-texture-side", "16384"});
  ASSERT_EQ(raised.code, 0) << raised.err;
  EXPECT_TRUE(fs::exists(dir.path() / "out/strip.png"));
}

TEST(Limits, TextureSideFlagRefusesMoreThanTheCeiling) {
  kiln::test::TempDir dir;
  const fs::path project = write_project(
      dir, "flat", R"([{"id": "f", "op": "texture.flat", "params": {"width": 4, "height": 4}}])",
      R"([{"name": "f", "texture": "f"}])");
  RunResult r = bake(dir, project, {"--max-texture-side", "32769"});
  EXPECT_NE(r.code, 0);
  EXPECT_TRUE(has(r.err, "--max-texture-side")) << r.err;
}

TEST(Limits, ImportedPngBombIsRefusedFromItsHeader) {
  kiln::test::TempDir dir;
  fs::copy_file(kPngBomb, dir.path() / "bomb.png");
  const fs::path project = write_project(
      dir, "bomb", R"([{"id": "img", "op": "texture.import", "params": {"file": "bomb.png"}}])",
      R"([{"name": "img", "texture": "img"}])");
  RunResult r = bake(dir, project);
  EXPECT_NE(r.code, 0);
  EXPECT_TRUE(has(r.err, "error: op 'img'")) << r.err;
  EXPECT_TRUE(has(r.err, "/ops/0/params/file")) << r.err;
  EXPECT_TRUE(has(r.err, "bomb.png")) << r.err;
  EXPECT_TRUE(has(r.err, "100000x100000")) << r.err;
  EXPECT_TRUE(has(r.err, "--max-texture-side")) << r.err;

  RunResult small = bake(dir, project, {"--max-import-bytes", "64"});
  EXPECT_NE(small.code, 0);
  EXPECT_TRUE(has(small.err, "/ops/0/params/file")) << small.err;
  EXPECT_TRUE(has(small.err, "69 bytes")) << small.err;
  EXPECT_TRUE(has(small.err, "--max-import-bytes")) << small.err;
}

// A cube has 6 quads, 24 corners: 2 levels make 96 faces, 10 copies 60.
const char* kCubeOps = R"([
  {"id": "box", "op": "mesh.cube"},
  {"id": "smooth", "op": "mesh.subdivide", "in": ["box"], "params": {"levels": 2}},
  {"id": "row", "op": "mesh.multiply", "in": ["box"], "params": {"copies": 10}}
])";

TEST(Limits, SubdivideOverMaxFacesFailsBeforeRunning) {
  kiln::test::TempDir dir;
  const fs::path project =
      write_project(dir, "smooth", kCubeOps, R"([{"name": "smooth", "mesh": "smooth"}])");
  RunResult r = bake(dir, project, {"--max-faces", "95"});
  EXPECT_NE(r.code, 0);
  EXPECT_TRUE(has(r.err, "error: op 'smooth'")) << r.err;
  EXPECT_TRUE(has(r.err, "/ops/1/params/levels")) << r.err;
  EXPECT_TRUE(has(r.err, "would make 96 faces")) << r.err;
  EXPECT_TRUE(has(r.err, "--max-faces")) << r.err;
  ASSERT_EQ(bake(dir, project, {"--max-faces", "96"}).code, 0);
}

TEST(Limits, MultiplyOverMaxFacesFailsBeforeRunning) {
  kiln::test::TempDir dir;
  const fs::path project =
      write_project(dir, "row", kCubeOps, R"([{"name": "row", "mesh": "row"}])");
  RunResult r = bake(dir, project, {"--max-faces", "59"});
  EXPECT_NE(r.code, 0);
  EXPECT_TRUE(has(r.err, "error: op 'row'")) << r.err;
  EXPECT_TRUE(has(r.err, "/ops/2/params/copies")) << r.err;
  EXPECT_TRUE(has(r.err, "60 faces")) << r.err;
  EXPECT_TRUE(has(r.err, "--max-faces")) << r.err;
  ASSERT_EQ(bake(dir, project, {"--max-faces", "60"}).code, 0);
}

TEST(Limits, TinyMemoryBudgetFailsNamingTheOpAndFlag) {
  kiln::test::TempDir dir;
  // 16 x 16 RGBA16 is 2 KiB, over a 1 KiB budget even alone.
  const fs::path project = write_project(
      dir, "flat", R"([{"id": "f", "op": "texture.flat", "params": {"width": 16, "height": 16}}])",
      R"([{"name": "f", "texture": "f"}])");
  RunResult r = bake(dir, project, {"--max-memory", "1K"});
  EXPECT_NE(r.code, 0);
  EXPECT_TRUE(has(r.err, "error: op 'f'")) << r.err;
  EXPECT_TRUE(has(r.err, "MiB")) << r.err;
  EXPECT_TRUE(has(r.err, "--max-memory")) << r.err;
  ASSERT_EQ(bake(dir, project, {"--max-memory", "1M"}).code, 0);
}

TEST(Limits, MemoryBudgetDoesNotChangeTheOutputs) {
  kiln::test::TempDir free_dir, tight_dir;
  const std::string ops = R"([
    {"id": "a", "op": "texture.perlin", "params": {"width": 64, "height": 64, "seed": 1}},
    {"id": "b", "op": "texture.perlin", "params": {"width": 64, "height": 64, "seed": 2}},
    {"id": "c", "op": "texture.blur", "in": ["a"], "params": {"radius": 2}},
    {"id": "d", "op": "texture.blur", "in": ["b"], "params": {"radius": 2}}
  ])";
  const std::string exports = R"([{"name": "c", "texture": "c"}, {"name": "d", "texture": "d"}])";
  const fs::path free_project = write_project(free_dir, "p", ops, exports);
  const fs::path tight_project = write_project(tight_dir, "p", ops, exports);
  ASSERT_EQ(bake(free_dir, free_project, {"-j", "2"}).code, 0);
  // 64 x 64 is 32 KiB: room for about three results at once.
  RunResult r = bake(tight_dir, tight_project, {"-j", "2", "--max-memory", "100K"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(kiln::test::files_below(free_dir.path() / "out"),
            kiln::test::files_below(tight_dir.path() / "out"));
}

TEST(Limits, MaxOpsCountsTheOpsOfTheProject) {
  kiln::test::TempDir dir;
  const fs::path project = write_project(dir, "three",
                                         R"([{"id": "a", "op": "texture.flat"},
                                             {"id": "b", "op": "texture.flat"},
                                             {"id": "c", "op": "texture.flat"}])",
                                         R"([{"name": "a", "texture": "a"}])");
  RunResult r = bake(dir, project, {"--max-ops", "2"});
  EXPECT_NE(r.code, 0);
  EXPECT_TRUE(has(r.err, "three.kiln.json:")) << r.err;
  EXPECT_TRUE(has(r.err, "more than 2 ops")) << r.err;
  EXPECT_TRUE(has(r.err, "--max-ops")) << r.err;
  ASSERT_EQ(bake(dir, project, {"--max-ops", "3"}).code, 0);
}

TEST(Limits, MaxIncludeDepthZeroRefusesAnyInclude) {
  kiln::test::TempDir dir;
  dir.write("lib.kiln.json",
            R"({"kiln": 1, "name": "lib", "ops": [{"id": "f", "op": "texture.flat"}]})");
  const fs::path project = dir.path() / "main.kiln.json";
  std::ofstream(project) << R"({"kiln": 1, "name": "main", "include": ["lib.kiln.json"],
    "ops": [], "exports": [{"name": "f", "texture": "f"}]})";
  RunResult r = bake(dir, project, {"--max-include-depth", "0"});
  EXPECT_NE(r.code, 0);
  EXPECT_TRUE(has(r.err, "main.kiln.json:")) << r.err;
  EXPECT_TRUE(has(r.err, "--max-include-depth")) << r.err;
  ASSERT_EQ(bake(dir, project, {"--max-include-depth", "1"}).code, 0);
}

}  // namespace
