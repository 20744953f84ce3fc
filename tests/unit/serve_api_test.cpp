// `kiln serve`'s HTTP API over real loopback connections: a BakeService
// behind an httplib server in this process, driven by an httplib client.
#include <sys/resource.h>

#include <atomic>
#include <filesystem>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "baker/bake/bake.h"
#include "baker/serve/bake_service.h"
#include "baker/serve/http_api.h"
#include "baker/serve/job_store.h"
#include "support/run_kiln.h"
#include "support/serve_fixtures.h"
#include "support/tar_writer.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using kiln::test::body_json;
using kiln::test::slow_project;
using kiln::test::slurp;
using kiln::test::TarWriter;
using kiln::test::TempDir;
using kiln::test::tiny_project;
using kiln::test::wait_for;
using nlohmann::json;

// A service and its HTTP server on a free loopback port.
class TestServer {
 public:
  explicit TestServer(const fs::path& data, kiln::ServiceOptions so = {},
                      kiln::ApiOptions api = {}) {
    so.data = data;
    if (so.bake_threads == 0) so.bake_threads = 1;
    api.max_body = so.upload.max_bytes;
    service = std::make_unique<kiln::BakeService>(so);
    kiln::add_api_routes(svr, *service, api);
    port = svr.bind_to_any_port("127.0.0.1");
    listener = std::thread([this] { svr.listen_after_bind(); });
    while (!svr.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ~TestServer() { stop(); }
  void stop() {
    if (!service) return;
    svr.stop();
    listener.join();
    service.reset();
  }
  httplib::Client client(const std::string& token = {}) const {
    return kiln::test::client(port, token);
  }

  std::unique_ptr<kiln::BakeService> service;
  httplib::Server svr;
  std::thread listener;
  int port = 0;
};

httplib::Result post_json(httplib::Client& c, const std::string& project,
                          const std::string& query = "") {
  return c.Post(("/v1/bakes" + query).c_str(), project, "application/json");
}

httplib::Result post_tar(httplib::Client& c, const std::string& tar,
                         const std::string& query = "") {
  return c.Post(("/v1/bakes" + query).c_str(), tar, "application/x-tar");
}

std::string error_of(const httplib::Result& r) {
  return body_json(r).value("error", "");
}

std::set<std::string> file_names(const json& bake) {
  std::set<std::string> names;
  for (const json& f : bake.value("files", json::array())) names.insert(f.value("name", ""));
  return names;
}

TEST(ServeApi, JsonProjectBakesToTheBytesKilnBakeWrites) {
  TempDir dir;
  TestServer server(dir.path() / "data");
  httplib::Client c = server.client();
  const std::string project = tiny_project(7);
  auto r = post_json(c, project);
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 201) << r->body;
  const std::string id = body_json(r).value("id", "");
  EXPECT_EQ(r->get_header_value("Location"), "/v1/bakes/" + id);
  json done = wait_for(c, id);
  ASSERT_EQ(done.value("state", ""), "done") << done.dump(2);
  EXPECT_EQ(done["progress"]["done"], done["progress"]["total"]);
  EXPECT_EQ(file_names(done), (std::set<std::string>{"noise.png", "tiny.kpack"}));
  EXPECT_TRUE(done["report"]["projects"][0]["ok"].get<bool>());

  // The same project baked directly: every served file is byte-identical.
  fs::create_directories(dir.path() / "direct");
  std::ofstream(dir.path() / "direct" / "p.kiln.json") << project;
  kiln::BakeOptions o;
  o.out_dir = dir.path() / "direct" / "out";
  kiln::Diagnostics d;
  ASSERT_TRUE(kiln::bake_project(dir.path() / "direct" / "p.kiln.json", o, d).ok);
  for (const std::string& name : file_names(done)) {
    auto f = c.Get(("/v1/bakes/" + id + "/files/" + name).c_str());
    ASSERT_TRUE(f);
    EXPECT_EQ(f->status, 200);
    EXPECT_EQ(f->body, slurp(o.out_dir / name)) << name;
  }
  auto png = c.Get(("/v1/bakes/" + id + "/files/noise.png").c_str());
  EXPECT_EQ(png->get_header_value("Content-Type"), "image/png");
  // The report and record speak of the upload's paths, not the server's.
  EXPECT_EQ(done.dump().find((dir.path() / "data").string()), std::string::npos) << done.dump(2);
}

TEST(ServeApi, TarOfAFolderBakesWithItsIncludesAndImports) {
  TempDir dir;
  TestServer server(dir.path() / "data");
  httplib::Client c = server.client();
  const std::string lib = R"({"kiln": 1, "name": "lib", "ops": [
    {"id": "box", "op": "mesh.import", "params": {"file": "Box.glb"}}]})";
  const std::string main = R"({"kiln": 1, "name": "scene", "include": ["lib/parts.kiln.json"],
    "ops": [{"id": "n", "op": "texture.perlin", "params": {"width": 8, "height": 8}}],
    "exports": [{"name": "box", "mesh": "box"}, {"name": "n", "texture": "n"}]})";
  const std::string tar =
      TarWriter()
          .file("scene.kiln.json", main)
          .folder("lib")
          .file("lib/parts.kiln.json", lib)
          .file("lib/Box.glb", slurp(fs::path(KILN_TEST_DATA) / "meshes/Box.glb"))
          .bytes();
  auto r = post_tar(c, tar, "?jobs=2");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 201) << r->body;
  json done = wait_for(c, body_json(r).value("id", ""));
  ASSERT_EQ(done.value("state", ""), "done") << done.dump(2);
  EXPECT_EQ(done.value("project", ""), "scene.kiln.json");
  EXPECT_EQ(file_names(done),
            (std::set<std::string>{"box.glb", "n.png", "scene.kpack", "scene.scene.glb"}));
}

TEST(ServeApi, SeveralProjectFilesNeedTheProjectParameter) {
  TempDir dir;
  TestServer server(dir.path() / "data");
  httplib::Client c = server.client();
  const std::string tar = TarWriter()
                              .file("a.kiln.json", tiny_project(1, "a"))
                              .file("b.kiln.json", tiny_project(2, "b"))
                              .bytes();
  auto r = post_tar(c, tar);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_NE(error_of(r).find("'a.kiln.json', 'b.kiln.json'"), std::string::npos) << r->body;
  r = post_tar(c, tar, "?project=b.kiln.json");
  ASSERT_EQ(r->status, 201) << r->body;
  json done = wait_for(c, body_json(r).value("id", ""));
  EXPECT_EQ(file_names(done), (std::set<std::string>{"b.kpack", "noise.png"}));
  r = post_tar(c, tar, "?project=c.kiln.json");
  EXPECT_EQ(r->status, 400);
  EXPECT_NE(error_of(r).find("no such file in the upload"), std::string::npos) << r->body;
  r = post_tar(c, TarWriter().file("readme.txt", "x").bytes());
  EXPECT_EQ(r->status, 400);
  EXPECT_NE(error_of(r).find("no *.kiln.json"), std::string::npos) << r->body;
}

TEST(ServeApi, BadJsonIsRefusedWithItsLineAndColumn) {
  TempDir dir;
  TestServer server(dir.path() / "data");
  httplib::Client c = server.client();
  auto r = post_json(c, "{\"kiln\": 1,\n  \"ops\": [,]}");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 422);
  json j = body_json(r);
  ASSERT_FALSE(j["errors"].empty()) << r->body;
  const std::string text = j["errors"][0].value("text", "");
  EXPECT_EQ(text.rfind("project.kiln.json:2:", 0), 0u) << text;
  // Nothing was recorded or left in the data folder.
  EXPECT_TRUE(body_json(c.Get("/v1/bakes"))["bakes"].empty());
  EXPECT_TRUE(fs::is_empty(dir.path() / "data" / "jobs"));
}

TEST(ServeApi, ProjectErrorsNameTheOpAndTheParameter) {
  TempDir dir;
  TestServer server(dir.path() / "data");
  httplib::Client c = server.client();
  auto r = post_json(c, R"({"kiln": 1, "name": "typo", "ops": [
    {"id": "n", "op": "texture.perlin", "params": {"octavs": 3}}],
    "exports": [{"name": "n", "texture": "n"}]})");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 422);
  json e = body_json(r)["errors"][0];
  EXPECT_EQ(e.value("op", ""), "n");
  EXPECT_EQ(e.value("pointer", ""), "/ops/0/params/octavs");
  EXPECT_EQ(e.value("line", 0), 2);
  EXPECT_NE(e.value("text", "").find("did you mean 'octaves'"), std::string::npos) << e.dump();
}

TEST(ServeApi, AProjectReadsOnlyFilesOfItsUpload) {
  TempDir dir;
  TestServer server(dir.path() / "data");
  httplib::Client c = server.client();
  for (const std::string path : {"/etc/passwd", "../../bakes.db"}) {
    auto r = post_json(c, R"({"kiln": 1, "name": "peek", "ops": [
      {"id": "m", "op": "mesh.import", "params": {"file": ")" +
                              path + R"("}}],
      "exports": [{"name": "m", "mesh": "m"}]})");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 422) << path;
    json e = body_json(r)["errors"][0];
    EXPECT_EQ(e.value("op", ""), "m") << r->body;
    EXPECT_EQ(e.value("pointer", ""), "/ops/0/params/file") << r->body;
  }
}

TEST(ServeApi, OversizeUploadsAre413) {
  TempDir dir;
  kiln::ServiceOptions so;
  so.upload.max_bytes = 4096;
  TestServer server(dir.path() / "data", so);
  httplib::Client c = server.client();
  auto r = post_json(c, std::string(10000, ' ') + tiny_project(1));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 413);
  EXPECT_NE(error_of(r).find("--max-upload"), std::string::npos) << r->body;

  // A small gzip that unpacks to more than the cap.
  const fs::path tar = dir.path() / "big.tar";
  std::ofstream(tar, std::ios::binary) << TarWriter()
                                              .file("p.kiln.json", tiny_project(1))
                                              .file("zeros", std::string(100000, '\0'))
                                              .bytes();
  ASSERT_EQ(std::system(("gzip -9 " + kiln::test::quote(tar.string())).c_str()), 0);
  const std::string gz = slurp(tar.string() + ".gz");
  ASSERT_LT(gz.size(), 4096u);
  r = c.Post("/v1/bakes", gz, "application/gzip");
  EXPECT_EQ(r->status, 413) << r->body;
  EXPECT_NE(error_of(r).find("--max-upload"), std::string::npos) << r->body;
  EXPECT_TRUE(fs::is_empty(dir.path() / "data" / "jobs"));
}

TEST(ServeApi, TarEntriesThatLeaveTheJobFolderAreRefused) {
  TempDir dir;
  TestServer server(dir.path() / "data");
  httplib::Client c = server.client();
  const std::string p = tiny_project(1);
  struct Case {
    std::string tar;
    std::string says;
  };
  const Case cases[] = {
      {TarWriter().file("p.kiln.json", p).file("../../escaped.txt", "x").bytes(), ".."},
      {TarWriter().file("p.kiln.json", p).file("/tmp/absolute.txt", "x").bytes(), "absolute"},
      {TarWriter().file("p.kiln.json", p).symlink("lib", "/etc").bytes(), "link"},
      {TarWriter().file("p.kiln.json", p).hardlink("h", "/etc/passwd").bytes(), "link"},
  };
  for (const Case& k : cases) {
    auto r = post_tar(c, k.tar);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 400) << r->body;
    EXPECT_NE(error_of(r).find(k.says), std::string::npos) << r->body;
  }
  EXPECT_FALSE(fs::exists(dir.path() / "escaped.txt"));
  EXPECT_FALSE(fs::exists(dir.path() / "data" / "escaped.txt"));
  EXPECT_TRUE(fs::is_empty(dir.path() / "data" / "jobs"));
  auto r = post_tar(c, "this is not a tar archive, not even close to one");
  EXPECT_EQ(r->status, 400) << r->body;
}

TEST(ServeApi, UnknownBakesAre404) {
  TempDir dir;
  TestServer server(dir.path() / "data");
  httplib::Client c = server.client();
  auto expect_404 = [](const httplib::Result& r) {
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 404);
    EXPECT_FALSE(error_of(r).empty()) << r->body;
  };
  expect_404(c.Get("/v1/bakes/nosuch"));
  expect_404(c.Delete("/v1/bakes/nosuch"));
  expect_404(c.Get("/v1/bakes/nosuch/files/x.kpack"));
  expect_404(c.Get("/v1/nothing"));
}

TEST(ServeApi, RequestsWithoutTheTokenAre401) {
  TempDir dir;
  kiln::ApiOptions api;
  api.token = "s3cret-token";
  TestServer server(dir.path() / "data", {}, api);
  httplib::Client none = server.client();
  auto r = none.Get("/v1/bakes");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 401);
  EXPECT_NE(r->get_header_value("WWW-Authenticate").find("Bearer"), std::string::npos);
  EXPECT_NE(error_of(r).find("Authorization: Bearer"), std::string::npos) << r->body;
  EXPECT_EQ(post_json(none, tiny_project(1))->status, 401);
  EXPECT_EQ(none.Get("/metrics")->status, 401);
  EXPECT_EQ(none.Get("/v1/health")->status, 200);
  httplib::Client wrong = server.client("s3cret-tokem");
  EXPECT_EQ(wrong.Get("/v1/bakes")->status, 401);
  httplib::Client right = server.client("s3cret-token");
  EXPECT_EQ(right.Get("/v1/bakes")->status, 200);
  EXPECT_EQ(post_json(right, tiny_project(1))->status, 201);
}

TEST(ServeApi, MalformedRequestsAre400Or415) {
  TempDir dir;
  TestServer server(dir.path() / "data");
  httplib::Client c = server.client();
  auto r = c.Post("/v1/bakes", tiny_project(1), "text/plain");
  EXPECT_EQ(r->status, 415);
  EXPECT_NE(error_of(r).find("application/x-tar"), std::string::npos) << r->body;
  r = post_json(c, tiny_project(1), "?jbos=2");
  EXPECT_EQ(r->status, 400);
  EXPECT_NE(error_of(r).find("unknown parameter 'jbos'"), std::string::npos) << r->body;
  EXPECT_EQ(post_json(c, tiny_project(1), "?jobs=0")->status, 400);
  EXPECT_EQ(post_json(c, tiny_project(1), "?gltf=maybe")->status, 400);
  r = post_json(c, tiny_project(1), "?pack_level=huge");
  EXPECT_EQ(r->status, 400);
  EXPECT_NE(error_of(r).find("pack_level=huge: expected fast, default or max"), std::string::npos)
      << r->body;
  EXPECT_EQ(post_json(c, tiny_project(1), "?project=p.kiln.json")->status, 400);
  EXPECT_EQ(post_tar(c, TarWriter().file("p.kiln.json", "{}").bytes(), "?project=../p")->status,
            400);
  EXPECT_EQ(c.Get("/v1/bakes?limit=0")->status, 400);
}

TEST(ServeApi, AFullQueueAnswers429WithRetryAfter) {
  TempDir dir;
  kiln::ServiceOptions so;
  so.max_queued = 2;
  TestServer server(dir.path() / "data", so);
  httplib::Client c = server.client();
  const std::string slow = body_json(post_json(c, slow_project())).value("id", "");
  ASSERT_EQ(wait_for(c, slow, "running").value("state", ""), "running");
  EXPECT_EQ(post_json(c, tiny_project(1))->status, 201);
  EXPECT_EQ(post_json(c, tiny_project(2))->status, 201);
  auto r = post_json(c, tiny_project(3));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 429);
  ASSERT_TRUE(r->has_header("Retry-After"));
  EXPECT_GE(std::stoi(r->get_header_value("Retry-After")), 1);
  EXPECT_NE(error_of(r).find("queue is full"), std::string::npos) << r->body;
  // A submission equal to a queued bake joins it even now.
  r = post_json(c, tiny_project(2));
  EXPECT_EQ(r->status, 200);
  EXPECT_TRUE(body_json(r).value("coalesced", false));
  EXPECT_EQ(c.Delete(("/v1/bakes/" + slow).c_str())->status, 202);
}

TEST(ServeApi, CancelStopsQueuedAndRunningBakes) {
  TempDir dir;
  TestServer server(dir.path() / "data");
  httplib::Client c = server.client();
  const std::string slow = body_json(post_json(c, slow_project())).value("id", "");
  const std::string queued = body_json(post_json(c, tiny_project(1))).value("id", "");
  json running = wait_for(c, slow, "running");
  ASSERT_EQ(running.value("state", ""), "running");
  EXPECT_EQ(running["progress"].value("phase", ""), "ops") << running.dump(2);
  EXPECT_EQ(body_json(c.Get(("/v1/bakes/" + queued).c_str())).value("queue_position", 0), 1);
  EXPECT_EQ(c.Get(("/v1/bakes/" + slow + "/files/slow.kpack").c_str())->status, 409);

  auto r = c.Delete(("/v1/bakes/" + queued).c_str());
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(body_json(r).value("state", ""), "cancelled");
  r = c.Delete(("/v1/bakes/" + slow).c_str());
  EXPECT_EQ(r->status, 202);
  EXPECT_TRUE(body_json(r).value("cancelling", false));
  json j = wait_for(c, slow);
  EXPECT_EQ(j.value("state", ""), "cancelled") << j.dump(2);
  EXPECT_LT(j["progress"]["done"].get<int>(), j["progress"]["total"].get<int>());
  EXPECT_EQ(c.Delete(("/v1/bakes/" + slow).c_str())->status, 409);
  auto f = c.Get(("/v1/bakes/" + slow + "/files/slow.kpack").c_str());
  EXPECT_EQ(f->status, 409);
  EXPECT_NE(error_of(f).find("cancelled"), std::string::npos) << f->body;
  EXPECT_FALSE(fs::exists(dir.path() / "data" / "jobs" / slow / "out"));
  EXPECT_FALSE(fs::exists(dir.path() / "data" / "jobs" / slow / "out.tmp"));
}

TEST(ServeApi, EqualBakesAreCoalescedIntoOne) {
  TempDir dir;
  TestServer server(dir.path() / "data");
  httplib::Client c = server.client();
  auto first = post_json(c, tiny_project(5));
  ASSERT_EQ(first->status, 201);
  const std::string id = body_json(first).value("id", "");
  auto again = post_json(c, tiny_project(5), "?jobs=1");  // threads change no output
  EXPECT_EQ(again->status, 200);
  EXPECT_EQ(body_json(again).value("id", ""), id);
  EXPECT_TRUE(body_json(again).value("coalesced", false));
  ASSERT_EQ(wait_for(c, id).value("state", ""), "done");
  EXPECT_EQ(body_json(post_json(c, tiny_project(5))).value("id", ""), id);
  auto other = post_json(c, tiny_project(5), "?gltf=true");
  EXPECT_EQ(other->status, 201);
  EXPECT_NE(body_json(other).value("id", ""), id);
  // Another pack level writes another pack: not the same bake.
  auto max = post_json(c, tiny_project(5), "?pack_level=max");
  EXPECT_EQ(max->status, 201);
  const std::string max_id = body_json(max).value("id", "");
  EXPECT_NE(max_id, id);
  const json record = wait_for(c, max_id);
  EXPECT_EQ(record.value("state", ""), "done");
  EXPECT_EQ(record["options"]["pack_level"], "max");
  EXPECT_EQ(body_json(c.Get("/v1/bakes"))["bakes"].size(), 3u);
}

TEST(ServeApi, ListPagesNewestFirst) {
  TempDir dir;
  TestServer server(dir.path() / "data");
  httplib::Client c = server.client();
  std::vector<std::string> ids;
  for (int i = 0; i < 3; ++i)
    ids.push_back(body_json(post_json(c, tiny_project(i))).value("id", ""));
  json page = body_json(c.Get("/v1/bakes?limit=2"));
  ASSERT_EQ(page["bakes"].size(), 2u);
  EXPECT_EQ(page["bakes"][0].value("id", ""), ids[2]);
  EXPECT_EQ(page["bakes"][1].value("id", ""), ids[1]);
  json rest = body_json(c.Get(("/v1/bakes?limit=2&before=" + page["next_before"].dump()).c_str()));
  ASSERT_EQ(rest["bakes"].size(), 1u);
  EXPECT_EQ(rest["bakes"][0].value("id", ""), ids[0]);
  EXPECT_FALSE(rest.contains("next_before"));
}

TEST(ServeApi, MetricsCountBakesStatesAndCacheHits) {
  TempDir dir;
  kiln::ServiceOptions so;
  so.cache.enabled = true;
  so.cache.dir = dir.path() / "cache";
  TestServer server(dir.path() / "data", so);
  httplib::Client c = server.client();
  // Two projects of one op with equal parameters: the second loads it.
  for (const char* name : {"a", "b"}) {
    auto r = post_json(c, tiny_project(3, name));
    ASSERT_EQ(wait_for(c, body_json(r).value("id", "")).value("state", ""), "done");
  }
  post_json(c, tiny_project(3, "a"));  // coalesced
  const std::string m = c.Get("/metrics")->body;
  for (const char* line :
       {"kiln_serve_queue_length 0\n", "kiln_serve_bakes{state=\"done\"} 2\n",
        "kiln_serve_bakes{state=\"failed\"} 0\n", "kiln_serve_ops_total{result=\"cached\"} 1\n",
        "kiln_serve_ops_total{result=\"run\"} 1\n", "kiln_serve_op_cache_hit_ratio 0.5\n",
        "kiln_serve_submissions_total{outcome=\"created\"} 2\n",
        "kiln_serve_submissions_total{outcome=\"coalesced\"} 1\n",
        "kiln_serve_bake_duration_seconds_count 2\n",
        "kiln_serve_bake_duration_seconds_bucket{le=\"+Inf\"} 2\n",
        "# TYPE kiln_serve_bake_duration_seconds histogram\n"})
    EXPECT_NE(m.find(line), std::string::npos) << line << "\n" << m;
}

TEST(ServeApi, OpenApiDocumentDescribesEveryRoute) {
  TempDir dir;
  TestServer server(dir.path() / "data");
  httplib::Client c = server.client();
  auto r = c.Get("/v1/openapi.json");
  ASSERT_EQ(r->status, 200);
  json doc = json::parse(r->body);
  EXPECT_EQ(doc.value("openapi", "").rfind("3.", 0), 0u);
  const std::pair<const char*, const char*> routes[] = {{"/v1/bakes", "post"},
                                                        {"/v1/bakes", "get"},
                                                        {"/v1/bakes/{id}", "get"},
                                                        {"/v1/bakes/{id}", "delete"},
                                                        {"/v1/bakes/{id}/files/{name}", "get"},
                                                        {"/v1/health", "get"},
                                                        {"/metrics", "get"},
                                                        {"/v1/openapi.json", "get"}};
  size_t described = 0;
  for (const auto& [path, ops] : doc["paths"].items())
    for (const auto& [method, op] : ops.items()) described += method != "parameters";
  EXPECT_EQ(described, std::size(routes));
  for (const auto& [path, method] : routes) {
    ASSERT_TRUE(doc["paths"].contains(path)) << path;
    EXPECT_TRUE(doc["paths"][path].contains(method)) << path << " " << method;
  }
  // Every $ref names a schema the document has.
  const std::string text = r->body;
  for (size_t at = text.find("#/components/schemas/"); at != std::string::npos;
       at = text.find("#/components/schemas/", at + 1)) {
    const size_t start = at + std::strlen("#/components/schemas/");
    const std::string name = text.substr(start, text.find('"', start) - start);
    EXPECT_TRUE(doc["components"]["schemas"].contains(name)) << name;
  }
}

TEST(ServeApi, AStoppedServerQueuesItsRunningBakeForTheNext) {
  TempDir dir;
  std::string slow, queued;
  {
    TestServer server(dir.path() / "data");
    httplib::Client c = server.client();
    slow = body_json(post_json(c, slow_project("slow", 1))).value("id", "");
    queued = body_json(post_json(c, tiny_project(1))).value("id", "");
    ASSERT_EQ(wait_for(c, slow, "running").value("state", ""), "running");
    server.service->shutdown(0);
    EXPECT_EQ(c.Get("/v1/health")->status, 503);
    EXPECT_EQ(post_json(c, tiny_project(2))->status, 503);
  }
  {
    kiln::JobStore store(dir.path() / "data" / "bakes.db");
    EXPECT_EQ(store.get(slow)->state, kiln::JobState::queued);
    EXPECT_NE(store.get(slow)->message.find("shutdown"), std::string::npos);
    EXPECT_EQ(store.get(queued)->state, kiln::JobState::queued);
    EXPECT_FALSE(fs::exists(dir.path() / "data" / "jobs" / slow / "out.tmp"));
  }
  TestServer again(dir.path() / "data");
  httplib::Client c = again.client();
  EXPECT_EQ(body_json(c.Get("/v1/bakes"))["bakes"].size(), 2u);
  for (const std::string& id : {slow, queued}) {
    json j = wait_for(c, id);
    EXPECT_EQ(j.value("state", ""), "done") << j.dump(2);
  }
}

TEST(ServeApi, ASecondServiceOnOneDataFolderIsRefused) {
  TempDir dir;
  kiln::ServiceOptions so;
  so.data = dir.path() / "data";
  {
    kiln::BakeService first(so);
    try {
      kiln::BakeService second(so);
      ADD_FAILURE() << "two services opened one data folder";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(so.data.string() + ": the data folder is in use"),
                std::string::npos)
          << e.what();
    }
  }
  EXPECT_NO_THROW(kiln::BakeService again(so));
}

// VmHWM of this process: the most memory it has held.
size_t peak_rss_kib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stoul(line.substr(6));
  return 0;
}

TEST(ServeApi, ManyClientsAtOnceLoseNothingAndDuplicateNothing) {
  TempDir dir;
  kiln::ServiceOptions so;
  so.workers = 2;
  so.max_queued = 4;
  so.cache.enabled = true;
  so.cache.dir = dir.path() / "cache";
  TestServer server(dir.path() / "data", so);
  constexpr int kProjects = 240;
  constexpr int kClients = 8;
  std::mutex m;
  std::map<int, std::set<std::string>> ids;  // by project: every id its submissions got
  std::atomic<int> refused{0}, other{0};
  std::atomic<bool> done{false};
  std::atomic<size_t> most_queued{0};
  std::thread sampler([&] {
    httplib::Client c = server.client();
    while (!done) {
      json h = body_json(c.Get("/v1/health"));
      size_t q = h.value("queued", size_t(0));
      if (q > most_queued) most_queued = q;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  std::vector<std::thread> clients;
  for (int k = 0; k < kClients; ++k)
    clients.emplace_back([&, k] {
      httplib::Client c = server.client();
      // Each client sends its share and then its neighbour's share again.
      for (int pass = 0; pass < 2; ++pass)
        for (int p = (k + pass) % kClients; p < kProjects; p += kClients) {
          while (true) {
            auto r = post_json(c, tiny_project(p, fmt::format("p{}", p)));
            if (r && r->status == 429) {
              ++refused;
              std::this_thread::sleep_for(std::chrono::milliseconds(20));
              continue;
            }
            if (!r || (r->status != 201 && r->status != 200)) {
              ++other;
              break;
            }
            std::lock_guard lock(m);
            ids[p].insert(body_json(r).value("id", ""));
            break;
          }
        }
    });
  for (std::thread& t : clients) t.join();
  httplib::Client c = server.client();
  std::set<std::string> all;
  for (const auto& [p, set] : ids) {
    EXPECT_EQ(set.size(), 1u) << "project " << p << " got " << set.size() << " bakes";
    all.insert(set.begin(), set.end());
  }
  EXPECT_EQ(other, 0);
  EXPECT_EQ(ids.size(), size_t(kProjects));
  EXPECT_EQ(all.size(), size_t(kProjects));
  for (const std::string& id : all) {
    json j = wait_for(c, id);
    ASSERT_EQ(j.value("state", ""), "done") << j.dump(2);
    ASSERT_EQ(file_names(j).size(), 2u) << j.dump(2);
  }
  done = true;
  sampler.join();
  EXPECT_LE(most_queued, so.max_queued);
  EXPECT_GT(refused, 0) << "the load never filled the queue";
  EXPECT_EQ(body_json(c.Get("/v1/bakes?limit=1000"))["bakes"].size(), size_t(kProjects));
  const std::string metrics = c.Get("/metrics")->body;
  EXPECT_NE(metrics.find("kiln_serve_bakes{state=\"done\"} " + std::to_string(kProjects) + "\n"),
            std::string::npos)
      << metrics;
  // Finished bakes live in the database and the data folder, not in memory:
  // a few hundred 16x16 bakes stay far below this bound.
  const size_t peak = peak_rss_kib();
  ASSERT_GT(peak, 0u) << "no VmHWM in /proc/self/status";
  EXPECT_LT(peak, size_t(1536) * 1024);
}

}  // namespace
