#include "baker/cli/watch.h"

#include <poll.h>
#include <sys/inotify.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>

#include <fmt/format.h>

#include "baker/bake/bake.h"
#include "baker/cache/local_cache.h"
#include "baker/cache/result_store.h"
#include "baker/cli/pack_level_option.h"
#include "baker/cli/stop_signals.h"
#include "formats/io/atomic_file.h"

namespace kiln {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

// One save often touches a file several times (truncate and write, or write
// a temporary file and rename it), and a checkout touches many files: the
// bake waits until this long has passed without another change.
constexpr std::chrono::milliseconds kQuietPeriod{150};

// Directories are watched rather than files, since an editor that saves by
// renaming a new file over the old one replaces the inode a file watch holds.
constexpr uint32_t kDirMask = IN_CLOSE_WRITE | IN_MOVED_TO | IN_MOVED_FROM | IN_CREATE | IN_DELETE |
                              IN_DELETE_SELF | IN_MOVE_SELF | IN_ONLYDIR;

// `p` relative to the working directory when it lies below it, else as is.
std::string shown(const fs::path& p) {
  std::error_code ec;
  const fs::path cwd = fs::current_path(ec);
  if (!ec) {
    const fs::path rel = p.lexically_relative(cwd);
    if (!rel.empty() && *rel.begin() != "..") return rel.string();
  }
  return p.string();
}

// "a, b, c" with at most `max` items, then "and N more".
std::string list_capped(const std::vector<std::string>& items, size_t max = 8) {
  std::string out;
  for (size_t i = 0; i < items.size() && i < max; ++i) out += (i ? ", " : "") + items[i];
  if (items.size() > max) out += fmt::format(", and {} more", items.size() - max);
  return out;
}

const char* plural(size_t n) {
  return n == 1 ? "" : "s";
}

// The directories holding the watched files, on one inotify descriptor.
class DirWatcher {
 public:
  explicit DirWatcher(int fd) : fd_(fd) {}

  // Watches `files` from now on, in place of the previous set. A file whose
  // directory does not exist is watched through its nearest existing
  // ancestor, so that creating the directory counts as a change. Returns how
  // many files are watched; those that cannot be are named on stderr.
  size_t set(const std::vector<fs::path>& files) {
    std::map<fs::path, std::map<std::string, std::vector<fs::path>>> wanted;
    for (const fs::path& f : files) {
      fs::path dir = f.parent_path();
      std::string name = f.filename().string();
      std::error_code ec;
      while (!fs::is_directory(dir, ec) && dir.has_relative_path()) {
        name = dir.filename().string();
        dir = dir.parent_path();
      }
      wanted[dir][name].push_back(f);
    }
    std::map<int, Dir> next;
    size_t count = 0;
    for (auto& [dir, names] : wanted) {
      const int wd = inotify_add_watch(fd_, dir.c_str(), kDirMask);
      if (wd < 0) {
        std::vector<std::string> lost;
        for (const auto& [name, fs_of_name] : names)
          for (const fs::path& f : fs_of_name) lost.push_back(shown(f));
        fmt::print(stderr, "kiln: warning: cannot watch {}: {}; not watching {}\n", shown(dir),
                   std::strerror(errno), list_capped(lost));
        continue;
      }
      Dir& d = next[wd];
      d.path = dir;
      for (auto& [name, fs_of_name] : names) {
        count += fs_of_name.size();
        auto& slot = d.names[name];
        slot.insert(slot.end(), fs_of_name.begin(), fs_of_name.end());
      }
    }
    for (const auto& [wd, d] : dirs_)
      if (!next.count(wd)) inotify_rm_watch(fd_, wd);
    dirs_ = std::move(next);
    return count;
  }

  // Reads every pending event, adding the watched files they concern to
  // `changed`. Returns whether any event concerned a watched file.
  bool read(std::set<fs::path>& changed) {
    alignas(inotify_event) char buf[64 * 1024];
    bool any = false;
    for (;;) {
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && errno == EAGAIN) return any;
      if (n <= 0)
        throw std::runtime_error(std::string("reading inotify events: ") +
                                 std::strerror(n < 0 ? errno : EIO));
      for (ssize_t at = 0; at < n;) {
        const auto* e = reinterpret_cast<const inotify_event*>(buf + at);
        at += ssize_t(sizeof(inotify_event) + e->len);
        any = on_event(*e, changed) || any;
      }
    }
  }

 private:
  struct Dir {
    fs::path path;
    std::map<std::string, std::vector<fs::path>> names;  // entry name -> files behind it
  };

  static void add_all(const Dir& d, std::set<fs::path>& changed) {
    for (const auto& [name, files] : d.names) changed.insert(files.begin(), files.end());
  }

  bool on_event(const inotify_event& e, std::set<fs::path>& changed) {
    if (e.mask & IN_Q_OVERFLOW) {
      // Events were lost: anything may have changed.
      for (const auto& [wd, d] : dirs_) add_all(d, changed);
      return !dirs_.empty();
    }
    auto it = dirs_.find(e.wd);
    if (it == dirs_.end()) return false;
    if (e.mask & (IN_DELETE_SELF | IN_MOVE_SELF | IN_UNMOUNT)) {
      // Its files are gone from where the project names them; the bake this
      // triggers reports them missing, and the next set() watches the nearest
      // directory that still exists for them to come back.
      fmt::print(stderr, "kiln: warning: {} was removed or moved; watching what remains\n",
                 shown(it->second.path));
      add_all(it->second, changed);
      if (!(e.mask & IN_DELETE_SELF)) inotify_rm_watch(fd_, e.wd);
      dirs_.erase(it);
      return true;
    }
    if (e.mask & IN_IGNORED) {
      dirs_.erase(it);
      return false;
    }
    if (e.len == 0) return false;
    auto named = it->second.names.find(e.name);
    if (named == it->second.names.end()) return false;
    changed.insert(named->second.begin(), named->second.end());
    return true;
  }

  int fd_;
  std::map<int, Dir> dirs_;  // by watch descriptor
};

class Watcher {
 public:
  explicit Watcher(const WatchArgs& a) : a_(a) {
    if (!a.no_cache) {
      auto warn = [](const std::string& m) { fmt::print(stderr, "kiln: warning: {}\n", m); };
      cache_ = std::make_unique<LocalCache>(
          a.cache_dir.empty() ? default_cache_dir() : fs::path(a.cache_dir), kDefaultCacheMaxBytes,
          warn);
      results_ = std::make_unique<StoredResults>(*cache_, false, warn);
    }
  }

  // Watches the files the project reads now, then bakes it. The watches are
  // in place before the bake reads anything, so a save during the bake
  // brings another one.
  void bake(DirWatcher& dirs, const std::atomic<bool>& cancel) {
    Diagnostics load_diags;  // the bake reports the same problems
    const std::vector<fs::path> files = watched_files(
        load_project(a_.project, load_diags, load_options(a_.input)), Registry::global());
    const size_t watched = dirs.set(files);
    size_t missing = 0;
    for (const fs::path& f : files) {
      std::error_code ec;
      missing += !fs::exists(f, ec);
    }

    BakeOptions o;
    o.out_dir = a_.out_dir;
    o.threads = a_.threads;
    o.load = load_options(a_.input);
    o.gltf_files = a_.gltf;
    o.preview.draco = a_.preview_draco;
    o.preview.quantize = a_.preview_quantize;
    o.pack_level = a_.pack_level;
    o.cache = results_.get();
    o.store = cache_.get();
    o.cancel = &cancel;
    Diagnostics d;
    BakeReport r;
    try {
      r = bake_project(a_.project, o, d);
    } catch (const std::exception& e) {
      // Whatever went wrong may be fixed by the next save.
      d.file_error(a_.project, e.what());
      r.ok = false;
    }
    d.sort();
    for (const Diagnostic& x : d.all()) fmt::print(stderr, "{}\n", x.format());
    if (r.ok)
      print_result(r);
    else
      fmt::print(stderr, "kiln: {} failed ({} error{}); the files in {} are left as they were\n",
                 a_.project, d.error_count(), plural(d.error_count()), a_.out_dir);
    if (r.ok && !a_.report.empty()) {
      try {
        write_file_atomic(a_.report, report_json({r}, r.ms).dump(2) + "\n");
      } catch (const std::exception& e) {
        fmt::print(stderr, "kiln: error: {}\n", e.what());
      }
    }
    fmt::print(stderr, "kiln: watching {} file{}{}; Ctrl-C to stop\n", watched, plural(watched),
               missing ? fmt::format(" ({} not there yet)", missing) : "");
  }

 private:
  void print_result(const BakeReport& r) {
    std::vector<std::string> ran, wrote;
    for (const OpReport& op : r.ops)
      if (!op.cached) ran.push_back(op.id);
    size_t files = 0;
    auto note = [&](const FileReport& f) {
      ++files;
      if (f.written) wrote.push_back(f.path.lexically_proximate(a_.out_dir).string());
    };
    note(r.pack);
    for (const ExportReport& e : r.exports)
      for (const FileReport& f : e.files) note(f);
    for (const FileReport& f : r.scene) note(f);
    const size_t cached = r.ops.size() - ran.size();
    fmt::print(
        stderr,
        "kiln: baked {}: ran {} op{}{}, {} cached; wrote {} of {} file{} in {}{}; {:.0f} ms\n",
        r.project, ran.size(), plural(ran.size()), ran.empty() ? "" : " (" + list_capped(ran) + ")",
        cached, wrote.size(), files, plural(files), a_.out_dir,
        wrote.empty() ? "" : " (" + list_capped(wrote) + ")", r.ms);
  }

  const WatchArgs& a_;
  std::unique_ptr<LocalCache> cache_;
  std::unique_ptr<StoredResults> results_;
};

}  // namespace

std::vector<fs::path> watched_files(const Project& project, const Registry& registry) {
  std::vector<fs::path> files = project.sources;
  for (const OpDecl& op : project.ops) {
    const OpSpec* spec = registry.find(op.op);
    if (!spec || op.doc >= project.doc_dirs.size()) continue;
    for (const ParamSpec& ps : spec->params) {
      if (ps.type != ParamType::File) continue;
      const nlohmann::json& v = op.params.contains(ps.name) ? op.params[ps.name] : ps.default_value;
      if (!v.is_string()) continue;
      // A file the scope refuses is an error of the bake, not a file to watch.
      try {
        files.push_back(project.scope.resolve(project.doc_dirs[op.doc], v.get<std::string>()));
      } catch (const PathError&) {
      }
    }
  }
  std::sort(files.begin(), files.end());
  files.erase(std::unique(files.begin(), files.end()), files.end());
  return files;
}

CLI::App* add_watch_command(CLI::App& app, WatchArgs& a) {
  CLI::App* cmd = app.add_subcommand(
      "watch",
      "Bake a project, then bake it again whenever it or a file it includes or imports is saved");
  cmd->add_option("project", a.project, "Project file (*.kiln.json)")->required();
  cmd->add_option("-o,--out", a.out_dir, "Output directory")->capture_default_str();
  cmd->add_option("-j,--jobs", a.threads, "Worker threads (default: all cores)")
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--report", a.report, "After each successful bake, write its JSON report");
  cmd->add_flag("--gltf", a.gltf, "Also write each preview as .gltf with its .bin and PNG files");
  cmd->add_flag("--preview-draco", a.preview_draco,
                "Compress preview triangles with KHR_draco_mesh_compression");
  cmd->add_flag("--preview-quantize", a.preview_quantize,
                "Store preview attributes as integers (KHR_mesh_quantization)");
  add_pack_level_option(cmd, a.pack_level);
  cmd->add_flag("--no-cache", a.no_cache,
                "Compute every op on every bake; neither read nor fill the result cache");
  cmd->add_option("--cache-dir", a.cache_dir,
                  "Result cache directory (default: as kiln bake); unused with --no-cache");
  add_input_options(cmd, a.input);
  return cmd;
}

int run_watch(const WatchArgs& a) {
  StopSignals stop;
  const int fd = inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
  if (fd < 0) {
    fmt::print(stderr, "kiln: error: cannot watch files (inotify): {}\n", std::strerror(errno));
    return 1;
  }
  DirWatcher dirs(fd);
  Watcher watcher(a);
  watcher.bake(dirs, stop.requested());

  std::set<fs::path> changed;
  bool pending = false;  // a change waits for the quiet period to pass
  Clock::time_point bake_at = Clock::now();
  while (!stop.requested()) {
    pollfd fds[2] = {{fd, POLLIN, 0}, {stop.fd(), POLLIN, 0}};
    int timeout = -1;
    if (pending)
      timeout = int(std::max<int64_t>(
          0, std::chrono::ceil<std::chrono::milliseconds>(bake_at - Clock::now()).count()));
    if (::poll(fds, 2, timeout) < 0) {
      if (errno == EINTR) continue;
      fmt::print(stderr, "kiln: error: waiting for changes: {}\n", std::strerror(errno));
      ::close(fd);
      return 1;
    }
    if (fds[1].revents) break;
    if ((fds[0].revents & POLLIN) && dirs.read(changed)) {
      pending = true;
      bake_at = Clock::now() + kQuietPeriod;
    }
    if (pending && Clock::now() >= bake_at) {
      std::vector<std::string> names;
      for (const fs::path& f : changed) names.push_back(shown(f));
      fmt::print(stderr, "kiln: {} changed\n", list_capped(names));
      changed.clear();
      pending = false;
      watcher.bake(dirs, stop.requested());
    }
  }
  ::close(fd);
  fmt::print(stderr, "kiln: stopped\n");
  return 0;
}

}  // namespace kiln
