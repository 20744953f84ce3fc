// Projects and an HTTP client for the tests of `kiln serve`.
#pragma once

#include <chrono>
#include <string>
#include <thread>

#include <httplib.h>
#include <nlohmann/json.hpp>

namespace kiln::test {

// A project of one small noise texture; each seed is other content.
inline std::string tiny_project(int seed, const std::string& name = "tiny") {
  return R"({"kiln": 1, "name": ")" + name + R"(", "ops": [
    {"id": "noise", "op": "texture.perlin", "params": {"width": 16, "height": 16, "seed": )" +
         std::to_string(seed) + R"(}}
  ], "exports": [{"name": "noise", "texture": "noise"}]})";
}

// A project whose bake takes seconds on one thread (ambient occlusion maps
// baked from a bumpy sphere), for tests that need a bake to be running:
// between its ops a cancel or shutdown takes effect.
inline std::string slow_project(const std::string& name = "slow", int maps = 6) {
  std::string ops = R"(
    {"id": "low", "op": "mesh.sphere", "params": {"segments": 32, "rings": 16}},
    {"id": "smooth", "op": "mesh.subdivide", "in": ["low"], "params": {"levels": 2}},
    {"id": "bumpy", "op": "mesh.noise", "in": ["smooth"], "params": {"amplitude": 0.1, "frequency": 3.0}},
    {"id": "high", "op": "mesh.normals", "in": ["bumpy"], "params": {"angle": 180.0}})";
  std::string exports = R"({"name": "ball", "mesh": "low"})";
  for (int k = 1; k <= maps; ++k) {
    const std::string id = "ao" + std::to_string(k);
    ops +=
        ",\n    {\"id\": \"" + id +
        R"(", "op": "texture.bake", "in": {"low": "low", "high": "high"}, "params": {"map": "ao", "width": 256, "height": 256, "frontal_distance": 0.2, "rear_distance": 0.2, "samples": 4, "rays": 64, "ray_distance": )" +
        std::to_string(0.3 + 0.05 * k) + "}}";
    exports += ",\n    {\"name\": \"" + id + "\", \"texture\": \"" + id + "\"}";
  }
  return R"({"kiln": 1, "name": ")" + name + R"(", "ops": [)" + ops + "\n  ], \"exports\": [" +
         exports + "]}\n";
}

// A client of a server on 127.0.0.1:port, with `token` when not empty.
inline httplib::Client client(int port, const std::string& token = {}) {
  httplib::Client c("127.0.0.1", port);
  c.set_connection_timeout(10);
  c.set_read_timeout(60);
  if (!token.empty()) c.set_bearer_token_auth(token);
  return c;
}

inline nlohmann::json body_json(const httplib::Result& r) {
  return r ? nlohmann::json::parse(r->body, nullptr, false) : nlohmann::json();
}

// GET /v1/bakes/{id} until its state is one of the finished ones (or
// `until`, when given), for at most `seconds`; the last record read.
inline nlohmann::json wait_for(httplib::Client& c, const std::string& id,
                               const std::string& until = {}, double seconds = 120) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  nlohmann::json j;
  while (std::chrono::steady_clock::now() < end) {
    j = body_json(c.Get("/v1/bakes/" + id));
    const std::string s = j.value("state", "");
    if (until.empty() ? (s == "done" || s == "failed" || s == "cancelled") : s == until) return j;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return j;
}

}  // namespace kiln::test
