// The files `kiln watch` watches for a project (baker/cli/watch.h).
#include <filesystem>
#include <vector>

#include <gtest/gtest.h>

#include "baker/cli/watch.h"
#include "formats/project/project_file.h"
#include "support/temp_dir.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

fs::path normal(const fs::path& p) {
  return fs::absolute(p).lexically_normal();
}

TEST(WatchedFiles, HoldTheIncludesAndEveryImportedFileResolvedWhereItIsDeclared) {
  test::TempDir dir;
  dir.write("lib/mat.kiln.json", R"({"kiln": 1, "name": "lib", "ops": [
    {"id": "photo", "op": "texture.import", "params": {"file": "img/photo.png"}},
    {"id": "plain", "op": "texture.import"}]})");
  const fs::path root = dir.write("proj/p.kiln.json", R"({"kiln": 1, "name": "p",
    "include": ["../lib/mat.kiln.json", "missing.kiln.json"],
    "ops": [{"id": "m", "op": "mesh.import", "params": {"file": "meshes/m.obj"}},
            {"id": "abs", "op": "mesh.import", "params": {"file": "/data/a.obj"}},
            {"id": "typo", "op": "mesh.imprt", "params": {"file": "never.obj"}}],
    "exports": []})");
  LoadOptions o;
  o.root = dir.path();  // the include climbs out of proj/
  Diagnostics d;
  const std::vector<fs::path> files = watched_files(load_project(root, d, o), Registry::global());
  // Sorted; the include that does not exist yet is there, the unknown op's file is not, nor is
  // the absolute path the scope refuses, and texture.import without `file` reads its default
  // beside the file that declares it.
  const std::vector<fs::path> expected{
      normal(dir.path() / "lib/img/photo.png"),      normal(dir.path() / "lib/mat.kiln.json"),
      normal(dir.path() / "lib/texture.png"),        normal(dir.path() / "proj/meshes/m.obj"),
      normal(dir.path() / "proj/missing.kiln.json"), normal(root),
  };
  EXPECT_EQ(files, expected);
}

TEST(WatchedFiles, OfAnUnparsableRootAreTheRootAlone) {
  test::TempDir dir;
  const fs::path root = dir.write("p.kiln.json", R"({"kiln": 1, "include": ["a.kiln.json"],)");
  Diagnostics d;
  const std::vector<fs::path> files = watched_files(load_project(root, d), Registry::global());
  EXPECT_TRUE(d.has_errors());
  EXPECT_EQ(files, std::vector<fs::path>{normal(root)});
}

TEST(WatchedFiles, OfAMissingRootAreTheRoot) {
  test::TempDir dir;
  Diagnostics d;
  const fs::path root = dir.path() / "later.kiln.json";
  EXPECT_EQ(watched_files(load_project(root, d), Registry::global()),
            std::vector<fs::path>{normal(root)});
}

}  // namespace
}  // namespace kiln
