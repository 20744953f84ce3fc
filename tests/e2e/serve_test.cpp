// End-to-end: the real `kiln serve` process. It refuses to listen beyond
// loopback without a token, exits 0 on SIGTERM with its running bake queued
// for the next start, and after a SIGKILL mid-bake a restart finishes the
// bake with outputs byte-identical to `kiln bake`'s.
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/kiln_process.h"
#include "support/run_kiln.h"
#include "support/serve_fixtures.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using kiln::test::body_json;
using kiln::test::slurp;
using kiln::test::TempDir;
using kiln::test::wait_for;
using nlohmann::json;

// A `kiln serve` on a free port of loopback, with its data in `data`.
class ServeProcess {
 public:
  ServeProcess(const fs::path& logs, const fs::path& data, std::vector<std::string> extra = {}) {
    static int n = 0;
    out_ = logs / ("serve" + std::to_string(n) + ".out");
    err_ = logs / ("serve" + std::to_string(n++) + ".err");
    std::vector<std::string> args{"serve",
                                  "--listen",
                                  "127.0.0.1:0",
                                  "--data",
                                  data.string(),
                                  "--cache-dir",
                                  (logs / "cache").string(),
                                  "--bake-threads",
                                  "1"};
    args.insert(args.end(), extra.begin(), extra.end());
    pid_ = kiln::test::start_kiln(args, err_, out_);
    const std::string says = "listening on http://127.0.0.1:";
    if (!kiln::test::wait_for_text(out_, says, pid_, std::chrono::seconds(60))) return;
    const std::string out = slurp(out_);
    port_ = std::stoi(out.substr(out.find(says) + says.size()));
  }
  ~ServeProcess() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  int port() const { return port_; }
  std::string err() const { return slurp(err_); }
  // Sends `sig` and returns the wait status (empty: still running after a minute).
  std::optional<int> stop(int sig) {
    ::kill(pid_, sig);
    std::optional<int> status = kiln::test::wait_for_exit(pid_, std::chrono::seconds(60));
    exited_ = true;
    return status;
  }

 private:
  fs::path out_, err_;
  pid_t pid_ = -1;
  int port_ = 0;
  bool exited_ = false;
};

TEST(Serve, AnotherAddressThanLoopbackNeedsAToken) {
  TempDir dir;
  kiln::test::RunResult r =
      kiln::test::kiln({"serve", "--listen", "0.0.0.0:0", "--data", (dir.path() / "d").string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--token-file"), std::string::npos) << r.err;
  std::ofstream(dir.path() / "empty.token") << "\n";
  r = kiln::test::kiln(
      {"serve", "--listen", "0.0.0.0:0", "--token-file", (dir.path() / "empty.token").string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("empty"), std::string::npos) << r.err;
  r = kiln::test::kiln({"serve", "--listen", "nowhere"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("HOST:PORT"), std::string::npos) << r.err;

  std::ofstream(dir.path() / "t.token") << "  tok-123  \n";
  ServeProcess server(dir.path(), dir.path() / "d",
                      {"--token-file", (dir.path() / "t.token").string()});
  ASSERT_GT(server.port(), 0) << server.err();
  EXPECT_EQ(kiln::test::client(server.port()).Get("/v1/bakes")->status, 401);
  EXPECT_EQ(kiln::test::client(server.port(), "tok-123").Get("/v1/bakes")->status, 200);
  std::optional<int> status = server.stop(SIGTERM);
  ASSERT_TRUE(status);
  EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 0) << server.err();
}

TEST(Serve, SigtermExitsZeroAndTheNextServerFinishesTheBake) {
  TempDir dir;
  std::string id;
  {
    ServeProcess server(dir.path(), dir.path() / "data", {"--shutdown-timeout", "0"});
    ASSERT_GT(server.port(), 0) << server.err();
    httplib::Client c = kiln::test::client(server.port());
    auto r = c.Post("/v1/bakes", kiln::test::slow_project("slow", 1), "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 201) << r->body;
    id = body_json(r).value("id", "");
    ASSERT_EQ(wait_for(c, id, "running").value("state", ""), "running");
    std::optional<int> status = server.stop(SIGTERM);
    ASSERT_TRUE(status) << "kiln serve did not stop";
    EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 0) << server.err();
    EXPECT_NE(server.err().find("SIGTERM"), std::string::npos) << server.err();
  }
  ServeProcess server(dir.path(), dir.path() / "data");
  ASSERT_GT(server.port(), 0) << server.err();
  httplib::Client c = kiln::test::client(server.port());
  json j = wait_for(c, id);
  EXPECT_EQ(j.value("state", ""), "done") << j.dump(2);
}

TEST(Serve, AfterASigkillMidBakeARestartFinishesWithWholeOutputs) {
  TempDir dir;
  const std::string project = kiln::test::slow_project("killed", 2);
  std::string id;
  {
    ServeProcess server(dir.path(), dir.path() / "data");
    ASSERT_GT(server.port(), 0) << server.err();
    httplib::Client c = kiln::test::client(server.port());
    // A bake that finishes before the kill, whose outputs must survive it.
    auto first = c.Post("/v1/bakes", kiln::test::tiny_project(1), "application/json");
    ASSERT_EQ(wait_for(c, body_json(first).value("id", "")).value("state", ""), "done");
    auto r = c.Post("/v1/bakes", project, "application/json");
    ASSERT_EQ(r->status, 201) << r->body;
    id = body_json(r).value("id", "");
    json running = wait_for(c, id, "running");
    ASSERT_EQ(running.value("state", ""), "running");
    // Killed once some of its ops are done and some not.
    for (int i = 0;
         i < 6000 && body_json(c.Get(("/v1/bakes/" + id).c_str()))["progress"]["done"] < 2; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    server.stop(SIGKILL);
  }
  ServeProcess server(dir.path(), dir.path() / "data");
  ASSERT_GT(server.port(), 0) << server.err();
  httplib::Client c = kiln::test::client(server.port());
  json list = body_json(c.Get("/v1/bakes"));
  ASSERT_EQ(list["bakes"].size(), 2u) << list.dump(2);
  EXPECT_EQ(list["bakes"][1].value("state", ""), "done");
  const std::string state = list["bakes"][0].value("state", "");
  EXPECT_TRUE(state == "queued" || state == "running" || state == "done") << state;
  json j = wait_for(c, id);
  ASSERT_EQ(j.value("state", ""), "done") << j.dump(2);

  // Every served file is the one `kiln bake` writes, whole.
  const fs::path p = dir.path() / "direct" / "killed.kiln.json";
  fs::create_directories(p.parent_path());
  std::ofstream(p) << project;
  kiln::test::RunResult bake =
      kiln::test::kiln({"bake", p.string(), "-q", "-j", "1", "-o", (dir.path() / "ref").string()});
  ASSERT_EQ(bake.code, 0) << bake.err;
  size_t files = 0;
  for (const json& f : j["files"]) {
    const std::string name = f.value("name", "");
    auto got = c.Get(f.value("url", "").c_str());
    ASSERT_TRUE(got);
    EXPECT_EQ(got->body, slurp(dir.path() / "ref" / name)) << name;
    ++files;
  }
  EXPECT_EQ(files, kiln::test::files_below(dir.path() / "ref").size());
  // Nothing of the killed bake's half-made outputs is left in the data folder.
  for (const auto& e : fs::recursive_directory_iterator(dir.path() / "data"))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

}  // namespace
