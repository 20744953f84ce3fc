// glTF files as a stranger may write them: URIs that leave the project, sizes
// that lie, indices past the vertices. Each is an error naming the file and
// the offending URI, buffer or accessor, never a read outside the scope.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "formats/gltf/gltf_import.h"
#include "formats/io/read_file.h"
#include "formats/io/read_scope.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;

constexpr uint64_t kMaxBytes = uint64_t(1) << 20;
constexpr uint64_t kMaxTriangles = uint64_t(1) << 16;

const fs::path kHostile = fs::path(KILN_TEST_DATA) / "hostile";

// The error of importing `path` with the project root at `root`.
std::string gltf_error(const fs::path& path, const fs::path& root, uint64_t max_bytes = kMaxBytes,
                       uint64_t max_triangles = kMaxTriangles) {
  const kiln::ReadScope scope(root);
  try {
    kiln::read_gltf(path, scope, max_bytes, max_triangles);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

std::string hostile_error(const char* name) {
  return gltf_error(kHostile / name, kHostile);
}

// A path as kiln's messages quote it.
std::string quoted(const fs::path& p) {
  return kiln::in_quotes(p.string());
}

// One triangle whose buffer is `uri` (`length` bytes), and optionally an image.
std::string triangle_gltf(const std::string& uri, size_t length, const std::string& image = "") {
  std::string s =
      R"({"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}],
"bufferViews":[{"buffer":0,"byteLength":36}],"buffers":[{"byteLength":)";
  s += std::to_string(length);
  s += R"(,"uri":")" + uri + "\"}]";
  if (!image.empty()) s += R"(,"images":[{"uri":")" + image + "\"}]";
  return s + "}";
}

std::string triangle_bin() {
  const float p[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  return std::string(reinterpret_cast<const char*>(p), sizeof p);
}

#define EXPECT_HAS(haystack, needle) \
  EXPECT_NE((haystack).find(needle), std::string::npos) << (haystack) << "\nwant: " << (needle)

TEST(GltfImportHostile, ImageUriOutsideTheRootIsAnErrorNotARead) {
  const std::string e = hostile_error("image_escape.gltf");
  EXPECT_HAS(e, quoted(kHostile / "image_escape.gltf") +
                    ": image 0 URI \"../../../../etc/passwd\": resolves to \"");
  EXPECT_HAS(e, "outside the project root");
}

TEST(GltfImportHostile, FileUriBufferIsRefused) {
  EXPECT_HAS(hostile_error("buffer_file_uri.gltf"),
             quoted(kHostile / "buffer_file_uri.gltf") +
                 ": buffer 0 URI \"file:///etc/passwd\": URIs are not read");
}

TEST(GltfImportHostile, PercentEncodedDotDotIsDecodedAndCaught) {
  const fs::path target = fs::canonical(fs::path(KILN_TEST_DATA) / "meshes" / "Box.gltf");
  EXPECT_HAS(hostile_error("buffer_encoded_dotdot.gltf"),
             quoted(kHostile / "buffer_encoded_dotdot.gltf") +
                 ": buffer 0 URI \"%2e%2E/meshes/Box.gltf\": resolves to " + quoted(target) +
                 ", outside the project root");
}

TEST(GltfImportHostile, BufferLinkedOutsideTheRootIsRefused) {
  kiln::test::TempDir project, elsewhere;
  const fs::path secret = elsewhere.write("secret.bin", triangle_bin());
  fs::create_symlink(secret, project.path() / "link.bin");
  const fs::path gltf = project.write("model.gltf", triangle_gltf("link.bin", 36));
  EXPECT_HAS(gltf_error(gltf, project.path()),
             quoted(gltf) + ": buffer 0 URI \"link.bin\": resolves to " +
                 quoted(fs::canonical(secret)) + ", outside the project root");
  // The same link inside the project is followed.
  fs::create_symlink(project.write("data/real.bin", triangle_bin()), project.path() / "in.bin");
  const fs::path ok = project.write("ok.gltf", triangle_gltf("in.bin", 36));
  const kiln::ImportedScene scene =
      kiln::read_gltf(ok, kiln::ReadScope(project.path()), kMaxBytes, kMaxTriangles);
  ASSERT_EQ(scene.primitives.size(), 1u);
  EXPECT_EQ(scene.primitives[0].positions[1], glm::vec3(1, 0, 0));
}

TEST(GltfImportHostile, UrisArePercentDecodedOnceAndPlusIsLiteral) {
  kiln::test::TempDir project;
  project.write("my mesh.bin", triangle_bin());
  project.write("a+b.bin", triangle_bin());
  const kiln::ReadScope scope(project.path());
  for (const char* uri : {"my%20mesh.bin", "a+b.bin", "a%2Bb.bin"}) {
    SCOPED_TRACE(uri);
    const fs::path gltf = project.write("model.gltf", triangle_gltf(uri, 36));
    EXPECT_EQ(kiln::read_gltf(gltf, scope, kMaxBytes, kMaxTriangles).primitives.size(), 1u);
  }
  // "%2541" is "%41" on disk, which does not exist: no second decoding to "A".
  project.write("A.bin", triangle_bin());
  const fs::path gltf = project.write("twice.gltf", triangle_gltf("%2541.bin", 36));
  EXPECT_HAS(
      gltf_error(gltf, project.path()),
      "buffer 0 URI \"%2541.bin\": file " + quoted(project.path() / "%41.bin") + " does not exist");
  const fs::path broken = project.write("broken.gltf", triangle_gltf("a%2.bin", 36));
  EXPECT_HAS(gltf_error(broken, project.path()),
             "buffer 0 URI \"a%2.bin\": \"%\" must be followed by two hexadecimal digits");
}

TEST(GltfImportHostile, AbsoluteAndMissingBuffersNameTheUri) {
  kiln::test::TempDir project;
  const fs::path abs = project.write("abs.gltf", triangle_gltf("/etc/passwd", 36));
  EXPECT_HAS(gltf_error(abs, project.path()),
             quoted(abs) + ": buffer 0 URI \"/etc/passwd\": absolute paths are not read");
  const fs::path missing = project.write("missing.gltf", triangle_gltf("gone.bin", 36));
  EXPECT_HAS(gltf_error(missing, project.path()),
             quoted(missing) + ": buffer 0 URI \"gone.bin\": file " +
                 quoted(project.path() / "gone.bin") + " does not exist");
  project.write("long.bin", triangle_bin() + "tail");
  const fs::path lie = project.write("lie.gltf", triangle_gltf("long.bin", 36));
  EXPECT_HAS(gltf_error(lie, project.path()),
             quoted(lie) + ": buffer 0 URI \"long.bin\": the file is 40 bytes, byteLength says 36");
  const fs::path image = project.write("img.gltf", triangle_gltf("", 36, "http://x/y.png"));
  EXPECT_HAS(gltf_error(image, project.path()),
             quoted(image) + ": image 0 URI \"http://x/y.png\": URIs are not read");
}

TEST(GltfImportHostile, ImagesInsideTheRootAreNotRead) {
  kiln::test::TempDir project;
  project.write("tri.bin", triangle_bin());
  // A folder and a missing file: reading either would fail.
  fs::create_directories(project.path() / "folder.png");
  for (const char* image : {"folder.png", "missing.png"}) {
    const fs::path gltf = project.write("model.gltf", triangle_gltf("tri.bin", 36, image));
    EXPECT_EQ(kiln::read_gltf(gltf, kiln::ReadScope(project.path()), kMaxBytes, kMaxTriangles)
                  .primitives.size(),
              1u)
        << image;
  }
}

TEST(GltfImportHostile, SizesAreCapped) {
  kiln::test::TempDir project;
  project.write("tri.bin", triangle_bin());
  const fs::path gltf = project.write("model.gltf", triangle_gltf("tri.bin", 36));
  const std::string size = std::to_string(fs::file_size(gltf));
  EXPECT_EQ(gltf_error(gltf, project.path(), 100),
            quoted(gltf) + ": the file is " + size + " bytes, more than the limit of 100");
  // A buffer over the cap, and buffers over it together though each fits.
  project.write("big.bin", std::string(5000, '\0'));
  const fs::path big = project.write("big.gltf", triangle_gltf("big.bin", 5000));
  EXPECT_EQ(
      gltf_error(big, project.path(), 4096),
      quoted(big) + ": buffer 0: byteLength 5000 takes the buffers past the limit of 4096 bytes");
  // Buffers naming the same file over and over.
  project.write("k.bin", std::string(1000, '\0'));
  std::string many = triangle_gltf("k.bin", 1000);
  std::string more;
  for (int i = 0; i < 19; ++i) more += R"(,{"byteLength":1000,"uri":"k.bin"})";
  many.insert(many.find("}]", many.find("\"buffers\"")) + 1, more);
  const fs::path repeat = project.write("repeat.gltf", many);
  EXPECT_EQ(gltf_error(repeat, project.path(), 8000),
            quoted(repeat) +
                ": buffer 8: byteLength 1000 takes the buffers past the limit of 8000 bytes");
  EXPECT_EQ(kiln::read_gltf(repeat, kiln::ReadScope(project.path()), 20000, kMaxTriangles)
                .primitives.size(),
            1u);
}

TEST(GltfImportHostile, LyingSizesNameTheBufferOrAccessor) {
  EXPECT_HAS(hostile_error("accessor_overrun.gltf"),
             quoted(kHostile / "accessor_overrun.gltf") +
                 ": mesh 0 (\"Tri\") primitive 0: POSITION accessor 0: 1000 elements run past the "
                 "end of buffer view 0 (36 bytes)");
  EXPECT_HAS(hostile_error("view_overrun.gltf"),
             quoted(kHostile / "view_overrun.gltf") +
                 ": mesh 0 (\"Tri\") primitive 0: POSITION accessor 0: buffer view 0 runs past "
                 "the end of buffer 0 (44 bytes)");
  EXPECT_EQ(hostile_error("bytelength_lie.gltf"),
            quoted(kHostile / "bytelength_lie.gltf") +
                ": buffer 0: byteLength 4096, but its data URI holds 44 bytes");
  EXPECT_HAS(hostile_error("huge_count.gltf"),
             quoted(kHostile / "huge_count.gltf") +
                 ": mesh 0 (\"Tri\") primitive 0: POSITION accessor 0: 9007199254740992 elements "
                 "run past the end of buffer view 0");
  const std::string negative = hostile_error("negative_count.gltf");
  EXPECT_HAS(negative, quoted(kHostile / "negative_count.gltf") + ": not a readable glTF file");
  EXPECT_HAS(negative, "count");
  EXPECT_HAS(hostile_error("index_overrun.gltf"),
             quoted(kHostile / "index_overrun.gltf") +
                 ": mesh 0 (\"Tri\") primitive 0: indices accessor 1: index 3 at 2 is out of "
                 "range for 3 vertices");
}

TEST(GltfImportHostile, GlbChunkLengthsMustMatchTheFile) {
  EXPECT_HAS(hostile_error("bin_chunk_overrun.glb"),
             quoted(kHostile / "bin_chunk_overrun.glb") +
                 ": not a readable glTF file: GLB BIN chunk length 52 runs past the end of the");
  EXPECT_HAS(hostile_error("json_chunk_overrun.glb"),
             quoted(kHostile / "json_chunk_overrun.glb") +
                 ": not a readable glTF file: GLB JSON chunk length ");
  EXPECT_EQ(hostile_error("glb_bytelength_lie.glb"),
            quoted(kHostile / "glb_bytelength_lie.glb") +
                ": buffer 0: byteLength 4096 is more than the 44 bytes of the GLB BIN chunk");
  // A header that claims less than the file.
  kiln::test::TempDir project;
  std::ifstream in(kHostile / "bin_chunk_overrun.glb", std::ios::binary);
  std::string glb((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  glb.append(4, '\0');
  const fs::path longer = project.write("longer.glb", glb);
  EXPECT_HAS(gltf_error(longer, project.path()),
             ": not a readable glTF file: GLB header says the file is 512 bytes, it is 516");
}

TEST(GltfImportHostile, SharedMeshesCountTowardsTheTriangleCap) {
  kiln::test::TempDir project;
  project.write("tri.bin", triangle_bin());
  std::string doc = triangle_gltf("tri.bin", 36);
  std::string nodes = "\"nodes\":[";
  std::string roots = "\"scenes\":[{\"nodes\":[";
  for (int i = 0; i < 10; ++i) {
    nodes += std::string(i ? "," : "") + "{\"mesh\":0}";
    roots += std::string(i ? "," : "") + std::to_string(i);
  }
  doc.replace(doc.find("\"scenes\":[{\"nodes\":[0]}]"), 24, roots + "]}]");
  doc.replace(doc.find("\"nodes\":[{\"mesh\":0}]"), 20, nodes + "]");
  const fs::path gltf = project.write("many.gltf", doc);
  EXPECT_EQ(kiln::read_gltf(gltf, kiln::ReadScope(project.path()), kMaxBytes, 10).primitives.size(),
            10u);
  EXPECT_HAS(
      gltf_error(gltf, project.path(), kMaxBytes, 9),
      quoted(gltf) + ": mesh 0 primitive 0: the scene has more than 27 vertices (the limit)");
}

TEST(GltfImportHostile, DeeplyNestedJsonIsRefusedBeforeParsing) {
  kiln::test::TempDir project;
  const fs::path gltf =
      project.write("deep.gltf", R"({"asset":{"version":"2.0"},"extras":)" +
                                     std::string(100000, '[') + std::string(100000, ']') + "}");
  EXPECT_EQ(gltf_error(gltf, project.path()), quoted(gltf) + ": JSON nested deeper than 64 levels");
}

TEST(GltfImportHostile, FromMemory) {
  kiln::test::TempDir project;
  const kiln::ReadScope scope(project.path());
  EXPECT_THROW(kiln::read_gltf_bytes(triangle_gltf("file:///etc/passwd", 36), "m.gltf",
                                     project.path(), scope, kMaxBytes, kMaxTriangles),
               std::runtime_error);
  project.write("tri.bin", triangle_bin());
  EXPECT_EQ(kiln::read_gltf_bytes(triangle_gltf("tri.bin", 36), "m.gltf", project.path(), scope,
                                  kMaxBytes, kMaxTriangles)
                .primitives.size(),
            1u);
}

}  // namespace
