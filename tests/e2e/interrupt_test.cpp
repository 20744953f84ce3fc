// End-to-end: a `kiln bake` of the real binary interrupted by SIGINT or
// SIGTERM stops promptly with every previous output as it was and no
// temporary file left; one killed by SIGKILL leaves no truncated file under a
// final name.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/kiln_process.h"
#include "support/run_kiln.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using kiln::test::kiln;
using kiln::test::slurp;
using kiln::test::start_kiln;
using kiln::test::TempDir;
using kiln::test::wait_for_exit;
using kiln::test::wait_for_text;
using Clock = std::chrono::steady_clock;

constexpr int kMaps = 6;

// Ambient occlusion maps baked from a bumpy sphere onto a coarse one, and a
// mesh export using the first. `texels`, `samples` and `rays` set the cost of
// the maps: at the sizes of heavy() each takes seconds on one thread.
std::string project_text(int texels, int samples, int rays) {
  std::string ops = R"(
    {"id": "low", "op": "mesh.sphere", "params": {"segments": 32, "rings": 16}},
    {"id": "smooth", "op": "mesh.subdivide", "in": ["low"], "params": {"levels": 2}},
    {"id": "bumpy", "op": "mesh.noise", "in": ["smooth"], "params": {"amplitude": 0.1, "frequency": 3.0}},
    {"id": "high", "op": "mesh.normals", "in": ["bumpy"], "params": {"angle": 180.0}})";
  std::string exports;
  for (int k = 1; k <= kMaps; ++k) {
    ops += ",\n    {\"id\": \"ao" + std::to_string(k) +
           "\", \"op\": \"texture.bake\", \"in\": {\"low\": \"low\", \"high\": \"high\"}, "
           "\"params\": {\"map\": \"ao\", \"width\": " +
           std::to_string(texels) + ", \"height\": " + std::to_string(texels) +
           ", \"frontal_distance\": 0.2, \"rear_distance\": 0.2, \"samples\": " +
           std::to_string(samples) + ", \"rays\": " + std::to_string(rays) +
           ", \"ray_distance\": " + std::to_string(0.3 + 0.05 * k) + "}}";
    exports += ",\n    {\"name\": \"ao" + std::to_string(k) + "\", \"texture\": \"ao" +
               std::to_string(k) + "\"}";
  }
  ops += R"(,
    {"id": "clay", "op": "material", "in": {"occlusion": "ao1"}})";
  return R"({"kiln": 1, "name": "stop", "ops": [)" + ops + R"(
  ], "exports": [
    {"name": "ball", "mesh": "low", "materials": ["clay"]})" +
         exports + "\n  ]}\n";
}

std::string light() {
  return project_text(32, 1, 1);
}

std::string heavy() {
  return project_text(256, 4, 64);
}

// What a directory holds: each file's bytes and modification time, by name.
struct FileState {
  std::string bytes;
  fs::file_time_type mtime;
};

std::map<std::string, FileState> state_of(const fs::path& dir) {
  std::map<std::string, FileState> out;
  for (const auto& e : fs::directory_iterator(dir))
    out[e.path().filename().string()] = {slurp(e.path()), fs::last_write_time(e.path())};
  return out;
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// Every file below `dir` whose name is a temporary's: the cache's
// `.tmp-<pid>-<r>-<n>` or an output's `<name>.tmp.<pid>.<n>`.
std::vector<std::string> temporaries_in(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(".tmp-", 0) == 0 || name.find(".tmp.") != std::string::npos)
      out.push_back(e.path().string());
  }
  return out;
}

class Interrupt : public ::testing::Test {
 protected:
  // What an uninterrupted bake of the heavy project writes: baked once per
  // process, with a cache of its own, by the first test that asks.
  static const std::map<std::string, FileState>& reference() {
    static TempDir dir;
    static const std::map<std::string, FileState> files = [] {
      const fs::path project = dir.write("stop.kiln.json", heavy());
      const kiln::test::RunResult r =
          kiln({"bake", project.string(), "-q", "-o", (dir.path() / "out").string(), "--cache-dir",
                (dir.path() / "cache").string()});
      EXPECT_EQ(r.code, 0) << r.err;
      return state_of(dir.path() / "out");
    }();
    return files;
  }

  void SetUp() override {
    light_project_ = dir_.write("light/stop.kiln.json", light());
    heavy_project_ = dir_.write("heavy/stop.kiln.json", heavy());
    // The previous outputs: a complete bake of the light variant, whose
    // files have the heavy one's names and other bytes.
    const kiln::test::RunResult r = kiln({"bake", light_project_.string(), "-q", "-o",
                                          out().string(), "--cache-dir", cache().string()});
    ASSERT_EQ(r.code, 0) << r.err;
    // An hour in the past, so that a rewrite could not keep the time by chance.
    for (const auto& e : fs::directory_iterator(out()))
      fs::last_write_time(e.path(), fs::file_time_type::clock::now() - std::chrono::hours(1));
    previous_ = state_of(out());
  }

  fs::path out() const { return dir_.path() / "out"; }
  fs::path cache() const { return dir_.path() / "cache"; }

  // Starts a one-thread verbose bake of the heavy project, waits until an op
  // has finished (so the bake is in its evaluation), sends `sig` and
  // returns the wait status and stderr of the process.
  std::pair<std::optional<int>, std::string> interrupt_heavy_bake(
      int sig, const std::vector<std::string>& extra = {}) {
    const fs::path err = dir_.path() / "stderr.txt";
    std::vector<std::string> args{
        "bake",        heavy_project_.string(), "-v", "-j", "1", "-o", out().string(),
        "--cache-dir", cache().string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const pid_t pid = start_kiln(args, err);
    EXPECT_GT(pid, 0);
    if (pid <= 0) return {std::nullopt, ""};
    EXPECT_TRUE(wait_for_text(err, "] ao", pid, std::chrono::seconds(120)))
        << "no op of the bake finished: " << slurp(err);
    ::kill(pid, sig);
    const auto sent = Clock::now();
    std::optional<int> status = wait_for_exit(pid, std::chrono::seconds(120));
    // Bounded, not a speed test: an uninterrupted bake takes far longer.
    EXPECT_LT(Clock::now() - sent, std::chrono::seconds(10)) << "the bake did not stop promptly";
    return {status, slurp(err)};
  }

  void expect_previous_outputs_untouched() {
    const std::map<std::string, FileState> now = state_of(out());
    EXPECT_EQ(now.size(), previous_.size()) << "files were added or removed";
    for (const auto& [name, file] : now) {
      ASSERT_EQ(previous_.count(name), 1u) << "unexpected file " << name;
      EXPECT_EQ(file.bytes, previous_.at(name).bytes) << name;
      EXPECT_EQ(file.mtime, previous_.at(name).mtime) << name;
    }
    EXPECT_EQ(temporaries_in(cache()), std::vector<std::string>{});
  }

  TempDir dir_;
  fs::path light_project_, heavy_project_;
  std::map<std::string, FileState> previous_;
};

TEST_F(Interrupt, SigintStopsTheBakeAndTheNextBakeWritesWhatAnUninterruptedOneWrites) {
  const std::map<std::string, FileState>& reference = Interrupt::reference();
  // Files of the same names as the previous ones, and other bytes.
  ASSERT_EQ(reference.size(), previous_.size());
  for (const auto& [name, file] : previous_) {
    ASSERT_EQ(reference.count(name), 1u) << name;
    ASSERT_NE(reference.at(name).bytes, file.bytes) << name;
  }
  const fs::path report = dir_.path() / "report.json";
  auto [status, err] = interrupt_heavy_bake(SIGINT, {"--report", report.string()});
  ASSERT_TRUE(status.has_value()) << "the bake did not end: " << err;
  ASSERT_TRUE(WIFEXITED(*status)) << err;
  EXPECT_EQ(WEXITSTATUS(*status), 130) << err;
  EXPECT_NE(err.find("kiln: interrupted by SIGINT; outputs left as they were\n"), std::string::npos)
      << err;
  // The op cut short is not blamed: no error line at all.
  EXPECT_EQ(err.find("error"), std::string::npos) << err;
  expect_previous_outputs_untouched();

  const nlohmann::json j = nlohmann::json::parse(slurp(report));
  ASSERT_EQ(j["projects"].size(), 1u);
  EXPECT_EQ(j["projects"][0]["interrupted"], true);
  EXPECT_EQ(j["projects"][0]["ok"], false);

  // A temporary left by a bake killed long ago goes with the next bake.
  const fs::path stale = out() / "ao1.png.tmp.999999.0";
  write_bytes(stale, "left by a killed bake");
  fs::last_write_time(stale, fs::file_time_type::clock::now() - std::chrono::hours(2));

  // The next bake uses the cache the interrupted one filled: had a result cut
  // short reached it, the files would differ.
  const kiln::test::RunResult again = kiln({"bake", heavy_project_.string(), "-q", "-o",
                                            out().string(), "--cache-dir", cache().string()});
  ASSERT_EQ(again.code, 0) << again.err;
  const std::map<std::string, FileState> now = state_of(out());
  EXPECT_EQ(now.size(), reference.size());
  for (const auto& [name, file] : now) {
    ASSERT_EQ(reference.count(name), 1u) << "unexpected file " << name;
    EXPECT_EQ(file.bytes, reference.at(name).bytes) << name;
  }
  EXPECT_EQ(temporaries_in(cache()), std::vector<std::string>{});
}

TEST_F(Interrupt, SigtermStopsTheBakeWith143AndBakesNoFurtherProject) {
  // A second project of the same run, never started: its outputs do not
  // appear and the report lists it as interrupted.
  const fs::path second = dir_.write("second/other.kiln.json", R"({"kiln": 1, "name": "other",
    "ops": [{"id": "t", "op": "texture.gradient", "params": {"width": 8, "height": 8}}],
    "exports": [{"name": "other_tex", "texture": "t"}]})");
  const fs::path report = dir_.path() / "report.json";
  auto [status, err] =
      interrupt_heavy_bake(SIGTERM, {second.string(), "--report", report.string()});
  ASSERT_TRUE(status.has_value()) << "the bake did not end: " << err;
  ASSERT_TRUE(WIFEXITED(*status)) << err;
  EXPECT_EQ(WEXITSTATUS(*status), 143) << err;
  EXPECT_NE(err.find("kiln: interrupted by SIGTERM; outputs left as they were\n"),
            std::string::npos)
      << err;
  EXPECT_EQ(err.find("error"), std::string::npos) << err;
  expect_previous_outputs_untouched();

  const nlohmann::json j = nlohmann::json::parse(slurp(report));
  ASSERT_EQ(j["projects"].size(), 2u);
  EXPECT_EQ(j["projects"][0]["interrupted"], true);
  EXPECT_EQ(j["projects"][1]["interrupted"], true);
  EXPECT_EQ(j["projects"][1]["file"], second.string());
  EXPECT_EQ(j["projects"][1]["ops"].size(), 0u);
}

// Large noisy textures, so that writing them takes a while: `seed` changes
// every byte.
std::string big_text(int seed) {
  std::string ops, exports;
  for (int k = 1; k <= 4; ++k) {
    const std::string id = "noise" + std::to_string(k);
    ops += std::string(k > 1 ? ",\n" : "") + "{\"id\": \"" + id +
           "\", \"op\": \"texture.perlin\", \"params\": {\"width\": 512, \"height\": 512, "
           "\"frequency\": 64, \"octaves\": 2, \"seed\": " +
           std::to_string(seed * 10 + k) + "}}";
    exports +=
        std::string(k > 1 ? ",\n" : "") + "{\"name\": \"" + id + "\", \"texture\": \"" + id + "\"}";
  }
  return R"({"kiln": 1, "name": "big", "ops": [)" + ops + R"(], "exports": [)" + exports + "]}\n";
}

TEST(InterruptKill, SigkillAtAnyMomentLeavesEachOutputWholeOldOrNew) {
  TempDir dir;
  const fs::path old_project = dir.write("old/big.kiln.json", big_text(1));
  const fs::path new_project = dir.write("new/big.kiln.json", big_text(2));
  const fs::path out = dir.path() / "out", ref = dir.path() / "ref", cache = dir.path() / "cache";
  for (const auto& [project, to] : {std::pair{old_project, out}, std::pair{new_project, ref}}) {
    const kiln::test::RunResult r =
        kiln({"bake", project.string(), "-q", "-o", to.string(), "--cache-dir", cache.string()});
    ASSERT_EQ(r.code, 0) << r.err;
  }
  const std::map<std::string, FileState> previous = state_of(out), fresh = state_of(ref);
  ASSERT_EQ(previous.size(), fresh.size());
  // The bakes below write straight from the cached outputs of `new_project`,
  // so most of their time is starting and writing: the kills fall before,
  // during and after the writes. How long one takes sets the moments.
  auto restore_previous = [&] {
    for (const auto& e : fs::directory_iterator(out)) fs::remove(e.path());
    for (const auto& [name, file] : previous) write_bytes(out / name, file.bytes);
  };
  const std::vector<std::string> args{"bake",       new_project.string(), "-q",          "-o",
                                      out.string(), "--cache-dir",        cache.string()};
  restore_previous();
  const auto t0 = Clock::now();
  const pid_t timed = start_kiln(args, dir.path() / "stderr.txt");
  ASSERT_GT(timed, 0);
  const std::optional<int> timed_status = wait_for_exit(timed, std::chrono::seconds(60));
  ASSERT_TRUE(timed_status && WIFEXITED(*timed_status) && WEXITSTATUS(*timed_status) == 0);
  const auto whole = std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - t0);

  int killed = 0;
  for (int step = 0; step <= 15; ++step) {
    const auto delay = whole * (50 + 4 * step) / 100;
    SCOPED_TRACE("killed after " + std::to_string(delay.count()) + " us");
    restore_previous();
    const pid_t pid = start_kiln(args, dir.path() / "stderr.txt");
    ASSERT_GT(pid, 0);
    std::this_thread::sleep_for(delay);
    ::kill(pid, SIGKILL);
    const std::optional<int> status = wait_for_exit(pid, std::chrono::seconds(60));
    ASSERT_TRUE(status.has_value());
    killed += WIFSIGNALED(*status) ? 1 : 0;
    for (const auto& e : fs::directory_iterator(out)) {
      const std::string name = e.path().filename().string();
      if (name.find(".tmp.") != std::string::npos) continue;  // a kill may leave these
      ASSERT_EQ(fresh.count(name), 1u) << "unexpected file " << name;
      const std::string bytes = slurp(e.path());
      EXPECT_TRUE(bytes == fresh.at(name).bytes || bytes == previous.at(name).bytes)
          << name << " is neither the previous nor the new output (" << bytes.size() << " bytes)";
    }
  }
  EXPECT_GT(killed, 0) << "every bake finished before its kill: the test killed none";
}

}  // namespace
