#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/validate.h"
#include "baker/ops/op_context.h"
#include "formats/gltf/gltf_import.h"
#include "formats/io/read_scope.h"
#include "formats/obj/obj_reader.h"
#include "support/op_harness.h"

namespace {

using kiln::Mesh;

std::string data(const char* name) {
  return std::string(KILN_TEST_DATA) + "/meshes/" + name;
}

const kiln::ReadScope& test_data_scope() {
  static const kiln::ReadScope scope(KILN_TEST_DATA);
  return scope;
}

constexpr uint64_t kMaxBytes = uint64_t(1) << 26;
constexpr uint64_t kMaxTriangles = uint64_t(1) << 20;

// The harness's scope has "/" as its root and no allowed folders, so it
// refuses absolute paths: name the file relative to the working directory,
// which is where the harness's op resolves it from.
std::string harness_path(const char* name) {
  return std::filesystem::relative(data(name)).string();
}

std::shared_ptr<Mesh> import(const char* name, bool weld = true) {
  kiln::test::TestInputs none;
  return std::get<std::shared_ptr<Mesh>>(kiln::test::run_op(
      "mesh.import", {{"file", harness_path(name)}, {"weld", weld}}, none, "imp"));
}

// The OpError that importing `name` gives: it names "file" and contains each
// of `texts`.
void expect_import_error(const char* name, std::initializer_list<const char*> texts) {
  try {
    import(name);
    ADD_FAILURE() << name << " imported without an error";
  } catch (const kiln::OpError& e) {
    EXPECT_EQ(e.param(), "file");
    for (const char* t : texts)
      EXPECT_NE(std::string(e.what()).find(t), std::string::npos) << e.what() << "\nwant: " << t;
  }
}

// parse_obj's error message for `text`.
std::string obj_error(const std::string& text) {
  try {
    kiln::parse_obj(text);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ObjReader, ParsesEveryCornerFormAndNegativeIndices) {
  const kiln::ObjMesh m = kiln::parse_obj(
      "# comment\n"
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
      "vt 0 0\nvt 1 0\nvt 1 1\n"
      "vn 0 0 1\n"
      "o first\n"
      "f 1 2 3\n"
      "usemtl red\r\n"
      "f 1/1 2/2 3/3\n"
      "s 1\n"
      "f 1//1 2//1 3//1 4//1\n"
      "g first\n"
      "f -4/-3/-1 -3/-2/-1 -2/-1/-1  # trailing comment\n");
  ASSERT_EQ(m.face_count(), 4u);
  EXPECT_EQ(m.positions.size(), 4u);
  EXPECT_EQ(m.corner_position, (std::vector<uint32_t>{0, 1, 2, 0, 1, 2, 0, 1, 2, 3, 0, 1, 2}));
  EXPECT_EQ(m.corner_uv[0], kiln::kObjNone);
  EXPECT_EQ(m.corner_uv[4], 1u);
  EXPECT_EQ(m.corner_uv[12], 2u);
  EXPECT_EQ(m.corner_normal[6], 0u);
  EXPECT_EQ(m.corner_normal[3], kiln::kObjNone);
  // Slots in order of first use; "first" comes back as slot 0.
  EXPECT_EQ(m.materials, (std::vector<std::string>{"first", "red"}));
  EXPECT_EQ(m.face_material, (std::vector<uint32_t>{0, 1, 1, 0}));
}

TEST(ObjReader, ErrorsNameTheLine) {
  EXPECT_EQ(obj_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"),
            "line 4: vertex index 4 is out of range (3 defined so far)");
  EXPECT_EQ(obj_error("v 0 0 0\nf 0 1 1\n"), "line 2: vertex index 0 (OBJ indices start at 1)");
  EXPECT_EQ(obj_error("v 0 0 0\nv 0 0 0\nv 0 0 0\nf -4 1 2\n"),
            "line 4: vertex index -4 is out of range (3 defined so far)");
  EXPECT_EQ(obj_error("v 1 2\n"), "line 1: v needs at least 3 numbers, found 2");
  EXPECT_EQ(obj_error("vn 1 2 nan\n"), "line 1: \"nan\" is not a finite number");
  EXPECT_EQ(obj_error("v 1 2 1e99\n"), "line 1: \"1e99\" is not a finite number");
  EXPECT_EQ(obj_error("\n\nvt 1 x\n"), "line 3: \"x\" is not a number");
  EXPECT_EQ(obj_error("v 0 0 0\nv 0 0 0\nv 0 0 0\nvt 0 0\nf 1/1 2 3\n"),
            "line 5: face mixes corner forms (\"2\")");
  EXPECT_EQ(obj_error("v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1/1 2/1 3/2\n"),
            "line 4: texture coordinate index 1 is out of range (0 defined so far)");
  EXPECT_EQ(obj_error("v 0 0 0\nf 1/ 1/ 1/\n"),
            "line 2: corner \"1/\" has an empty texture coordinate index");
  EXPECT_EQ(obj_error("v 0 0 0\nf 1/1/1/1 1 1\n"),
            "line 2: corner \"1/1/1/1\" has more than three parts");
  EXPECT_EQ(obj_error("curv 0 1\n"),
            "line 1: unsupported statement \"curv\" (only v, vt, vn, f, o, g, usemtl, s, mtllib)");
  EXPECT_EQ(obj_error("v 0 0 0\nf 1 99999999999999999999 1\n"),
            "line 2: \"99999999999999999999\" is not a vertex index");
}

TEST(ObjReader, VertexColoursExtension) {
  const kiln::ObjMesh m = kiln::parse_obj("v 0 0 0\nv 1 0 0 1 0 0\nv 0 1 0\nf 1 2 3\n");
  ASSERT_EQ(m.colors.size(), 3u);
  EXPECT_EQ(m.colors[0], glm::vec3(1.0f));
  EXPECT_EQ(m.colors[1], glm::vec3(1, 0, 0));
}

TEST(MeshImport, TorusObjIsClosedGenusOne) {
  auto m = import("torus.obj");
  EXPECT_EQ(m->vertex_count(), 72u);
  EXPECT_EQ(m->face_count(), 72u);
  const kiln::MeshValidation v = kiln::validate_mesh(*m);
  EXPECT_TRUE(v.closed_manifold()) << v.summary();
  EXPECT_EQ(v.euler_characteristic(), 0);
  ASSERT_EQ(m->corner_uv0.size(), m->corner_count());
  ASSERT_EQ(m->corner_normal.size(), m->corner_count());
  // The file's normals agree with the winding on every face.
  for (size_t f = 0; f < m->face_count(); ++f)
    EXPECT_GT(
        glm::dot(kiln::face_area_vector(*m, f), glm::dvec3(m->corner_normal[m->face_begin[f]])),
        0.0)
        << f;
}

TEST(MeshImport, SuzanneObjIsOpenAtTheEyes) {
  auto as_stored = import("suzanne.obj", false);
  EXPECT_EQ(as_stored->vertex_count(), 507u);
  EXPECT_EQ(as_stored->face_count(), 500u);
  // Two pairs of the file's vertices sit at exactly the same position.
  auto m = import("suzanne.obj");
  EXPECT_EQ(m->vertex_count(), 505u);
  EXPECT_EQ(m->face_count(), 500u);
  const kiln::MeshValidation v = kiln::validate_mesh(*m);
  EXPECT_FALSE(v.closed_manifold());
  EXPECT_GT(v.boundary_edges, 0u);
  EXPECT_EQ(v.nonmanifold_edges, 0u) << v.summary();
  size_t quads = 0, tris = 0;
  for (size_t f = 0; f < m->face_count(); ++f) {
    quads += m->face_size(f) == 4;
    tris += m->face_size(f) == 3;
  }
  EXPECT_EQ(quads + tris, 500u);
  EXPECT_GT(quads, 0u);
  EXPECT_GT(tris, 0u);
  // The file's normals agree with its winding: faces are front-facing.
  size_t agree = 0;
  for (size_t f = 0; f < m->face_count(); ++f)
    agree += glm::dot(kiln::face_area_vector(*m, f),
                      glm::dvec3(m->corner_normal[m->face_begin[f]])) > 0.0;
  EXPECT_EQ(agree, m->face_count());
  // OBJ's v runs up; the mesh's runs down like glTF's.
  const kiln::ObjMesh obj = kiln::read_obj(data("suzanne.obj"), test_data_scope(), kMaxBytes);
  EXPECT_FLOAT_EQ(m->corner_uv0[0].y, 1.0f - obj.uvs[obj.corner_uv[0]].y);
}

TEST(MeshImport, BoxGltfWeldsToEightVerticesClosed) {
  for (const char* name : {"Box.gltf", "Box.glb"}) {
    SCOPED_TRACE(name);
    auto split = import(name, false);
    EXPECT_EQ(split->vertex_count(), 24u);
    EXPECT_EQ(split->face_count(), 12u);
    auto m = import(name);
    EXPECT_EQ(m->vertex_count(), 8u);
    EXPECT_EQ(m->face_count(), 12u);
    const kiln::MeshValidation v = kiln::validate_mesh(*m);
    EXPECT_TRUE(v.closed_manifold()) << v.summary();
    EXPECT_EQ(v.euler_characteristic(), 2);
    // The seams stay in the corners: flat normals, one per side.
    ASSERT_EQ(m->corner_normal.size(), m->corner_count());
    for (size_t f = 0; f < m->face_count(); ++f) {
      const glm::dvec3 n = glm::normalize(kiln::face_area_vector(*m, f));
      for (uint32_t c = m->face_begin[f]; c < m->face_begin[f + 1]; ++c)
        EXPECT_NEAR(glm::length(glm::dvec3(m->corner_normal[c]) - n), 0.0, 1e-5);
    }
    // The root node's matrix turns the file's Z-up box to Y-up; it stays a
    // unit cube around the origin.
    for (const glm::vec3& p : m->positions)
      for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(std::abs(p[k]), 0.5f);
  }
}

TEST(MeshImport, NodeTransformsPlaceInstancesAndMirrorsKeepFacesFront) {
  const kiln::ImportedScene scene =
      kiln::read_gltf(data("two_nodes.gltf"), test_data_scope(), kMaxBytes, kMaxTriangles);
  ASSERT_EQ(scene.primitives.size(), 2u);
  EXPECT_EQ(scene.materials, (std::vector<std::string>{"paint"}));
  EXPECT_EQ(scene.primitives[0].positions[1], glm::vec3(3, 0, 0));
  EXPECT_EQ(scene.primitives[1].positions[1], glm::vec3(-1, 0, 0));
  EXPECT_EQ(scene.primitives[1].uv0[2], glm::vec2(0, 1));
  auto m = import("two_nodes.gltf");
  ASSERT_EQ(m->face_count(), 2u);
  for (size_t f = 0; f < 2; ++f) EXPECT_GT(kiln::face_area_vector(*m, f).z, 0.0) << f;
  // The instances share no position, so welding keeps all six vertices.
  EXPECT_EQ(m->vertex_count(), 6u);
  EXPECT_EQ(m->face_material, (std::vector<uint32_t>{0, 0}));
}

TEST(MeshImport, BrokenFilesAreErrorsSayingWhatAndWhere) {
  expect_import_error("missing.obj", {"missing.obj", "does not exist"});
  expect_import_error("missing.glb", {"does not exist"});
  expect_import_error("bad_index.obj", {"bad_index.obj", "line 6", "vertex index 5"});
  expect_import_error("unsupported.obj", {"line 4", "unsupported statement \"l\""});
  expect_import_error("bad_number.obj", {"line 2", "\"zero\" is not a number"});
  expect_import_error("short_face.obj", {"line 4", "at least 3 corners"});
  expect_import_error("truncated.glb", {"truncated.glb", "not a readable glTF file"});
  expect_import_error("not_json.gltf", {"not a readable glTF file"});
  expect_import_error("bad_index.gltf",
                      {"mesh 0 (\"Tri\") primitive 0", "index 7", "out of range for 3 vertices"});
  expect_import_error("lines.gltf", {"primitive 0", "mode 1", "only triangles"});
  expect_import_error("overrun.gltf", {"POSITION", "accessor 0", "run past the end"});
  expect_import_error("sparse.gltf", {"accessor 0", "sparse accessors are not supported"});
  expect_import_error("Box.bin", {"unknown mesh format"});
  // Refused references reach the user as the op's error on "file".
  expect_import_error(
      "../hostile/buffer_file_uri.gltf",
      {"buffer_file_uri.gltf\": buffer 0 URI \"file:///etc/passwd\": URIs are not read"});
  expect_import_error(
      "../hostile/mtllib_uri.obj",
      {"mtllib_uri.obj\": line 1: mtllib \"file:///etc/passwd\": URIs are not read"});
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(MeshImport, TruncatedAndCorruptedFilesThrowInsteadOfCrashing) {
  // Every prefix of a real OBJ either parses or is a line-numbered error.
  const std::string obj = file_bytes(data("torus.obj"));
  for (size_t n = 0; n < obj.size(); n += 13) {
    try {
      kiln::parse_obj(std::string_view(obj).substr(0, n));
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("line ", 0), 0u) << e.what();
    }
  }
  // Prefixes and byte flips of a real GLB are errors or valid scenes.
  const std::string glb = file_bytes(data("Box.glb"));
  const std::filesystem::path tmp =
      std::filesystem::temp_directory_path() / ("kiln_import_test_" + std::to_string(getpid()));
  std::filesystem::create_directories(tmp);
  const std::filesystem::path path = tmp / "cut.glb";
  const kiln::ReadScope scope(tmp);
  auto try_read = [&](const std::string& bytes) {
    std::ofstream(path, std::ios::binary) << bytes;
    try {
      const kiln::ImportedScene s = kiln::read_gltf(path, scope, kMaxBytes, kMaxTriangles);
      for (const kiln::ImportedPrimitive& p : s.primitives)
        for (uint32_t i : p.triangles) EXPECT_LT(i, p.positions.size());
    } catch (const std::runtime_error&) {
    }
  };
  for (size_t n = 0; n < glb.size(); n += 7) try_read(glb.substr(0, n));
  for (size_t i = 0; i < glb.size(); i += 11) {
    std::string flipped = glb;
    flipped[i] = char(flipped[i] ^ 0x5a);
    try_read(flipped);
  }
  std::filesystem::remove_all(tmp);
}

}  // namespace
