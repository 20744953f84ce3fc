// `kiln bake` of projects whose imported meshes reach outside the project or
// lie about their sizes: the bake fails (exit 1) with a message naming the
// op, the parameter's place in the project and the offending URI or path,
// and writes nothing.
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/run_kiln.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using kiln::test::kiln;
using kiln::test::RunResult;
using kiln::test::TempDir;

const fs::path kHostile = fs::path(KILN_TEST_DATA) / "hostile";

std::string quoted(const fs::path& p) {
  std::string q = "\"";
  q += p.string();
  q += '"';
  return q;
}

// Bakes a project in `project` whose second op imports `file` (both ops
// exported) and expects it refused with each of `wants` in the message.
void expect_refused(const TempDir& project, const std::string& file,
                    const std::vector<std::string>& wants) {
  SCOPED_TRACE(file);
  const fs::path p = project.write("p.kiln.json", R"({"kiln": 1, "name": "hostile", "ops": [
    {"id": "box", "op": "mesh.cube"},
    {"id": "intruder", "op": "mesh.import", "params": {"file": ")" +
                                                      file + R"("}}],
  "exports": [{"name": "box", "mesh": "box"}, {"name": "intruder", "mesh": "intruder"}]})");
  TempDir out;
  const RunResult r =
      kiln({"bake", p.string(), "--root", project.path().string(), "-o", out.path().string()});
  EXPECT_EQ(r.code, 1) << r.err;
  std::vector<std::string> all = {"intruder", "/ops/1/params/file"};
  all.insert(all.end(), wants.begin(), wants.end());
  for (const std::string& want : all)
    EXPECT_NE(r.err.find(want), std::string::npos) << r.err << "\nwant: " << want;
  EXPECT_TRUE(kiln::test::files_below(out.path()).empty());
}

TEST(HostileImport, EveryHostileFileFailsTheBakeAndWritesNothing) {
  TempDir project;
  for (const auto& e : fs::directory_iterator(kHostile)) {
    const std::string ext = e.path().extension().string();
    if (ext == ".gltf" || ext == ".glb" || ext == ".obj")
      fs::copy_file(e.path(), project.path() / e.path().filename());
  }
  // Each names the URI or path at fault.
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"image_escape.gltf", "image 0 URI \"../../../../etc/passwd\""},
      {"buffer_file_uri.gltf", "buffer 0 URI \"file:///etc/passwd\": URIs are not read"},
      {"buffer_encoded_dotdot.gltf", "buffer 0 URI \"%2e%2E/meshes/Box.gltf\": resolves to"},
      {"accessor_overrun.gltf", "POSITION accessor 0: 1000 elements run past the end"},
      {"view_overrun.gltf", "buffer view 0 runs past the end of buffer 0"},
      {"bytelength_lie.gltf", "buffer 0: byteLength 4096, but its data URI holds 44 bytes"},
      {"huge_count.gltf", "9007199254740992 elements run past the end"},
      {"negative_count.gltf", "not a readable glTF file"},
      {"index_overrun.gltf", "index 3 at 2 is out of range for 3 vertices"},
      {"bin_chunk_overrun.glb", "GLB BIN chunk length 52 runs past the end"},
      {"json_chunk_overrun.glb", "GLB JSON chunk length"},
      {"glb_bytelength_lie.glb", "buffer 0: byteLength 4096 is more than the 44 bytes of the GLB"},
      {"bad_indices.obj", "line 5: vertex index 4 is out of range"},
      {"negative_indices.obj", "line 5: vertex index -4 is out of range"},
      {"mtllib_absolute.obj", "line 1: mtllib \"/etc/passwd\": absolute paths are not read"},
      {"mtllib_dotdot.obj", "line 2: mtllib \"../../x.mtl\": resolves to"},
      {"mtllib_uri.obj", "line 1: mtllib \"file:///etc/passwd\": URIs are not read"},
  };
  size_t fixtures = 0;
  for (const auto& e : fs::directory_iterator(project.path()))
    fixtures += e.path().extension() != ".json";
  EXPECT_EQ(fixtures, cases.size()) << "a fixture in tests/data/hostile has no case here";
  for (const auto& [file, want] : cases)
    expect_refused(project, file, {quoted(project.path() / file), want});
}

TEST(HostileImport, BufferLinkedOutsideTheRootFailsTheBake) {
  TempDir project, elsewhere;
  const fs::path secret = elsewhere.write("secret.bin", std::string(36, '\0'));
  fs::create_symlink(secret, project.path() / "link.bin");
  project.write("linked.gltf", R"({"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],
"nodes":[{"mesh":0}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}],
"bufferViews":[{"buffer":0,"byteLength":36}],"buffers":[{"byteLength":36,"uri":"link.bin"}]})");
  expect_refused(project, "linked.gltf",
                 {"buffer 0 URI \"link.bin\": resolves to " + quoted(fs::canonical(secret)) +
                  ", outside the project root"});
}

}  // namespace
