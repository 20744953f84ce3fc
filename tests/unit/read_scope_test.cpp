// ReadScope: which files a project may name, after following links.
#include "formats/io/read_scope.h"

#include <fstream>

#include <gtest/gtest.h>

#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using kiln::PathError;
using kiln::ReadScope;

class ReadScopeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root = fs::canonical(dir.path()) / "project";
    outside = fs::canonical(dir.path()) / "outside";
    fs::create_directories(root / "lib");
    fs::create_directories(outside);
    std::ofstream(root / "lib" / "a.png") << "a";
    std::ofstream(outside / "secret.txt") << "secret";
  }
  // The reason the scope gives for refusing `reference` written in `base`,
  // or "admitted" when it does not refuse.
  std::string why(const ReadScope& scope, const fs::path& base, const std::string& reference) {
    try {
      scope.resolve(base, reference);
      return "admitted";
    } catch (const PathError& e) {
      return e.what();
    }
  }
  kiln::test::TempDir dir;
  fs::path root, outside;
};

TEST_F(ReadScopeTest, RelativePathsInsideTheRootResolveToTheirRealFile) {
  const ReadScope scope(root);
  EXPECT_EQ(scope.resolve(root, "lib/a.png"), root / "lib" / "a.png");
  EXPECT_EQ(scope.resolve(root / "lib", "../lib/./a.png"), root / "lib" / "a.png");
  // A file that does not exist yet resolves too: existence is the caller's check.
  EXPECT_EQ(scope.resolve(root, "lib/missing.png"), root / "lib" / "missing.png");
}

TEST_F(ReadScopeTest, DotDotEscapesAreRefusedNamingWhereTheyLead) {
  const ReadScope scope(root);
  const std::string w = why(scope, root / "lib", "../../../../etc/passwd");
  EXPECT_NE(w.find("resolves to \"/etc/passwd\", outside the project root"), std::string::npos)
      << w;
  EXPECT_NE(why(scope, root, "../outside/secret.txt").find("outside the project root"),
            std::string::npos);
  // A sibling folder whose name starts like the root's is outside too.
  fs::create_directories(dir.path() / "project2");
  EXPECT_NE(why(scope, root, "../project2/x").find("outside"), std::string::npos);
}

TEST_F(ReadScopeTest, AbsolutePathsAreRefusedUnlessAnAllowedFolderHoldsThem) {
  EXPECT_NE(why(ReadScope(root), root, "/etc/passwd").find("absolute paths are not read"),
            std::string::npos);
  // Even one inside the root: a project names its files relative to itself.
  EXPECT_NE(why(ReadScope(root), root, (root / "lib/a.png").string()).find("absolute"),
            std::string::npos);
  const ReadScope opened(root, {outside});
  EXPECT_EQ(opened.resolve(root, (outside / "secret.txt").string()), outside / "secret.txt");
  EXPECT_EQ(opened.resolve(root, "../outside/secret.txt"), outside / "secret.txt");
  EXPECT_EQ(why(opened, root, "/etc/passwd").find("absolute"), 0u);
}

TEST_F(ReadScopeTest, UrisOfEverySchemeAreRefused) {
  const ReadScope scope(root);
  for (const char* uri : {"file:///etc/passwd", "file:lib/a.png", "http://example.com/a.png",
                          "https://x/y", "data:application/octet-stream;base64,AAAA", "C:a.png"})
    EXPECT_NE(why(scope, root, uri).find("URIs are not read"), std::string::npos) << uri;
  // A colon later in a path is no scheme.
  EXPECT_EQ(why(scope, root, "lib/a:b.png"), "admitted");
  EXPECT_EQ(why(scope, root, "./file:x"), "admitted");
}

TEST_F(ReadScopeTest, SymbolicLinksAreFollowedBeforeTheCheck) {
  const ReadScope scope(root);
  fs::create_symlink(outside / "secret.txt", root / "innocent.png");
  fs::create_directory_symlink(outside, root / "lib" / "more");
  fs::create_symlink(root / "lib" / "a.png", root / "alias.png");
  EXPECT_NE(why(scope, root, "innocent.png").find("outside the project root"), std::string::npos);
  EXPECT_NE(why(scope, root, "lib/more/secret.txt").find("outside"), std::string::npos);
  // A link that stays inside is fine, and resolves to its target.
  EXPECT_EQ(scope.resolve(root, "alias.png"), root / "lib" / "a.png");
  // A root reached through a link is the link's target.
  fs::create_directory_symlink(root, dir.path() / "via-link");
  const ReadScope linked(dir.path() / "via-link");
  EXPECT_EQ(linked.resolve(dir.path() / "via-link", "lib/a.png"), root / "lib" / "a.png");
}

TEST_F(ReadScopeTest, EmptyAndNulPathsAndTheEmptyScopeAdmitNothing) {
  const ReadScope scope(root);
  EXPECT_NE(why(scope, root, "").find("empty"), std::string::npos);
  EXPECT_NE(why(scope, root, std::string("a\0b", 3)).find("NUL"), std::string::npos);
  EXPECT_NE(why(ReadScope(), root, "lib/a.png"), "admitted");
  EXPECT_FALSE(ReadScope().admits(root / "lib" / "a.png"));
  EXPECT_TRUE(scope.admits(root));
  EXPECT_FALSE(scope.admits(outside));
}

TEST(UriScheme, FollowsRfc3986) {
  EXPECT_TRUE(kiln::has_uri_scheme("file:///x"));
  EXPECT_TRUE(kiln::has_uri_scheme("svn+ssh://x"));
  EXPECT_TRUE(kiln::has_uri_scheme("a-b.c:"));
  EXPECT_FALSE(kiln::has_uri_scheme("1http://x"));
  EXPECT_FALSE(kiln::has_uri_scheme("dir/file:x"));
  EXPECT_FALSE(kiln::has_uri_scheme("no-colon"));
  EXPECT_FALSE(kiln::has_uri_scheme(""));
}

}  // namespace
