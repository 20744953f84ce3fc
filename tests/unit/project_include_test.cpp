#include <gtest/gtest.h>

#include "baker/graph/graph.h"
#include "formats/project/project_file.h"
#include "support/temp_dir.h"

namespace kiln {
namespace {

TEST(ProjectInclude, MergesOpsRelativeToTheIncludingFile) {
  test::TempDir dir;
  dir.write("lib/tex.kiln.json",
            R"({"kiln": 1, "name": "lib", "include": ["more/base.kiln.json"],
                "ops": [{"id": "soft", "op": "texture.blur", "in": ["base"]}]})");
  dir.write("lib/more/base.kiln.json",
            R"({"kiln": 1, "name": "base", "ops": [{"id": "base", "op": "texture.perlin"}]})");
  auto root = dir.write("proj/p.kiln.json",
                        R"({"kiln": 1, "name": "p", "include": ["../lib/tex.kiln.json"],
                            "exports": [{"name": "t", "texture": "soft"}]})");
  // ../lib lies outside proj/, so the root is their common folder.
  LoadOptions o;
  o.root = dir.path();
  Diagnostics d;
  Project p = load_project(root, d, o);
  Graph g = build_graph(p, Registry::global(), d);
  for (const Diagnostic& x : d.all()) ADD_FAILURE() << x.format();
  EXPECT_EQ(p.docs.size(), 3u);
  ASSERT_EQ(g.nodes.size(), 2u);
  EXPECT_EQ(g.exports.size(), 1u);
}

TEST(ProjectInclude, DiamondIncludesLoadOnce) {
  test::TempDir dir;
  dir.write("a.kiln.json", R"({"kiln": 1, "name": "a", "include": ["c.kiln.json"]})");
  dir.write("b.kiln.json", R"({"kiln": 1, "name": "b", "include": ["c.kiln.json"]})");
  dir.write("c.kiln.json",
            R"({"kiln": 1, "name": "c", "ops": [{"id": "x", "op": "texture.flat"}]})");
  auto root = dir.write("p.kiln.json",
                        R"({"kiln": 1, "name": "p", "include": ["a.kiln.json", "b.kiln.json"]})");
  Diagnostics d;
  Project p = load_project(root, d);
  EXPECT_FALSE(d.has_errors());
  EXPECT_EQ(p.ops.size(), 1u);
}

TEST(ProjectInclude, CycleIsAnErrorAtTheIncludeThatClosesIt) {
  test::TempDir dir;
  dir.write("a.kiln.json", "{\"kiln\": 1, \"name\": \"a\",\n \"include\": [\"b.kiln.json\"]}");
  dir.write("b.kiln.json", "{\"kiln\": 1, \"name\": \"b\",\n\n \"include\": [\"a.kiln.json\"]}");
  Diagnostics d;
  load_project(dir.path() / "a.kiln.json", d);
  ASSERT_EQ(d.error_count(), 1u);
  const Diagnostic& e = d.all()[0];
  EXPECT_EQ(e.pointer, "/include/0");
  EXPECT_EQ(e.pos.line, 3);
  EXPECT_EQ(e.pos.col, 14);
  EXPECT_NE(e.file.find("b.kiln.json"), std::string::npos);
  EXPECT_NE(e.message.find("include cycle: a.kiln.json -> b.kiln.json -> a.kiln.json"),
            std::string::npos)
      << e.message;
}

TEST(ProjectInclude, DuplicateIdAcrossFilesNamesBothPlaces) {
  test::TempDir dir;
  dir.write("lib.kiln.json",
            R"({"kiln": 1, "name": "lib", "ops": [{"id": "x", "op": "texture.flat"}]})");
  auto root = dir.write("p.kiln.json",
                        "{\"kiln\": 1, \"name\": \"p\", \"include\": [\"lib.kiln.json\"],\n"
                        "\"ops\": [{\"id\": \"x\", \"op\": \"texture.flat\"}]}");
  Diagnostics d;
  load_project(root, d);
  ASSERT_EQ(d.error_count(), 1u);
  const Diagnostic& e = d.all()[0];
  EXPECT_NE(e.file.find("lib.kiln.json"), std::string::npos) << e.format();
  EXPECT_NE(e.message.find("p.kiln.json:2:9"), std::string::npos) << e.message;
}

TEST(ProjectInclude, MissingIncludeIsAnErrorAtItsPath) {
  test::TempDir dir;
  auto root = dir.write("p.kiln.json",
                        "{\"kiln\": 1, \"name\": \"p\",\n \"include\": [\"nope.kiln.json\"]}");
  Diagnostics d;
  load_project(root, d);
  ASSERT_EQ(d.error_count(), 1u);
  EXPECT_EQ(d.all()[0].pointer, "/include/0");
  EXPECT_EQ(d.all()[0].pos.line, 2);
  EXPECT_NE(d.all()[0].message.find("no such file"), std::string::npos);
}

TEST(ProjectInclude, ErrorsInsideAnIncludeNameThatFile) {
  test::TempDir dir;
  dir.write("lib.kiln.json",
            "{\"kiln\": 1, \"name\": \"lib\",\n \"ops\": [{\"id\": \"x\", \"op\": "
            "\"texture.flat\", \"params\": {\"widht\": 3}}]}");
  auto root = dir.write(
      "p.kiln.json",
      R"({"kiln": 1, "name": "p", "include": ["lib.kiln.json"], "exports": [{"name": "x", "texture": "x"}]})");
  Diagnostics d;
  Project p = load_project(root, d);
  build_graph(p, Registry::global(), d);
  ASSERT_EQ(d.error_count(), 1u);
  EXPECT_NE(d.all()[0].file.find("lib.kiln.json"), std::string::npos);
  EXPECT_EQ(d.all()[0].pos.line, 2);
  EXPECT_EQ(d.all()[0].hint, "did you mean 'width'?");
}

// The one error of loading `root` with `o`, formatted.
std::string only_error(const std::filesystem::path& root, const LoadOptions& o = {}) {
  Diagnostics d;
  load_project(root, d, o);
  if (d.error_count() != 1) {
    std::string all;
    for (const Diagnostic& x : d.all()) all += x.format() + "\n";
    return "expected one error, found:\n" + all;
  }
  return d.all()[0].format();
}

TEST(ProjectInclude, AnIncludeOutsideTheRootIsRefusedUntilTheRootHoldsIt) {
  test::TempDir dir;
  dir.write("lib/tex.kiln.json", R"({"kiln": 1, "name": "lib"})");
  auto root =
      dir.write("proj/p.kiln.json",
                "{\"kiln\": 1, \"name\": \"p\",\n \"include\": [\"../lib/tex.kiln.json\"]}");
  const std::string e = only_error(root);
  EXPECT_NE(e.find("p.kiln.json:2:14: error: /include/0: cannot include \"../lib/tex.kiln.json\": "
                   "resolves to"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("outside the project root"), std::string::npos) << e;
  EXPECT_NE(e.find("--root"), std::string::npos) << e;
  LoadOptions o;
  o.root = dir.path();
  Diagnostics d;
  load_project(root, d, o);
  EXPECT_FALSE(d.has_errors());
  // A top file outside --root is refused before anything is read.
  LoadOptions elsewhere;
  elsewhere.root = dir.path() / "lib";
  EXPECT_NE(only_error(root, elsewhere).find("the project file lies outside the project root"),
            std::string::npos);
}

TEST(ProjectInclude, AnIncludeThroughALinkThatPointsOutsideIsRefused) {
  test::TempDir dir;
  dir.write("elsewhere/evil.kiln.json", R"({"kiln": 1, "name": "evil"})");
  auto root = dir.write("proj/p.kiln.json",
                        R"({"kiln": 1, "name": "p", "include": ["lib/evil.kiln.json"]})");
  std::filesystem::create_directories(dir.path() / "proj/lib");
  std::filesystem::create_symlink(dir.path() / "elsewhere/evil.kiln.json",
                                  dir.path() / "proj/lib/evil.kiln.json");
  const std::string e = only_error(root);
  EXPECT_NE(e.find("cannot include \"lib/evil.kiln.json\": resolves to \""), std::string::npos)
      << e;
  EXPECT_NE(e.find("elsewhere/evil.kiln.json\", outside the project root"), std::string::npos) << e;
}

TEST(ProjectInclude, AbsoluteAndUriIncludesAreRefusedUnlessAllowed) {
  test::TempDir dir;
  auto lib = dir.write("shared/lib.kiln.json", R"({"kiln": 1, "name": "lib"})");
  auto root = dir.write("proj/p.kiln.json",
                        R"({"kiln": 1, "name": "p", "include": [")" + lib.string() + R"("]})");
  EXPECT_NE(only_error(root).find("absolute paths are not read unless --allow-path"),
            std::string::npos);
  LoadOptions o;
  o.allowed = {dir.path() / "shared"};
  Diagnostics d;
  load_project(root, d, o);
  EXPECT_FALSE(d.has_errors());
  auto uri = dir.write("proj/u.kiln.json",
                       R"({"kiln": 1, "name": "u", "include": ["file:///etc/passwd"]})");
  EXPECT_NE(only_error(uri, o).find("cannot include \"file:///etc/passwd\": URIs are not read"),
            std::string::npos);
}

TEST(ProjectInclude, IncludeDepthAndOpCountFollowTheirLimits) {
  test::TempDir dir;
  dir.write("b.kiln.json",
            R"({"kiln": 1, "name": "b", "ops": [{"id": "x", "op": "texture.perlin"}]})");
  dir.write("a.kiln.json", R"({"kiln": 1, "name": "a", "include": ["b.kiln.json"]})");
  auto root = dir.write("p.kiln.json", R"({"kiln": 1, "name": "p", "include": ["a.kiln.json"],
      "ops": [{"id": "y", "op": "texture.perlin"}]})");
  LoadOptions o;
  o.limits.max_include_depth = 1;  // p -> a is depth 1, a -> b depth 2
  EXPECT_NE(only_error(root, o).find("includes nested deeper than 1 (--max-include-depth)"),
            std::string::npos);
  o.limits.max_include_depth = 2;
  o.limits.max_ops = 1;
  EXPECT_NE(only_error(root, o).find("more than 1 ops in one project (--max-ops)"),
            std::string::npos);
  o.limits.max_ops = 2;
  Diagnostics d;
  load_project(root, d, o);
  EXPECT_FALSE(d.has_errors());
}

TEST(ProjectInclude, MissingRootFileIsAnError) {
  Diagnostics d;
  load_project("/nonexistent/dir/p.kiln.json", d);
  ASSERT_EQ(d.error_count(), 1u);
  EXPECT_EQ(d.all()[0].format(), "/nonexistent/dir/p.kiln.json:1:1: error: no such file");
}

}  // namespace
}  // namespace kiln
