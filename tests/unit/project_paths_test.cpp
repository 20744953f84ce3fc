// A project from a stranger names files and outputs: each file parameter must
// stay inside the project root after links are followed, and each name must
// make a plain file name. Every refusal names the file, the op id and the
// JSON pointer of the parameter.
#include <gtest/gtest.h>

#include "baker/graph/graph.h"
#include "formats/project/project_file.h"
#include "support/temp_dir.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

class ProjectPaths : public ::testing::Test {
 protected:
  void SetUp() override {
    dir.write("proj/imported.png", "not really a png");
    dir.write("secret/key.txt", "secret");
  }
  // Diagnostics of checking proj/p.kiln.json holding one texture.import of `file`.
  Diagnostics check_import(const std::string& file, const LoadOptions& o = {}) {
    auto path = dir.write("proj/p.kiln.json",
                          "{\"kiln\": 1, \"name\": \"p\",\n"
                          "\"ops\": [{\"id\": \"photo\", \"op\": \"texture.import\", "
                          "\"params\": {\"file\": \"" +
                              file +
                              "\"}}],\n"
                              "\"exports\": [{\"name\": \"x\", \"texture\": \"photo\"}]}");
    Diagnostics d;
    Project p = load_project(path, d, o);
    if (!d.has_errors()) build_graph(p, Registry::global(), d);
    return d;
  }
  // The one error's message, checking where it points.
  std::string refusal(const std::string& file, const LoadOptions& o = {}) {
    Diagnostics d = check_import(file, o);
    if (d.error_count() != 1) return "expected one error, found " + std::to_string(d.error_count());
    const Diagnostic& e = d.all()[0];
    EXPECT_EQ(e.op_id, "photo");
    EXPECT_EQ(e.pointer, "/ops/0/params/file");
    EXPECT_EQ(e.pos.line, 2);
    EXPECT_NE(e.file.find("p.kiln.json"), std::string::npos);
    return e.message;
  }
  test::TempDir dir;
};

TEST_F(ProjectPaths, AFileInsideTheRootIsAccepted) {
  EXPECT_EQ(check_import("imported.png").error_count(), 0u);
  EXPECT_EQ(check_import("./sub/../imported.png").error_count(), 0u);
}

TEST_F(ProjectPaths, ImageUriOfEtcPasswdIsRefusedNamingTheParameter) {
  const std::string m = refusal("../../../../etc/passwd");
  EXPECT_NE(m.find("parameter 'file': file \"../../../../etc/passwd\": resolves to "
                   "\"/etc/passwd\", outside the project root"),
            std::string::npos)
      << m;
}

TEST_F(ProjectPaths, AbsolutePathsNeedAnAllowedFolder) {
  const std::string secret = (dir.path() / "secret/key.txt").string();
  EXPECT_NE(refusal(secret).find("absolute paths are not read unless --allow-path"),
            std::string::npos);
  EXPECT_NE(refusal("/etc/passwd").find("absolute"), std::string::npos);
  LoadOptions o;
  o.allowed = {dir.path() / "secret"};
  EXPECT_EQ(check_import(secret, o).error_count(), 0u);
  EXPECT_NE(refusal("/etc/passwd", o).find("absolute"), std::string::npos);
}

TEST_F(ProjectPaths, FileUrisAndOtherSchemesAreRefused) {
  EXPECT_NE(refusal("file:///etc/passwd").find("URIs are not read"), std::string::npos);
  EXPECT_NE(refusal("http://example.com/a.png").find("URIs are not read"), std::string::npos);
}

TEST_F(ProjectPaths, ALinkInsideTheRootThatPointsOutsideIsRefused) {
  fs::create_symlink(dir.path() / "secret/key.txt", dir.path() / "proj/innocent.png");
  const std::string m = refusal("innocent.png");
  EXPECT_NE(m.find("secret/key.txt\", outside the project root"), std::string::npos) << m;
  // With --root above both, the same link is fine.
  LoadOptions o;
  o.root = dir.path();
  EXPECT_EQ(check_import("innocent.png", o).error_count(), 0u);
}

TEST_F(ProjectPaths, RefusedFilesAreNeverHashed) {
  // build_graph hashes the content of every file parameter; a refused one
  // must not be opened for it. The graph of a refused file has no nodes.
  fs::create_symlink("/etc/passwd", dir.path() / "proj/passwd.png");
  auto path = dir.write("proj/p.kiln.json",
                        R"({"kiln": 1, "name": "p", "ops": [{"id": "photo", "op": "texture.import",
                            "params": {"file": "passwd.png"}}],
                            "exports": [{"name": "x", "texture": "photo"}]})");
  Diagnostics d;
  Project p = load_project(path, d);
  Graph g = build_graph(p, Registry::global(), d);
  EXPECT_EQ(d.error_count(), 1u);
  for (const GraphNode& n : g.nodes) EXPECT_TRUE(n.files.empty());
}

TEST_F(ProjectPaths, TheDefaultFontIsKilnsOwnAndAlwaysReadable) {
  auto path = dir.write("proj/t.kiln.json",
                        R"({"kiln": 1, "name": "t", "ops": [{"id": "label", "op": "texture.text"}],
                            "exports": [{"name": "x", "texture": "label"}]})");
  Diagnostics d;
  Project p = load_project(path, d);
  Graph g = build_graph(p, Registry::global(), d);
  for (const Diagnostic& x : d.all()) ADD_FAILURE() << x.format();
  ASSERT_EQ(g.nodes.size(), 1u);
  EXPECT_TRUE(g.nodes[0].files.at("font").is_absolute());
}

TEST(OutputNames, SeparatorsDotsEmptyAndReservedNamesAreRefused) {
  for (const char* bad : {"", ".", "..", "../evil", "a/b", "a\\b", ".hidden", "trailing.", "CON",
                          "nul", "Nul.glb", "com1", "LPT9.kpack", "aux.x", "a b", "é"})
    EXPECT_FALSE(is_valid_output_name(bad)) << bad;
  for (const char* good : {"a", "demo", "stone_wall-2", "v1.2", "console", "com10", "lpt", "nul_"})
    EXPECT_TRUE(is_valid_output_name(good)) << good;
  EXPECT_FALSE(is_valid_output_name(std::string(kMaxOutputName + 1, 'a')));
}

TEST(OutputNames, AnExportNamedLikeADeviceIsAnErrorAtItsName) {
  Diagnostics d;
  Project p = load_project_text(
      R"({"kiln": 1, "name": "p", "ops": [{"id": "t", "op": "texture.flat"}],
          "exports": [{"name": "CON", "texture": "t"}]})",
      "p.kiln.json", d);
  ASSERT_EQ(d.error_count(), 1u);
  EXPECT_EQ(d.all()[0].pointer, "/exports/0/name");
  EXPECT_NE(d.all()[0].message.find("reserved device name"), std::string::npos);
}

}  // namespace
}  // namespace kiln
