// End-to-end: `kiln watch` re-bakes a project when it, an include or an
// imported file is saved (docs/watch.md).
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/run_kiln.h"
#include "support/temp_dir.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using kiln::test::slurp;
using kiln::test::TempDir;
using nlohmann::json;
using namespace std::chrono_literals;

// The machine running the tests may be loaded: waits are bounded but generous.
constexpr auto kTimeout = 60s;
constexpr const char* kWatching = "; Ctrl-C to stop\n";

std::string root_text(int noise_seed) {
  return R"({
  "kiln": 1, "name": "w",
  "include": ["lib/mat.kiln.json"],
  "ops": [
    {"id": "noise", "op": "texture.perlin", "params": {"width": 32, "height": 32, "seed": )" +
         std::to_string(noise_seed) + R"(}},
    {"id": "soft", "op": "texture.blur", "in": ["noise"], "params": {"radius": 1}},
    {"id": "bricks", "op": "texture.bricks", "params": {"width": 32, "height": 32}},
    {"id": "shape", "op": "mesh.import", "params": {"file": "meshes/quad.obj"}}
  ],
  "exports": [
    {"name": "soft", "texture": "soft"},
    {"name": "bricks", "texture": "bricks"},
    {"name": "shape", "mesh": "shape", "materials": ["mat"]}
  ]
})";
}

std::string include_text(double roughness) {
  return R"({"kiln": 1, "name": "lib", "ops": [
  {"id": "mat", "op": "material", "params": {"roughness_factor": )" +
         std::to_string(roughness) + "}}\n]}\n";
}

std::string quad_obj(double top) {
  return "v 0 0 0\nv 1 0 0\nv 1 " + std::to_string(top) + " 0\nv 0 " + std::to_string(top) +
         " 0\nf 1 2 3 4\n";
}

// Saves the way editors do: a new file renamed over the old one.
void save(const fs::path& p, const std::string& text) {
  const fs::path tmp = p.string() + ".tmp~";
  std::ofstream(tmp, std::ios::binary) << text;
  fs::rename(tmp, p);
}

size_t count_of(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// A running `kiln watch` with stdout and stderr in a file.
class WatchRun {
 public:
  WatchRun(const fs::path& project, const fs::path& dir) : dir_(dir), log_(dir / "watch.log") {
    std::vector<std::string> args{
        KILN_BINARY,           "watch",       project.string(),         "-o",
        out().string(),        "--cache-dir", (dir / "cache").string(), "--report",
        report_path().string()};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
    posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    if (posix_spawn(&pid_, KILN_BINARY, &fa, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  ~WatchRun() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }

  fs::path out() const { return dir_ / "out"; }
  fs::path report_path() const { return dir_ / "report.json"; }
  std::string log() const { return slurp(log_); }

  // Waits until the watch has finished its n-th bake (n "watching" lines).
  bool wait_for_bake(size_t n) const {
    const auto until = std::chrono::steady_clock::now() + kTimeout;
    while (std::chrono::steady_clock::now() < until) {
      if (count_of(log(), kWatching) >= n) return true;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }

  // What the watch printed after its (n-1)-th bake up to the end of its n-th.
  std::string bake_output(size_t n) const {
    const std::string text = log();
    size_t from = 0;
    for (size_t i = 1; i < n; ++i)
      from = text.find(kWatching, from) + std::string(kWatching).size();
    size_t to = text.find(kWatching, from);
    return text.substr(from, to == std::string::npos ? std::string::npos : to - from);
  }

  // Ids of the ops the last successful bake ran (not loaded from the cache).
  std::set<std::string> ran() const {
    std::set<std::string> ids;
    const json report = json::parse(slurp(report_path()));
    for (const json& op : report["ops"])
      if (!op["cached"].get<bool>()) ids.insert(op["id"].get<std::string>());
    return ids;
  }

  // Sends `sig` and returns the exit status, or -1 when it did not exit in time.
  int stop(int sig) {
    ::kill(pid_, sig);
    const auto until = std::chrono::steady_clock::now() + kTimeout;
    while (std::chrono::steady_clock::now() < until) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(20ms);
    }
    return -1;
  }

  pid_t pid() const { return pid_; }

 private:
  fs::path dir_;
  fs::path log_;
  pid_t pid_ = -1;
};

struct Sample {
  TempDir dir;
  fs::path root = dir.write("proj/main.kiln.json", root_text(1));
  fs::path include = dir.write("proj/lib/mat.kiln.json", include_text(0.5));
  fs::path mesh = dir.write("proj/meshes/quad.obj", quad_obj(1.0));
};

TEST(Watch, FirstBakeRunsEveryOpAndNamesTheWatchedFiles) {
  Sample s;
  WatchRun w(s.root, s.dir.path());
  ASSERT_GT(w.pid(), 0);
  ASSERT_TRUE(w.wait_for_bake(1)) << w.log();
  EXPECT_EQ(w.ran(), (std::set<std::string>{"noise", "soft", "bricks", "shape", "mat"}));
  EXPECT_TRUE(fs::exists(w.out() / "soft.png"));
  EXPECT_TRUE(fs::exists(w.out() / "shape.glb"));
  EXPECT_TRUE(fs::exists(w.out() / "w.kpack"));
  // The root, its include and the imported mesh.
  EXPECT_NE(w.log().find("kiln: watching 3 files; Ctrl-C to stop"), std::string::npos) << w.log();
}

TEST(Watch, EditedParameterRerunsOnlyThatOpAndItsDependents) {
  Sample s;
  WatchRun w(s.root, s.dir.path());
  ASSERT_TRUE(w.wait_for_bake(1)) << w.log();
  const std::string soft = slurp(w.out() / "soft.png");
  const std::string bricks = slurp(w.out() / "bricks.png");
  const auto bricks_time = fs::last_write_time(w.out() / "bricks.png");

  save(s.root, root_text(2));
  ASSERT_TRUE(w.wait_for_bake(2)) << w.log();
  EXPECT_EQ(w.ran(), (std::set<std::string>{"noise", "soft"}));
  const std::string said = w.bake_output(2);
  EXPECT_NE(said.find("main.kiln.json changed"), std::string::npos) << said;
  EXPECT_NE(said.find("ran 2 ops (noise, soft)"), std::string::npos) << said;
  EXPECT_NE(slurp(w.out() / "soft.png"), soft);
  EXPECT_EQ(slurp(w.out() / "bricks.png"), bricks);
  EXPECT_EQ(fs::last_write_time(w.out() / "bricks.png"), bricks_time);
}

TEST(Watch, ChangedIncludeRebakesItsOps) {
  Sample s;
  WatchRun w(s.root, s.dir.path());
  ASSERT_TRUE(w.wait_for_bake(1)) << w.log();
  const std::string glb = slurp(w.out() / "shape.glb");

  // Written in place, as some editors and tools do.
  std::ofstream(s.include, std::ios::binary) << include_text(0.25);
  ASSERT_TRUE(w.wait_for_bake(2)) << w.log();
  EXPECT_EQ(w.ran(), (std::set<std::string>{"mat"}));
  EXPECT_NE(w.bake_output(2).find("mat.kiln.json changed"), std::string::npos) << w.log();
  EXPECT_NE(slurp(w.out() / "shape.glb"), glb);
}

TEST(Watch, ChangedImportedFileRebakesTheImport) {
  Sample s;
  WatchRun w(s.root, s.dir.path());
  ASSERT_TRUE(w.wait_for_bake(1)) << w.log();
  const std::string glb = slurp(w.out() / "shape.glb");
  const std::string soft = slurp(w.out() / "soft.png");

  save(s.mesh, quad_obj(2.0));
  ASSERT_TRUE(w.wait_for_bake(2)) << w.log();
  EXPECT_EQ(w.ran(), (std::set<std::string>{"shape"}));
  EXPECT_NE(w.bake_output(2).find("quad.obj changed"), std::string::npos) << w.log();
  EXPECT_NE(slurp(w.out() / "shape.glb"), glb);
  EXPECT_EQ(slurp(w.out() / "soft.png"), soft);
}

TEST(Watch, BrokenProjectKeepsOutputsAndWatchingUntilFixed) {
  Sample s;
  WatchRun w(s.root, s.dir.path());
  ASSERT_TRUE(w.wait_for_bake(1)) << w.log();
  const std::string soft = slurp(w.out() / "soft.png");

  save(s.root, "{\"kiln\": 1, \"name\": ");
  ASSERT_TRUE(w.wait_for_bake(2)) << w.log();
  const std::string said = w.bake_output(2);
  EXPECT_NE(said.find("main.kiln.json:1:"), std::string::npos) << said;
  EXPECT_NE(said.find("error"), std::string::npos) << said;
  EXPECT_NE(said.find("failed (1 error)"), std::string::npos) << said;
  EXPECT_EQ(slurp(w.out() / "soft.png"), soft);

  save(s.root, root_text(3));
  ASSERT_TRUE(w.wait_for_bake(3)) << w.log();
  EXPECT_NE(w.bake_output(3).find("kiln: baked w:"), std::string::npos) << w.log();
  EXPECT_EQ(w.ran(), (std::set<std::string>{"noise", "soft"}));
  EXPECT_NE(slurp(w.out() / "soft.png"), soft);
}

TEST(Watch, IncludeThatDoesNotExistYetIsBakedOnceCreated) {
  Sample s;
  save(s.root, R"({"kiln": 1, "name": "w", "include": ["later/more.kiln.json"],
  "ops": [{"id": "flat", "op": "texture.flat", "params": {"width": 4, "height": 4}}],
  "exports": [{"name": "flat", "texture": "flat"}]})");
  WatchRun w(s.root, s.dir.path());
  ASSERT_TRUE(w.wait_for_bake(1)) << w.log();
  EXPECT_NE(w.bake_output(1).find("no such file"), std::string::npos) << w.log();
  EXPECT_FALSE(fs::exists(w.out() / "flat.png"));

  // The directory and the file appear at once, as a checkout makes them.
  s.dir.write("staging/more.kiln.json", include_text(0.5));
  fs::rename(s.dir.path() / "staging", s.root.parent_path() / "later");
  ASSERT_TRUE(w.wait_for_bake(2)) << w.log();
  EXPECT_NE(w.bake_output(2).find("kiln: baked w:"), std::string::npos) << w.log();
  EXPECT_TRUE(fs::exists(w.out() / "flat.png"));
}

TEST(Watch, RemovedDirectoryIsReportedAndWatchedForItsReturn) {
  Sample s;
  WatchRun w(s.root, s.dir.path());
  ASSERT_TRUE(w.wait_for_bake(1)) << w.log();
  const std::string glb = slurp(w.out() / "shape.glb");

  const fs::path lib = s.include.parent_path();
  const fs::path kept = s.dir.path() / "kept-lib";
  fs::rename(lib, kept);
  ASSERT_TRUE(w.wait_for_bake(2)) << w.log();
  const std::string said = w.bake_output(2);
  EXPECT_NE(said.find("lib was removed or moved; watching what remains"), std::string::npos)
      << said;
  EXPECT_NE(said.find("failed"), std::string::npos) << said;
  EXPECT_EQ(slurp(w.out() / "shape.glb"), glb);

  std::ofstream(kept / "mat.kiln.json", std::ios::binary) << include_text(0.75);
  fs::rename(kept, lib);
  ASSERT_TRUE(w.wait_for_bake(3)) << w.log();
  EXPECT_EQ(w.ran(), (std::set<std::string>{"mat"}));
  EXPECT_NE(slurp(w.out() / "shape.glb"), glb);
}

TEST(Watch, SigintStopsWithExitCodeZero) {
  Sample s;
  WatchRun w(s.root, s.dir.path());
  ASSERT_TRUE(w.wait_for_bake(1)) << w.log();
  EXPECT_EQ(w.stop(SIGINT), 0) << w.log();
  EXPECT_NE(w.log().find("kiln: stopped"), std::string::npos) << w.log();
}

TEST(Watch, SigtermStopsWithExitCodeZero) {
  Sample s;
  WatchRun w(s.root, s.dir.path());
  ASSERT_TRUE(w.wait_for_bake(1)) << w.log();
  EXPECT_EQ(w.stop(SIGTERM), 0) << w.log();
}

}  // namespace
