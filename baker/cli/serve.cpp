#include "baker/cli/serve.h"

#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <httplib.h>

#include "baker/cache/local_cache.h"
#include "baker/cli/http_listening.h"
#include "baker/serve/bake_service.h"
#include "baker/serve/http_api.h"

namespace kiln {

namespace fs = std::filesystem;

namespace {

struct ListenAddress {
  std::string host;
  int port = 0;
};

// "HOST:PORT" or "[IPV6]:PORT".
std::optional<ListenAddress> parse_listen(const std::string& s, std::string& why) {
  ListenAddress a;
  size_t colon = s.rfind(':');
  if (colon == std::string::npos) {
    why = "expected HOST:PORT, e.g. 127.0.0.1:8765";
    return std::nullopt;
  }
  a.host = s.substr(0, colon);
  if (a.host.size() >= 2 && a.host.front() == '[' && a.host.back() == ']')
    a.host = a.host.substr(1, a.host.size() - 2);
  const std::string port = s.substr(colon + 1);
  if (a.host.empty() || port.empty() || port.size() > 5 ||
      port.find_first_not_of("0123456789") != std::string::npos || std::stoi(port) > 65535) {
    why = "expected HOST:PORT with a port from 0 to 65535, e.g. 127.0.0.1:8765";
    return std::nullopt;
  }
  a.port = std::stoi(port);
  return a;
}

bool is_loopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

fs::path default_data_dir() {
  const char* xdg = std::getenv("XDG_STATE_HOME");
  if (xdg && *xdg && fs::path(xdg).is_absolute()) return fs::path(xdg) / "kiln" / "serve";
  const char* home = std::getenv("HOME");
  if (home && *home) return fs::path(home) / ".local" / "state" / "kiln" / "serve";
  return "kiln-serve";
}

// The token is the file's first line, without surrounding white space.
std::optional<std::string> read_token(const std::string& file, std::string& why) {
  std::ifstream in(file);
  if (!in) {
    why = fmt::format("--token-file {}: cannot read it", file);
    return std::nullopt;
  }
  std::string line;
  std::getline(in, line);
  const size_t a = line.find_first_not_of(" \t\r\n");
  const size_t b = line.find_last_not_of(" \t\r\n");
  if (a == std::string::npos) {
    why = fmt::format("--token-file {}: the file is empty; put the token on its first line", file);
    return std::nullopt;
  }
  return line.substr(a, b - a + 1);
}

uint64_t physical_memory() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? uint64_t(pages) * uint64_t(page) : 0;
}

}  // namespace

CLI::App* add_serve_command(CLI::App& app, ServeArgs& a) {
  CLI::App* cmd = app.add_subcommand(
      "serve", "Bake projects sent over HTTP: a queue for build farms and tools (docs/serve.md)");
  cmd->add_option("--listen", a.listen,
                  "Address to listen on, HOST:PORT (port 0: any free port); another address "
                  "than loopback needs --token-file")
      ->capture_default_str();
  cmd->add_option("--workers", a.workers, "Bakes that run at once")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  cmd->add_option("--data", a.data,
                  "Folder of the bake records and outputs (default: $XDG_STATE_HOME/kiln/serve, "
                  "else ~/.local/state/kiln/serve)")
      ->type_name("DIR");
  cmd->add_option("--token-file", a.token_file,
                  "Ask every request for 'Authorization: Bearer TOKEN', the file's first line")
      ->type_name("FILE");
  cmd->add_option("--queue", a.queue, "Bakes that may wait; beyond, submissions get 429")
      ->capture_default_str()
      ->check(CLI::Range(size_t(1), size_t(1'000'000)));
  cmd->add_option("--max-upload", a.max_upload,
                  "Largest request body, and the most its tar may unpack to, e.g. 64M")
      ->capture_default_str()
      ->type_name("BYTES")
      ->check([](const std::string& s) -> std::string {
        auto n = parse_byte_size(s);
        if (!n || *n == 0) return "expected a positive size such as 64M or 1G, found " + s;
        return {};
      });
  cmd->add_option("--max-upload-entries", a.max_upload_entries,
                  "Most files and folders a tar may hold")
      ->capture_default_str()
      ->check(CLI::Range(size_t(1), size_t(10'000'000)));
  add_cache_options(cmd, a.cache);
  cmd->add_option("--bake-threads", a.bake_threads,
                  "Threads of one bake (default: the cores shared among the workers); a "
                  "submission's jobs= may ask for fewer")
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--shutdown-timeout", a.shutdown_timeout,
                  "Seconds a SIGTERM waits for running bakes before interrupting them")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 86400.0));
  add_limit_options(cmd, a.input);
  return cmd;
}

int run_serve(const ServeArgs& a) {
  std::string why;
  std::optional<ListenAddress> addr = parse_listen(a.listen, why);
  if (!addr) {
    fmt::print(stderr, "kiln serve: --listen {}: {}\n", a.listen, why);
    return 2;
  }
  ApiOptions api;
  if (!a.token_file.empty()) {
    std::optional<std::string> token = read_token(a.token_file, why);
    if (!token) {
      fmt::print(stderr, "kiln serve: {}\n", why);
      return 2;
    }
    api.token = *token;
  } else if (!is_loopback(addr->host)) {
    fmt::print(stderr,
               "kiln serve: --listen {}: anyone who can reach this address could bake on this "
               "machine; give --token-file FILE so that only holders of the token can\n",
               a.listen);
    return 2;
  }

  ServiceOptions so;
  so.data = a.data.empty() ? default_data_dir() : fs::path(a.data);
  so.cache = cache_settings(a.cache);
  so.workers = a.workers;
  so.max_queued = a.queue;
  so.bake_threads = a.bake_threads;
  so.upload.max_bytes = parse_byte_size(a.max_upload).value_or(64ull << 20);
  so.upload.max_entries = a.max_upload_entries;
  so.limits = load_options(a.input).limits;
  // Each worker's bake gets its share of the memory a single bake would.
  if (so.limits.max_memory == 0) so.limits.max_memory = physical_memory() / 2 / uint64_t(a.workers);
  api.max_body = so.upload.max_bytes;

  // Before any thread starts (the service's workers are threads).
  const sigset_t stop_signals = block_stop_signals();

  std::unique_ptr<BakeService> service;
  try {
    service = std::make_unique<BakeService>(so);
  } catch (const std::exception& e) {
    fmt::print(stderr, "kiln serve: {}\n", e.what());
    return 1;
  }

  httplib::Server svr;
  svr.set_socket_options(reuse_address_only);
  svr.new_task_queue = [] { return new httplib::ThreadPool(16); };
  svr.set_keep_alive_timeout(2);
  add_api_routes(svr, *service, api);

  int port = addr->port;
  errno = 0;
  const bool bound = port == 0 ? (port = svr.bind_to_any_port(addr->host)) > 0
                               : svr.bind_to_port(addr->host, port);
  if (!bound) {
    const int err = errno;
    fmt::print(stderr, "kiln serve: cannot listen on {}: {}\n", a.listen,
               err == EADDRINUSE ? "the port is already in use"
               : err             ? std::strerror(err)
                                 : "bind failed");
    return 1;
  }
  const bool v6 = addr->host.find(':') != std::string::npos;
  fmt::print("kiln serve: listening on http://{}{}{}:{}/ ({} worker{}, data in {})\n",
             v6 ? "[" : "", addr->host, v6 ? "]" : "", port, a.workers, a.workers == 1 ? "" : "s",
             so.data.string());
  std::fflush(stdout);

  Listener listener(svr);
  const int sig = listener.wait(stop_signals);
  // Clients may still poll and download while the running bakes finish;
  // only new bakes are refused.
  service->stop_accepting();
  fmt::print(stderr, "kiln serve: {}: taking no more bakes; waiting up to {} s for running ones\n",
             sig == SIGINT ? "SIGINT" : "SIGTERM", a.shutdown_timeout);
  service->shutdown(a.shutdown_timeout);
  listener.stop();
  service.reset();
  if (listener.failed()) {
    fmt::print(stderr, "kiln serve: the server stopped accepting connections\n");
    return 1;
  }
  fmt::print(stderr, "kiln serve: stopped\n");
  return 0;
}

}  // namespace kiln
