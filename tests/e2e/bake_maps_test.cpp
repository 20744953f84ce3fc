// End-to-end: the map-baking sample (assets/bakes) and texture.bake's
// warnings, through the kiln binary.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "baker/texture/import.h"
#include "support/run_kiln.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using kiln::test::kiln;
using kiln::test::kSamples;
using kiln::test::RunResult;
using kiln::test::slurp;
using nlohmann::json;

const fs::path kBakes = fs::path(KILN_SOURCE_DIR) / "assets/bakes/bakes.kiln.json";

// Fraction of texels whose decoded vector is more than `degrees` off +Z.
double bent_fraction(const kiln::Texture& t, double degrees) {
  size_t bent = 0;
  for (int y = 0; y < t.height; ++y)
    for (int x = 0; x < t.width; ++x) {
      const uint16_t* p = t.pixel(x, y);
      const double z = kiln::from_unorm16(p[2]) * 2.0 - 1.0;
      const double x2 = kiln::from_unorm16(p[0]) * 2.0 - 1.0;
      const double y2 = kiln::from_unorm16(p[1]) * 2.0 - 1.0;
      const double len = std::sqrt(x2 * x2 + y2 * y2 + z * z);
      if (std::acos(std::clamp(z / len, -1.0, 1.0)) * 180.0 / 3.14159265358979 > degrees) ++bent;
    }
  return double(bent) / double(size_t(t.width) * size_t(t.height));
}

double mean_grey(const kiln::Texture& t) {
  double sum = 0.0;
  for (int y = 0; y < t.height; ++y)
    for (int x = 0; x < t.width; ++x) sum += kiln::from_unorm16(t.pixel(x, y)[0]);
  return sum / double(size_t(t.width) * size_t(t.height));
}

TEST(BakeMaps, TheSampleBakesEveryMapWithoutUnreachedTexels) {
  kiln::test::TempDir out;
  RunResult r = kiln({"bake", kBakes.string(), "--root", kSamples, "-o", out.path().string(),
                      "--report", (out.path() / "report.json").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  // Every ray found the high mesh: no warning.
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  const json report = json::parse(slurp(out.path() / "report.json"));
  size_t bakes = 0;
  for (const json& op : report["ops"]) bakes += op["op"] == "texture.bake";
  EXPECT_EQ(bakes, 5u);

  const kiln::Texture normal = kiln::import_image(out.path() / "map_normal.png");
  EXPECT_EQ(normal.width, 512);
  // The relief tilts most of the surface by more than 3 degrees...
  EXPECT_GT(bent_fraction(normal, 3.0), 0.4);
  // ...and almost nowhere past 75: the normals point outwards.
  EXPECT_LT(bent_fraction(normal, 75.0), 0.01);
  const kiln::Texture ao = kiln::import_image(out.path() / "map_ao.png");
  const double ao_mean = mean_grey(ao);
  EXPECT_GT(ao_mean, 0.5);
  EXPECT_LT(ao_mean, 0.98);  // the hollows between the bumps are darker
  const kiln::Texture height = kiln::import_image(out.path() / "map_height.png");
  const double h = mean_grey(height);
  EXPECT_GT(h, 0.3);
  EXPECT_LT(h, 0.7);
  for (const char* name : {"map_thickness.png", "map_bent_normal.png", "baked_low.glb",
                           "source_high.glb", "bakes.kpack"})
    EXPECT_TRUE(fs::exists(out.path() / name)) << name;
}

TEST(BakeMaps, TheSampleBakesToTheSameBytesOnOneThreadAndOnMany) {
  kiln::test::TempDir one, many;
  ASSERT_EQ(
      kiln({"bake", kBakes.string(), "--root", kSamples, "-o", one.path().string(), "-j", "1"})
          .code,
      0);
  ASSERT_EQ(
      kiln({"bake", kBakes.string(), "--root", kSamples, "-o", many.path().string(), "-j", "4"})
          .code,
      0);
  for (const char* name : {"bakes.kpack", "map_normal.png", "map_ao.png", "map_thickness.png",
                           "map_bent_normal.png", "baked_low.glb"})
    EXPECT_EQ(slurp(one.path() / name), slurp(many.path() / name)) << name;
}

TEST(BakeMaps, UnreachedTexelsAreAWarningOnTheOp) {
  kiln::test::TempDir dir;
  const fs::path project = dir.path() / "far.kiln.json";
  std::ofstream(project) << R"({
  "kiln": 1, "name": "far",
  "ops": [
    {"id": "low", "op": "mesh.grid", "params": {"size": [2, 2]}},
    {"id": "lifted", "op": "mesh.transform", "in": ["low"], "params": {"translate": [0, 1, 0]}},
    {"id": "nmap", "op": "texture.bake", "in": {"low": "low", "high": "lifted"},
     "params": {"width": 16, "height": 16, "frontal_distance": 0.1, "samples": 1}}
  ],
  "exports": [{"name": "nmap", "texture": "nmap"}]
})";
  RunResult r = kiln({"bake", project.string(), "-o", (dir.path() / "out").string(), "--report",
                      (dir.path() / "report.json").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("far.kiln.json:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("'nmap'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("256 of 256 covered texels"), std::string::npos) << r.err;
  const json report = json::parse(slurp(dir.path() / "report.json"));
  bool logged = false;
  for (const json& op : report["ops"])
    if (op["id"] == "nmap")
      for (const json& line : op.value("log", json::array()))
        logged |= line["message"].get<std::string>().find("reached by no ray") != std::string::npos;
  EXPECT_TRUE(logged) << report.dump(2);
}

// Writes a project of a cube baked onto itself with the given op params and
// cage, bakes it and returns the run.
RunResult bake_cube(const kiln::test::TempDir& dir, const std::string& params,
                    const std::string& cage) {
  const fs::path project = dir.path() / "cube.kiln.json";
  std::ofstream(project) << R"({
  "kiln": 1, "name": "cube",
  "ops": [
    {"id": "box", "op": "mesh.cube"},
    {"id": "grid", "op": "mesh.grid"},
    {"id": "nmap", "op": "texture.bake", "in": {"low": "box", "high": "box")"
                         << (cage.empty() ? "" : ", \"cage\": \"" + cage + "\"") << R"(},
     "params": )" << params
                         << R"(}
  ],
  "exports": [{"name": "nmap", "texture": "nmap"}]
})";
  return kiln({"bake", project.string(), "-o", (dir.path() / "out").string()});
}

TEST(BakeMaps, BadParametersAndCagesAreErrorsOnTheOp) {
  kiln::test::TempDir dir;
  RunResult r = bake_cube(dir, R"({"width": 8, "height": 8, "samples": 100})", "");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("/ops/2/params/samples"), std::string::npos) << r.err;
  r = bake_cube(dir, R"({"width": 8, "height": 8, "map": "curvature"})", "");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("/ops/2/params/map"), std::string::npos) << r.err;
  r = bake_cube(dir, R"({"width": 8, "height": 8})", "grid");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("'nmap'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("the cage must have the low mesh's vertices and faces"), std::string::npos)
      << r.err;
  r = bake_cube(dir, R"({"width": 8, "height": 8, "frontal_distance": 0, "rear_distance": 0})", "");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("/ops/2/params/frontal_distance"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir.path() / "out" / "nmap.png"));
  r = bake_cube(dir, R"({"width": 8, "height": 8})", "box");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir.path() / "out" / "nmap.png"));
}

}  // namespace
