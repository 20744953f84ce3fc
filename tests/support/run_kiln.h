// Running the real `kiln` binary and other commands from end-to-end tests.
#pragma once

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "support/temp_dir.h"

namespace kiln::test {

struct RunResult {
  int code = -1;
  std::string out;
  std::string err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Every file below `dir` by its path relative to `dir`, with its bytes; empty
// when `dir` does not exist.
inline std::map<std::string, std::string> files_below(const std::filesystem::path& dir) {
  std::map<std::string, std::string> out;
  if (!std::filesystem::exists(dir)) return out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file())
      out[std::filesystem::relative(e.path(), dir).string()] = slurp(e.path());
  return out;
}

// `s` as one single-quoted shell word.
inline std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Runs a command line, capturing stdout and stderr separately.
inline RunResult run_command(const std::string& cmd) {
  static TempDir capture;
  static int n = 0;
  std::filesystem::path out = capture.path() / ("out" + std::to_string(n));
  std::filesystem::path err = capture.path() / ("err" + std::to_string(n++));
  int status = std::system((cmd + " >" + quote(out) + " 2>" + quote(err) + " </dev/null").c_str());
  RunResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

#ifdef KILN_SOURCE_DIR
// The sample projects include assets/lib, so their bakes name assets/ as the root.
inline const std::string kSamples = std::string(KILN_SOURCE_DIR) + "/assets";
#endif

// Runs the kiln binary under test (KILN_BINARY) with `args`. Each run gets
// an empty result cache of its own (XDG_CACHE_HOME), removed afterwards, so
// every bake computes from scratch unless a test passes --cache-dir.
#ifdef KILN_BINARY
inline RunResult kiln(const std::vector<std::string>& args) {
  static TempDir caches;
  static int n = 0;
  const std::filesystem::path cache = caches.path() / ("cache" + std::to_string(n++));
  std::string cmd = "XDG_CACHE_HOME=" + quote(cache.string()) + " " + quote(KILN_BINARY);
  for (const auto& a : args) {
    cmd += ' ';
    cmd += quote(a);
  }
  RunResult r = run_command(cmd);
  std::error_code ec;
  std::filesystem::remove_all(cache, ec);
  return r;
}
#endif

// The entries of `dir`, sorted.
inline std::vector<std::filesystem::path> files_in(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace kiln::test
