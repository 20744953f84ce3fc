// End-to-end: `kiln bake --remote-cache` against nginx serving WebDAV PUTs
// (a plain HTTP cache in Bazel's protocol), and against servers that are
// down or broken (docs/cache.md, "Remote cache").
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "baker/cache/local_cache.h"
#include "support/loopback.h"
#include "support/run_kiln.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using kiln::test::files_below;
using kiln::test::kiln;
using kiln::test::kSamples;
using kiln::test::RunResult;
using kiln::test::slurp;
using nlohmann::json;

// A sample that bakes in well under a second, with meshes, textures and
// materials: op results of every type go through the remote.
const fs::path kProject = fs::path(KILN_SOURCE_DIR) / "assets/materials/materials.kiln.json";

struct Bake {
  RunResult run;
  json report;
  fs::path out;
};

Bake bake(const fs::path& dir, const std::vector<std::string>& extra) {
  Bake b;
  b.out = dir / "out";
  std::vector<std::string> args{
      "bake",        kProject.string(),       "--root",   kSamples,
      "-o",          b.out.string(),          "--report", (dir / "report.json").string(),
      "--cache-dir", (dir / "cache").string()};
  args.insert(args.end(), extra.begin(), extra.end());
  b.run = kiln(args);
  if (b.run.code == 0) b.report = json::parse(slurp(dir / "report.json"));
  return b;
}

// Ops the report lists as run rather than loaded.
std::vector<std::string> ops_run(const Bake& b) {
  std::vector<std::string> ran;
  for (const json& op : b.report["ops"])
    if (!op["cached"].get<bool>()) ran.push_back(op["id"]);
  return ran;
}

// nginx in the foreground, serving and accepting PUTs into root() on a free
// loopback port, everything it writes inside one scratch directory.
class Nginx {
 public:
  Nginx() {
    const fs::path root = dir_.path() / "root";
    fs::create_directories(root);
    port_ = reserved_.port();
    std::string conf;
    // As root, workers would run as `nobody` and could not write the root.
    if (::geteuid() == 0) conf += "user root;\n";
    const std::string d = dir_.path().string();
    conf += "worker_processes 1;\npid " + d + "/nginx.pid;\nerror_log " + d +
            "/error.log;\nevents { worker_connections 64; }\nhttp {\n  access_log " + d +
            "/access.log;\n  client_body_temp_path " + d + "/body;\n  proxy_temp_path " + d +
            "/proxy;\n  fastcgi_temp_path " + d + "/fastcgi;\n  uwsgi_temp_path " + d +
            "/uwsgi;\n  scgi_temp_path " + d + "/scgi;\n  client_max_body_size 0;\n" +
            "  server {\n    listen 127.0.0.1:" + std::to_string(port_) + " reuseport;\n    root " +
            root.string() +
            ";\n    location / {\n      dav_methods PUT;\n      create_full_put_path on;\n"
            "    }\n  }\n}\n";
    dir_.write("nginx.conf", conf);
  }
  ~Nginx() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, nullptr, 0);
    }
  }

  // Starts nginx and waits (at most 10 s) until it answers. Fails the test
  // when nginx is missing: it is one of kiln's listed dependencies.
  void start() {
    std::string binary;
    for (const char* p : {"/usr/sbin/nginx", "/usr/local/sbin/nginx", "/usr/bin/nginx"})
      if (::access(p, X_OK) == 0) binary = p;
    ASSERT_FALSE(binary.empty()) << "nginx is not installed; the remote cache tests need it: "
                                    "apt-get install nginx (it is in packages-test.txt)";
    const std::string d = dir_.path().string();
    const std::string conf = d + "/nginx.conf", log = d + "/error.log";
    pid_ = ::fork();
    if (pid_ == 0) {
      ::execl(binary.c_str(), binary.c_str(), "-p", d.c_str(), "-c", conf.c_str(), "-e",
              log.c_str(), "-g", "daemon off;", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ASSERT_GT(pid_, 0) << "fork failed";
    httplib::Client client("127.0.0.1", port_);
    client.set_connection_timeout(std::chrono::milliseconds(200));
    for (int i = 0; i < 100; ++i) {
      if (client.Get("/")) return;
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        FAIL() << "nginx exited: " << slurp(log);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    FAIL() << "nginx did not answer within 10 s: " << slurp(log);
  }

  std::string url(const std::string& prefix) const {
    return "http://127.0.0.1:" + std::to_string(port_) + prefix;
  }
  fs::path root() const { return dir_.path() / "root"; }

 private:
  kiln::test::TempDir dir_;
  kiln::test::ReservedPort reserved_;  // nginx shares it through reuseport
  int port_ = 0;
  pid_t pid_ = -1;
};

class RemoteCacheNginx : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_NO_FATAL_FAILURE(nginx.start()); }
  Nginx nginx;
  kiln::test::TempDir tmp;
};

TEST_F(RemoteCacheNginx, ASecondMachineDownloadsEveryResultAndWritesTheSameBytes) {
  const std::string url = nginx.url("/kiln/ci/");
  Bake a = bake(tmp.path() / "a", {"--remote-cache", url});
  ASSERT_EQ(a.run.code, 0) << a.run.err;
  EXPECT_EQ(a.run.err.find("warning"), std::string::npos) << a.run.err;
  EXPECT_FALSE(ops_run(a).empty());
  std::map<std::string, std::string> uploaded = files_below(nginx.root() / "kiln/ci");
  // Every local entry but the manifests went up: one /ac/ entry each.
  uint64_t shared = 0;
  for (const auto& [kind, usage] : kiln::LocalCache(tmp.path() / "a/cache").stats().kinds)
    if (kind != "manifest") shared += usage.entries;
  size_t blobs = 0, entries = 0;
  for (const auto& [path, bytes] : uploaded) {
    blobs += path.starts_with("cas/");
    entries += path.starts_with("ac/");
  }
  EXPECT_EQ(entries, shared);
  EXPECT_GE(blobs, 2u);

  // Another machine: an empty local cache. The whole bake's outputs come from the remote.
  Bake b = bake(tmp.path() / "b", {"--remote-cache", url});
  ASSERT_EQ(b.run.code, 0) << b.run.err;
  EXPECT_EQ(b.run.err.find("warning"), std::string::npos) << b.run.err;
  EXPECT_FALSE(b.report["ops"].empty());
  EXPECT_TRUE(ops_run(b).empty()) << b.report.dump(1);
  EXPECT_EQ(files_below(b.out), files_below(a.out));

  // Other preview options miss the outputs entry, but every op result is on
  // the remote: no op runs, and the pack is the same.
  Bake c = bake(tmp.path() / "c", {"--remote-cache", url, "--preview-quantize"});
  ASSERT_EQ(c.run.code, 0) << c.run.err;
  EXPECT_FALSE(c.report["ops"].empty());
  EXPECT_TRUE(ops_run(c).empty()) << c.report.dump(1);
  EXPECT_EQ(slurp(c.out / "materials.kpack"), slurp(a.out / "materials.kpack"));
  // The previews differ: the outputs entry and each mesh export's GeoBuffers
  // and previews are new (an /ac/ entry and a blob each), nothing else.
  const auto c_kinds = kiln::LocalCache(tmp.path() / "c/cache").stats().kinds;
  ASSERT_TRUE(c_kinds.count("export"));
  const size_t new_exports = c_kinds.at("export").entries;
  EXPECT_GT(new_exports, 0u);
  EXPECT_EQ(files_below(nginx.root() / "kiln/ci").size(), uploaded.size() + 2 + 2 * new_exports)
      << "only the new outputs and export entries and their blobs were uploaded";
}

TEST_F(RemoteCacheNginx, ShardsOnTwoMachinesFillItForALastBakeOnAThird) {
  const std::string url = nginx.url("/shards");
  for (const char* share : {"1/2", "2/2"}) {
    Bake s = bake(tmp.path() / (std::string("share") + share[0]),
                  {"--remote-cache", url, "--shard", share});
    ASSERT_EQ(s.run.code, 0) << s.run.err;
  }
  Bake last = bake(tmp.path() / "last", {"--remote-cache", url});
  ASSERT_EQ(last.run.code, 0) << last.run.err;
  EXPECT_FALSE(last.report["ops"].empty());
  EXPECT_TRUE(ops_run(last).empty()) << last.report.dump(1);

  // The same shares through one local cache directory: the remote serves the
  // last bake as well, pack chunks included, and it writes the same bytes.
  const fs::path one = tmp.path() / "one";
  for (const char* share : {"1/2", "2/2"}) ASSERT_EQ(bake(one, {"--shard", share}).run.code, 0);
  Bake local = bake(one, {});
  ASSERT_EQ(local.run.code, 0) << local.run.err;
  const json& pack = last.report["projects"][0]["pack"];
  EXPECT_GT(pack["chunks_cached"].get<int>(), 0) << pack.dump();
  EXPECT_EQ(pack["chunks_cached"], local.report["projects"][0]["pack"]["chunks_cached"]);
  EXPECT_EQ(files_below(last.out), files_below(local.out));
}

// `kiln explain` ops by status, through the cache options given.
std::map<std::string, std::string> explained(const std::vector<std::string>& cache_options) {
  std::vector<std::string> args{"explain", kProject.string(), "--root", kSamples, "--json"};
  args.insert(args.end(), cache_options.begin(), cache_options.end());
  const RunResult r = kiln(args);
  EXPECT_EQ(r.code, 0) << r.err;
  std::map<std::string, std::string> status;
  if (r.code != 0) return status;
  const json explanation = json::parse(r.out);
  for (const json& op : explanation["ops"]) status[op["id"]] = op["status"];
  return status;
}

TEST_F(RemoteCacheNginx, ExplainSeesWhatOnlyTheRemoteHolds) {
  const std::string url = nginx.url("/explain");
  ASSERT_EQ(bake(tmp.path() / "a", {"--remote-cache", url}).run.code, 0);
  // Another machine's empty cache: without the remote every op runs, with it
  // every root is loaded (and so nothing upstream of one is needed).
  const std::string empty = (tmp.path() / "b/cache").string();
  const auto alone = explained({"--cache-dir", empty});
  ASSERT_FALSE(alone.empty());
  for (const auto& [id, status] : alone) EXPECT_EQ(status, "runs") << id;
  const auto shared = explained({"--cache-dir", empty, "--remote-cache", url});
  EXPECT_EQ(shared.size(), alone.size());
  size_t cached = 0;
  for (const auto& [id, status] : shared) {
    EXPECT_NE(status, "runs") << id;
    cached += status == "cached";
  }
  EXPECT_GT(cached, 0u);
}

TEST_F(RemoteCacheNginx, ReadOnlyBakesReadButUploadNothing) {
  const std::string url = nginx.url("");
  Bake ro = bake(tmp.path() / "ro", {"--remote-cache", url, "--remote-cache-readonly"});
  ASSERT_EQ(ro.run.code, 0) << ro.run.err;
  EXPECT_TRUE(files_below(nginx.root()).empty()) << "a read-only bake uploaded";

  Bake a = bake(tmp.path() / "a", {"--remote-cache", url});
  ASSERT_EQ(a.run.code, 0) << a.run.err;
  const std::map<std::string, std::string> uploaded = files_below(nginx.root());
  ASSERT_FALSE(uploaded.empty());

  Bake b =
      bake(tmp.path() / "b", {"--remote-cache", url, "--remote-cache-readonly", "--preview-draco"});
  ASSERT_EQ(b.run.code, 0) << b.run.err;
  EXPECT_TRUE(ops_run(b).empty()) << "read-only still reads";
  EXPECT_EQ(files_below(nginx.root()), uploaded) << "a read-only bake uploaded";
}

TEST_F(RemoteCacheNginx, CorruptedRemoteBlobsAreNeverUsed) {
  const std::string url = nginx.url("/c");
  Bake a = bake(tmp.path() / "a", {"--remote-cache", url});
  ASSERT_EQ(a.run.code, 0) << a.run.err;
  // Same sizes, other bytes: only the digest check can tell.
  for (const auto& e : fs::recursive_directory_iterator(nginx.root() / "c/cas")) {
    if (!e.is_regular_file()) continue;
    std::string bytes = slurp(e.path());
    for (char& c : bytes) c = char(c ^ 0x5a);
    std::ofstream(e.path(), std::ios::binary | std::ios::trunc) << bytes;
  }
  Bake b = bake(tmp.path() / "b", {"--remote-cache", url});
  ASSERT_EQ(b.run.code, 0) << b.run.err;
  EXPECT_NE(b.run.err.find("kiln: warning: remote cache"), std::string::npos) << b.run.err;
  EXPECT_NE(b.run.err.find("do not match their digest"), std::string::npos) << b.run.err;
  EXPECT_EQ(ops_run(b).size(), ops_run(a).size()) << "every op ran again";
  EXPECT_EQ(files_below(b.out), files_below(a.out));
}

// ---- servers that are down or broken

class RemoteCacheFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    reference = bake(tmp.path() / "ref", {"--no-cache"});
    ASSERT_EQ(reference.run.code, 0) << reference.run.err;
  }
  kiln::test::TempDir tmp;
  Bake reference;
};

TEST_F(RemoteCacheFaults, NothingListeningCostsAWarningAndALocalBake) {
  const kiln::test::ReservedPort refusing;
  const std::string url = "http://127.0.0.1:" + std::to_string(refusing.port());
  Bake b = bake(tmp.path() / "b", {"--remote-cache", url});
  ASSERT_EQ(b.run.code, 0) << b.run.err;
  EXPECT_NE(b.run.err.find("kiln: warning: remote cache " + url), std::string::npos) << b.run.err;
  EXPECT_NE(b.run.err.find("switched off for the rest of this run"), std::string::npos)
      << b.run.err;
  EXPECT_EQ(files_below(b.out), files_below(reference.out));
}

TEST_F(RemoteCacheFaults, AServerAnsweringErrorsOrGarbageCostsAWarningAndALocalBake) {
  for (int status : {500, 200}) {
    httplib::Server server;
    server.Get(".*", [&](const httplib::Request&, httplib::Response& res) {
      res.status = status;
      res.set_content("<html><body>Service unavailable</body></html>", "text/html");
    });
    server.Put(".*", [&](const httplib::Request&, httplib::Response& res) { res.status = status; });
    const int port = server.bind_to_any_port("127.0.0.1");
    std::thread thread([&] { server.listen_after_bind(); });
    const fs::path dir = tmp.path() / std::to_string(status);
    Bake b = bake(dir, {"--remote-cache", "http://127.0.0.1:" + std::to_string(port)});
    server.stop();
    thread.join();
    ASSERT_EQ(b.run.code, 0) << b.run.err;
    EXPECT_NE(b.run.err.find("kiln: warning: remote cache"), std::string::npos) << b.run.err;
    EXPECT_EQ(files_below(b.out), files_below(reference.out)) << status;
    // The local cache still works: a second bake needs neither the remote nor any op.
    Bake again = bake(dir, {});
    ASSERT_EQ(again.run.code, 0) << again.run.err;
    EXPECT_TRUE(ops_run(again).empty());
  }
}

TEST(RemoteCacheCli, UnusableOptionsAreUsageErrors) {
  RunResult https =
      kiln({"bake", kProject.string(), "--root", kSamples, "--remote-cache", "https://cache:9090"});
  EXPECT_EQ(https.code, 2);
  EXPECT_NE(https.err.find("https:// is not supported"), std::string::npos) << https.err;
  RunResult port =
      kiln({"bake", kProject.string(), "--root", kSamples, "--remote-cache", "http://cache:99999"});
  EXPECT_EQ(port.code, 2);
  EXPECT_NE(port.err.find("port"), std::string::npos) << port.err;
  EXPECT_EQ(kiln({"bake", kProject.string(), "--root", kSamples, "--remote-cache-readonly"}).code,
            2);
  EXPECT_EQ(kiln({"bake", kProject.string(), "--root", kSamples, "--no-cache", "--remote-cache",
                  "http://c:1"})
                .code,
            2);
  // Every front end that bakes or reads the cache takes the same options.
  for (const std::vector<std::string>& cmd : {std::vector<std::string>{"watch", kProject.string()},
                                              {"explain", kProject.string()},
                                              {"serve"}}) {
    std::vector<std::string> args = cmd;
    args.insert(args.end(), {"--remote-cache", "https://cache:9090"});
    const RunResult r = kiln(args);
    EXPECT_EQ(r.code, 2) << cmd[0];
    EXPECT_NE(r.err.find("https:// is not supported"), std::string::npos) << cmd[0] << r.err;
  }
}

}  // namespace
