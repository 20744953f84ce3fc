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
  Diagnostics d;
  Project p = load_project(root, d);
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

TEST(ProjectInclude, MissingRootFileIsAnError) {
  Diagnostics d;
  load_project("/nonexistent/dir/p.kiln.json", d);
  ASSERT_EQ(d.error_count(), 1u);
  EXPECT_EQ(d.all()[0].format(), "/nonexistent/dir/p.kiln.json:1:1: error: no such file");
}

}  // namespace
}  // namespace kiln
