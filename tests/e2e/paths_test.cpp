// End-to-end: what a project may read is decided by --root and --allow-path;
// a refused path fails the bake naming the op and parameter, and leaves the
// output folder as it was.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "support/run_kiln.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using kiln::test::kiln;
using kiln::test::RunResult;

class Paths : public ::testing::Test {
 protected:
  void SetUp() override {
    dir.write("lib/base.kiln.json", R"({"kiln": 1, "name": "base",
        "ops": [{"id": "noise", "op": "texture.perlin", "params": {"width": 8, "height": 8}}]})");
    project = dir.write("proj/p.kiln.json", R"({"kiln": 1, "name": "p",
        "include": ["../lib/base.kiln.json"],
        "exports": [{"name": "noise", "texture": "noise"}]})");
    out = dir.path() / "out";
  }
  kiln::test::TempDir dir;
  fs::path project, out;
};

TEST_F(Paths, AnIncludeAboveTheProjectFolderNeedsRoot) {
  RunResult r = kiln({"bake", project.string(), "-o", out.string(), "--no-cache"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("error: /include/0: cannot include \"../lib/base.kiln.json\""),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("outside the project root"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  RunResult ok = kiln(
      {"bake", project.string(), "--root", dir.path().string(), "-o", out.string(), "--no-cache"});
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_TRUE(fs::exists(out / "p.kpack"));
}

TEST_F(Paths, ARefusedFileFailsTheBakeAndKeepsEarlierOutputs) {
  ASSERT_EQ(
      kiln({"bake", project.string(), "--root", dir.path().string(), "-o", out.string()}).code, 0);
  const std::string before = kiln::test::slurp(out / "p.kpack");
  fs::create_symlink("/etc/passwd", dir.path() / "proj/photo.png");
  dir.write("proj/p.kiln.json", R"({"kiln": 1, "name": "p",
      "include": ["../lib/base.kiln.json"],
      "ops": [{"id": "photo", "op": "texture.import", "params": {"file": "photo.png"}}],
      "exports": [{"name": "noise", "texture": "noise"}, {"name": "photo", "texture": "photo"}]})");
  RunResult r = kiln({"bake", project.string(), "--root", dir.path().string(), "-o", out.string()});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("error: op 'photo': /ops/0/params/file: parameter 'file': file "
                       "\"photo.png\": resolves to \"/etc/passwd\", outside the project root"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(kiln::test::slurp(out / "p.kpack"), before);
  EXPECT_FALSE(fs::exists(out / "photo.png"));
  // kiln check says the same without baking.
  RunResult c = kiln({"check", project.string(), "--root", dir.path().string()});
  EXPECT_EQ(c.code, 1);
  EXPECT_NE(c.err.find("/ops/0/params/file"), std::string::npos) << c.err;
}

TEST_F(Paths, AllowPathOpensAFolderForAbsolutePaths) {
  const fs::path shared = dir.path() / "shared";
  fs::create_directories(shared);
  fs::copy_file(fs::path(KILN_SOURCE_DIR) / "assets/textures/imported.png", shared / "a.png");
  dir.write("proj/p.kiln.json", R"({"kiln": 1, "name": "p",
      "ops": [{"id": "photo", "op": "texture.import", "params": {"file": ")" +
                                    (shared / "a.png").string() + R"("}}],
      "exports": [{"name": "photo", "texture": "photo"}]})");
  RunResult refused = kiln({"check", project.string()});
  EXPECT_EQ(refused.code, 1);
  EXPECT_NE(refused.err.find("absolute paths are not read unless --allow-path"), std::string::npos)
      << refused.err;
  RunResult allowed = kiln({"check", project.string(), "--allow-path", shared.string()});
  EXPECT_EQ(allowed.code, 0) << allowed.err;
  // --root and --allow-path name folders that exist.
  EXPECT_EQ(kiln({"check", project.string(), "--allow-path", (dir.path() / "nope").string()}).code,
            2);
  EXPECT_EQ(kiln({"bake", project.string(), "--root", (dir.path() / "nope").string()}).code, 2);
}

}  // namespace
