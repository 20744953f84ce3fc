// OBJ files as a stranger may write them: material libraries outside the
// project, indices past the vertices or before the first one. Each is an
// error naming the file, the line and the offending path or index.
#include <filesystem>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "formats/io/read_file.h"
#include "formats/io/read_scope.h"
#include "formats/obj/obj_reader.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;

const fs::path kHostile = fs::path(KILN_TEST_DATA) / "hostile";

std::string obj_error(const fs::path& path, const fs::path& root, uint64_t max_bytes = 1 << 20) {
  try {
    kiln::read_obj(path, kiln::ReadScope(root), max_bytes);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

std::string hostile_error(const char* name) {
  return obj_error(kHostile / name, kHostile);
}

// A path as kiln's messages quote it.
std::string quoted(const fs::path& p) {
  return kiln::in_quotes(p.string());
}

#define EXPECT_HAS(haystack, needle) \
  EXPECT_NE((haystack).find(needle), std::string::npos) << (haystack) << "\nwant: " << (needle)

TEST(ObjReaderHostile, MtllibOutsideTheScopeIsAnError) {
  EXPECT_HAS(hostile_error("mtllib_absolute.obj"),
             quoted(kHostile / "mtllib_absolute.obj") +
                 ": line 1: mtllib \"/etc/passwd\": absolute paths are not read");
  EXPECT_HAS(
      hostile_error("mtllib_dotdot.obj"),
      quoted(kHostile / "mtllib_dotdot.obj") + ": line 2: mtllib \"../../x.mtl\": resolves to " +
          quoted(fs::weakly_canonical(kHostile / "../../x.mtl")) + ", outside the project root");
  EXPECT_HAS(hostile_error("mtllib_uri.obj"),
             quoted(kHostile / "mtllib_uri.obj") +
                 ": line 1: mtllib \"file:///etc/passwd\": URIs are not read");
}

TEST(ObjReaderHostile, MtllibInsideTheScopeIsNotRead) {
  kiln::test::TempDir project;
  // Neither library exists, and one is a folder: nothing reads them.
  fs::create_directories(project.path() / "mats" / "dir.mtl");
  const fs::path obj = project.write(
      "m.obj", "mtllib missing.mtl mats/dir.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_EQ(kiln::read_obj(obj, kiln::ReadScope(project.path()), 1 << 20).face_count(), 1u);
}

TEST(ObjReaderHostile, MtllibLinkedOutsideTheScopeIsAnError) {
  kiln::test::TempDir project, elsewhere;
  const fs::path target = elsewhere.write("real.mtl", "newmtl x\n");
  fs::create_symlink(target, project.path() / "link.mtl");
  const fs::path obj = project.write("m.obj", "v 0 0 0\nmtllib link.mtl\n");
  EXPECT_HAS(obj_error(obj, project.path()),
             quoted(obj) + ": line 2: mtllib \"link.mtl\": resolves to " +
                 quoted(fs::canonical(target)) + ", outside the project root");
}

TEST(ObjReaderHostile, IndicesOutOfRangeNameTheLine) {
  EXPECT_EQ(hostile_error("bad_indices.obj"),
            quoted(kHostile / "bad_indices.obj") +
                ": line 5: vertex index 4 is out of range (3 defined so far)");
  EXPECT_EQ(hostile_error("negative_indices.obj"),
            quoted(kHostile / "negative_indices.obj") +
                ": line 5: vertex index -4 is out of range (3 defined so far)");
  try {
    kiln::read_obj_text("v 0 0 0\nf -1 -1 -1\nv 1 1 1\nf -9223372036854775808 1 2\n", "mem.obj",
                        nullptr, {});
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "\"mem.obj\": line 4: vertex index -9223372036854775808 is out of range (2 defined "
              "so far)");
  }
}

TEST(ObjReaderHostile, FileSizeIsCapped) {
  kiln::test::TempDir project;
  const fs::path obj = project.write("big.obj", std::string(2000, '\n'));
  EXPECT_EQ(obj_error(obj, project.path(), 1000),
            quoted(obj) + ": the file is 2000 bytes, more than the limit of 1000");
}

TEST(ObjReaderHostile, FromMemoryWithoutAScopeSkipsTheCheck) {
  const kiln::ObjMesh m = kiln::read_obj_text(
      "mtllib /etc/passwd\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "mem.obj", nullptr, {});
  EXPECT_EQ(m.face_count(), 1u);
  try {
    const kiln::ReadScope scope(fs::temp_directory_path());
    kiln::read_obj_text("mtllib /etc/passwd\n", "mem.obj", &scope, fs::temp_directory_path());
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_HAS(std::string(e.what()),
               "\"mem.obj\": line 1: mtllib \"/etc/passwd\": absolute paths are not read");
  }
}

}  // namespace
