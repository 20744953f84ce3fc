// Tangents from the reference MikkTSpace (the npm `mikktspace` package, run
// through node by tests/tools/mikktspace-reference.mjs), fed the way glTF
// producers and viewers feed it: MikkTSpace's v grows upwards and glTF's
// downwards, so v goes in flipped (1 - v), which makes the returned w glTF's
// directly. Tests compare kiln with it, or decode with it as a viewer would.
// Needs the compile definitions KILN_NODE and KILN_MIKKTSPACE_REFERENCE.
#pragma once

#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "baker/mesh/mesh.h"
#include "support/temp_dir.h"

namespace kiln::test {

// One tangent per corner of `m`, whose faces must all be triangles (the
// reference takes an unindexed triangle list, as glTF would carry it). An
// empty result (and a test failure) when node or the package is missing.
inline std::vector<glm::vec4> reference_tangents(const Mesh& m, const std::string& name) {
  TempDir dir;
  nlohmann::json in{{"position", nlohmann::json::array()},
                    {"normal", nlohmann::json::array()},
                    {"uv", nlohmann::json::array()}};
  for (size_t c = 0; c < m.corner_count(); ++c) {
    const glm::vec3 p = m.positions[m.corner_vertex[c]], n = m.corner_normal[c];
    const glm::vec2 t = m.corner_uv0[c];
    for (float x : {p.x, p.y, p.z}) in["position"].push_back(x);
    for (float x : {n.x, n.y, n.z}) in["normal"].push_back(x);
    for (float x : {t.x, 1.0f - t.y}) in["uv"].push_back(x);
  }
  const auto in_path = dir.path() / (name + ".json"), out_path = dir.path() / (name + ".out.json");
  std::ofstream(in_path) << in.dump();
  const std::string cmd = std::string("'") + KILN_NODE + "' '" + KILN_MIKKTSPACE_REFERENCE + "' '" +
                          in_path.string() + "' '" + out_path.string() + "'";
  if (std::system(cmd.c_str()) != 0) {
    ADD_FAILURE() << "reference failed (npm ci --prefix tests/tools installs it): " << cmd;
    return {};
  }
  const nlohmann::json out = nlohmann::json::parse(std::ifstream(out_path));
  std::vector<glm::vec4> t;
  const auto& a = out.at("tangent");
  for (size_t i = 0; i + 3 < a.size(); i += 4)
    t.emplace_back(a[i].get<float>(), a[i + 1].get<float>(), a[i + 2].get<float>(),
                   a[i + 3].get<float>());
  return t;
}

}  // namespace kiln::test
