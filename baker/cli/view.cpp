#include "baker/cli/view.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "baker/cli/http_listening.h"
#include "baker/serve/http_files.h"

#ifndef KILN_VIEWER_DIR
#define KILN_VIEWER_DIR "baker/cli/viewer"
#endif

namespace kiln {

namespace fs = std::filesystem;

namespace {

constexpr const char* kHost = "127.0.0.1";

std::string lower_ext(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

bool is_preview(const fs::path& p) {
  std::string e = lower_ext(p);
  return e == ".glb" || e == ".gltf";
}

// A regular file at `rel` (a '/'-separated path of plain names) below `root`.
std::optional<fs::path> file_below(const fs::path& root, const std::string& rel) {
  fs::path p = root;
  size_t start = 0;
  while (true) {
    size_t slash = rel.find('/', start);
    std::string part = rel.substr(start, slash == std::string::npos ? slash : slash - start);
    if (!plain_name(part)) return std::nullopt;
    p /= part;
    std::error_code ec;
    fs::file_type t = fs::symlink_status(p, ec).type();
    if (slash == std::string::npos) {
      if (t != fs::file_type::regular) return std::nullopt;
      return p;
    }
    if (t != fs::file_type::directory) return std::nullopt;
    start = slash + 1;
  }
}

void not_found(httplib::Response& res) {
  res.status = 404;
  res.set_content("not found\n", "text/plain");
}

// Files are read on every request, and browsers are told to ask again each
// time: previews may be rebaked while someone looks at them.
void serve(const std::optional<fs::path>& p, httplib::Response& res) {
  if (!p || !send_file(*p, res)) return not_found(res);
  res.set_header("Cache-Control", "no-cache");
}

nlohmann::json list_previews(const fs::path& dir) {
  std::vector<std::pair<std::string, uintmax_t>> found;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    std::string name = e.path().filename().string();
    if (!is_preview(name) || !file_in(dir, name)) continue;
    std::error_code size_ec;
    uintmax_t bytes = e.file_size(size_ec);
    // A file replaced between listing and sizing is simply left out this time.
    if (!size_ec) found.emplace_back(std::move(name), bytes);
  }
  std::sort(found.begin(), found.end());
  nlohmann::json list = nlohmann::json::array();
  for (const auto& [name, bytes] : found) list.push_back({{"name", name}, {"bytes", bytes}});
  return list;
}

}  // namespace

int run_view(const ViewArgs& a) {
  std::error_code ec;
  if (!fs::is_directory(a.dir, ec)) {
    fmt::print(stderr, "kiln view: {}: {}\n", a.dir,
               fs::exists(a.dir, ec) ? "not a directory" : "no such directory");
    return 1;
  }
  const fs::path dir = fs::canonical(a.dir);
  const fs::path viewer = a.viewer_dir.empty() ? fs::path(KILN_VIEWER_DIR) : fs::path(a.viewer_dir);
  const fs::path three = viewer / "node_modules" / "three";
  if (!fs::is_regular_file(viewer / "index.html", ec)) {
    fmt::print(stderr, "kiln view: no viewer page in {} (index.html); pass --viewer-dir\n",
               viewer.string());
    return 1;
  }
  if (!fs::is_regular_file(three / "build" / "three.module.js", ec)) {
    fmt::print(
        stderr,
        "kiln view: three.js is not installed in {}\n"
        "kiln view: install it with: npm ci --prefix {} (in a source tree tools/install-deps "
        "does it)\n",
        (viewer / "node_modules").string(), viewer.string());
    return 1;
  }

  const sigset_t stop_signals = block_stop_signals();

  httplib::Server svr;
  svr.set_socket_options(reuse_address_only);
  // httplib gives each open connection a thread until it closes or idles out
  // (5 s by default). A browser tab keeps up to six open, so with httplib's 8
  // threads a second tab would wait seconds for a free one; stopping, too,
  // waits for idle connections to time out.
  svr.new_task_queue = [] { return new httplib::ThreadPool(32); };
  svr.set_keep_alive_timeout(1);

  svr.Get("/", [&](const httplib::Request&, httplib::Response& res) {
    serve(file_in(viewer, "index.html"), res);
  });
  svr.Get(R"(/viewer/(.*))", [&](const httplib::Request& req, httplib::Response& res) {
    std::string name = req.matches[1];
    std::string e = lower_ext(name);
    if (e != ".js" && e != ".css" && e != ".html") return not_found(res);
    serve(file_in(viewer, name), res);
  });
  svr.Get(R"(/three/(.*))", [&](const httplib::Request& req, httplib::Response& res) {
    serve(file_below(three, req.matches[1]), res);
  });
  svr.Get("/api/previews", [&](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-cache");
    res.set_content(list_previews(dir).dump(), "application/json");
  });
  svr.Get(R"(/files/(.*))", [&](const httplib::Request& req, httplib::Response& res) {
    serve(file_in(dir, req.matches[1]), res);
  });

  int port = a.port;
  errno = 0;
  bool bound = port == 0 ? (port = svr.bind_to_any_port(kHost)) > 0 : svr.bind_to_port(kHost, port);
  if (!bound) {
    int err = errno;
    if (err == EADDRINUSE)
      fmt::print(stderr,
                 "kiln view: port {} is already in use on {}; pick another with --port N "
                 "(--port 0: any free port)\n",
                 a.port, kHost);
    else
      fmt::print(stderr, "kiln view: cannot listen on {}:{}: {}\n", kHost, a.port,
                 err ? std::strerror(err) : "bind failed");
    return 1;
  }

  size_t n = list_previews(dir).size();
  fmt::print("kiln view: http://{}:{}/ ({} preview{} in {})\n", kHost, port, n, n == 1 ? "" : "s",
             a.dir);
  std::fflush(stdout);

  Listener listener(svr);
  listener.wait(stop_signals);
  listener.stop();
  if (listener.failed()) {
    fmt::print(stderr, "kiln view: the server stopped accepting connections\n");
    return 1;
  }
  return 0;
}

}  // namespace kiln
