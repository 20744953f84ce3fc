#include "baker/serve/bake_service.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <random>

#include <fmt/format.h>

#include "baker/bake/bake.h"
#include "baker/graph/hash.h"
#include "baker/serve/http_files.h"

#ifndef KILN_VERSION
#define KILN_VERSION "0.0.0"
#endif

namespace kiln {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Upper bounds of the bake duration histogram, in seconds.
constexpr double kDurationBounds[] = {0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60, 300};

// The file a JSON submission is saved as inside its job folder.
constexpr const char* kJsonProjectName = "project.kiln.json";

int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// 16 random hex digits: ids that another client cannot guess from its own.
std::string new_id() {
  static std::mutex m;
  static std::mt19937_64 rng{std::random_device{}()};
  std::lock_guard lock(m);
  return fmt::format("{:016x}", rng());
}

std::string iso_time(int64_t ms) {
  if (ms <= 0) return {};
  std::time_t t = ms / 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return fmt::format("{}.{:03}Z", buf, ms % 1000);
}

// Every occurrence of `dir`/ in `s` removed: the server's folders are no
// business of a client, who knows its files by their paths in the upload.
std::string strip_dir(std::string s, const fs::path& dir) {
  const std::string prefix = dir.string() + "/";
  for (size_t at = s.find(prefix); at != std::string::npos; at = s.find(prefix, at))
    s.erase(at, prefix.size());
  return s;
}

json strip_dirs(const json& j, const std::vector<fs::path>& dirs) {
  if (j.is_string()) {
    std::string s = j.get<std::string>();
    for (const fs::path& d : dirs) s = strip_dir(std::move(s), d);
    return s;
  }
  if (j.is_array() || j.is_object()) {
    json out = j;
    for (auto it = out.begin(); it != out.end(); ++it) *it = strip_dirs(*it, dirs);
    return out;
  }
  return j;
}

json diagnostics_json(const Diagnostics& diags, const fs::path& in_dir) {
  json list = json::array();
  for (Diagnostic d : diags.all()) {
    d.file = strip_dir(d.file, in_dir);
    if (d.file == in_dir.string()) d.file.clear();
    d.message = strip_dir(d.message, in_dir);
    json j{{"severity", d.severity == Severity::Error ? "error" : "warning"},
           {"text", d.format()},
           {"file", d.file},
           {"line", d.pos.line},
           {"col", d.pos.col},
           {"pointer", d.pointer},
           {"message", d.message}};
    if (!d.op_id.empty()) j["op"] = d.op_id;
    if (!d.hint.empty()) j["hint"] = d.hint;
    list.push_back(std::move(j));
  }
  return list;
}

json options_json(const BakeRequestOptions& o) {
  return {{"project", o.project},
          {"jobs", o.jobs},
          {"gltf", o.gltf},
          {"preview_draco", o.preview_draco},
          {"preview_quantize", o.preview_quantize},
          {"pack_level", o.pack_level ? json(pack_level_name(*o.pack_level)) : json(nullptr)}};
}

BakeRequestOptions parse_options(const std::string& text) {
  BakeRequestOptions o;
  json j = json::parse(text, nullptr, false);
  if (!j.is_object()) return o;
  o.project = j.value("project", "");
  o.jobs = j.value("jobs", 0);
  o.gltf = j.value("gltf", false);
  o.preview_draco = j.value("preview_draco", false);
  o.preview_quantize = j.value("preview_quantize", false);
  if (j.contains("pack_level") && j["pack_level"].is_string())
    o.pack_level = parse_pack_level(j["pack_level"].get<std::string>());
  return o;
}

// A '/'-separated relative path of plain names, as upload paths are.
bool plain_relative(const std::string& p) {
  if (p.empty() || p.front() == '/' || p.back() == '/' || p.find('\0') != std::string::npos)
    return false;
  size_t start = 0;
  while (true) {
    size_t slash = p.find('/', start);
    std::string part = p.substr(start, slash == std::string::npos ? slash : slash - start);
    if (part.empty() || part == "." || part == "..") return false;
    if (slash == std::string::npos) return true;
    start = slash + 1;
  }
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// The same project content under the same options: the files' paths and
// bytes, the project file and what changes the outputs (not the threads:
// bakes are byte-identical whatever their count).
std::string content_key(const fs::path& in_dir, const std::vector<std::string>& files,
                        const BakeRequestOptions& o) {
  Hasher h;
  h.add(std::string_view("kiln serve bake"));
  h.add(std::string_view(KILN_VERSION));
  h.add(o.project);
  h.add(uint64_t(o.gltf) | uint64_t(o.preview_draco) << 1 | uint64_t(o.preview_quantize) << 2);
  h.add(o.pack_level ? pack_level_name(*o.pack_level) : std::string_view("project"));
  h.add(uint64_t(files.size()));
  for (const std::string& f : files) {
    h.add(f);
    h.add_file((in_dir / f).string());
  }
  return h.finish().hex();
}

void write_bytes(const fs::path& p, std::span<const uint8_t> bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  out.close();
  if (!out) throw std::runtime_error(fmt::format("{}: cannot write", p.string()));
}

std::string join_names(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "'" : ", '") + n + "'";
  return s;
}

}  // namespace

BakeService::BakeService(ServiceOptions opts) : opts_(std::move(opts)) {
  opts_.workers = std::max(1, opts_.workers);
  std::error_code ec;
  fs::create_directories(opts_.data / "jobs", ec);
  if (ec)
    throw std::runtime_error(
        fmt::format("{}: cannot create the data folder: {}", opts_.data.string(), ec.message()));
  // Two servers on one folder would bake each other's jobs and remove each
  // other's outputs as half-made; the lock is released when the process
  // ends, however it ends.
  const fs::path lock = opts_.data / "serve.lock";
  lock_.fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_.fd < 0 || ::flock(lock_.fd, LOCK_EX | LOCK_NB) != 0)
    throw std::runtime_error(
        fmt::format("{}: the data folder is in use by another kiln serve (or cannot be locked)",
                    opts_.data.string()));
  store_ = std::make_unique<JobStore>(opts_.data / "bakes.db");
  caches_ = std::make_unique<BakeCaches>(opts_.cache, [](const std::string& m) {
    fmt::print(stderr, "kiln serve: warning: {}\n", m);
  });
  duration_buckets_.assign(std::size(kDurationBounds), 0);
  recover();
  for (int i = 0; i < opts_.workers; ++i) workers_.emplace_back([this] { worker(); });
}

BakeService::~BakeService() {
  shutdown(0);
}

BakeService::FolderLock::~FolderLock() {
  if (fd >= 0) ::close(fd);
}

fs::path BakeService::job_dir(const std::string& id) const {
  return opts_.data / "jobs" / id;
}

// A job folder holds in/ (the upload), out.tmp/ (a bake under way) and out/
// (the outputs of a done bake, renamed into place whole). Whatever a killed
// server left half-made is removed here, and its unfinished bakes queued
// again in their submission order.
void BakeService::recover() {
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(opts_.data / "jobs", ec)) {
    const std::string name = e.path().filename().string();
    if (ends_with(name, ".tmp") || !store_->get(name)) fs::remove_all(e.path(), ec);
  }
  for (JobRecord r : store_->in_states({JobState::queued, JobState::running})) {
    const fs::path dir = job_dir(r.id);
    fs::remove_all(dir / "out.tmp", ec);
    fs::remove_all(dir / "out", ec);
    if (!fs::is_directory(dir / "in", ec)) {
      r.state = JobState::failed;
      r.finished_ms = now_ms();
      r.message = "its upload is missing from the data folder";
      store_->update(r);
      continue;
    }
    if (r.state == JobState::running) {
      r.state = JobState::queued;
      r.started_ms = 0;
      r.ops_done = 0;
      r.message = "the server stopped while this bake ran; it is baked again";
      store_->update(r);
    }
    queue_.push_back(r.id);
    active_[r.id] = std::make_shared<Active>();
  }
}

SubmitResult BakeService::submit(std::span<const uint8_t> body, bool tar,
                                 const BakeRequestOptions& opts) {
  SubmitResult result;
  auto refuse = [&](int status, std::string message) {
    result.error = ServiceError{status, std::move(message)};
    std::lock_guard lock(metrics_mutex_);
    ++submissions_["refused"];
    return result;
  };
  if (!accepting_) {
    result = refuse(503, "the server is shutting down and takes no more bakes");
    result.error->retry_after = 10;
    return result;
  }
  BakeRequestOptions o = opts;
  if (!tar && !o.project.empty())
    return refuse(400,
                  "project= names the project file inside a tar upload; a JSON body is the "
                  "project itself");
  if (!o.project.empty() && !plain_relative(o.project))
    return refuse(400, fmt::format("project={}: expected a relative path inside the upload, with "
                                   "no '.' or '..' parts",
                                   o.project));

  const std::string id = new_id();
  const fs::path staging = opts_.data / "jobs" / (id + ".tmp");
  const fs::path in = staging / "in";
  // Whatever happens below, a refused submission leaves nothing behind.
  struct Cleanup {
    fs::path dir;
    ~Cleanup() {
      std::error_code ec;
      if (!dir.empty()) fs::remove_all(dir, ec);
    }
  } cleanup{staging};
  std::error_code ec;
  fs::create_directories(in, ec);
  if (ec) return refuse(500, fmt::format("cannot create a job folder: {}", ec.message()));

  std::vector<std::string> files;
  if (tar) {
    try {
      files = unpack_tar(body, in, opts_.upload);
    } catch (const UploadError& e) {
      return refuse(e.status, e.what());
    } catch (const std::exception& e) {  // the server's disk, not the upload
      return refuse(500, fmt::format("cannot unpack the upload: {}", e.what()));
    }
    if (o.project.empty()) {
      std::vector<std::string> top;
      for (const std::string& f : files)
        if (f.find('/') == std::string::npos && ends_with(f, ".kiln.json")) top.push_back(f);
      if (top.empty())
        return refuse(400,
                      "the upload has no *.kiln.json at its top level; name the project "
                      "file with ?project=PATH");
      if (top.size() > 1)
        return refuse(400, fmt::format("the upload has {} project files at its top level ({}); "
                                       "name one with ?project=PATH",
                                       top.size(), join_names(top)));
      o.project = top.front();
    } else if (!std::binary_search(files.begin(), files.end(), o.project)) {
      return refuse(400, fmt::format("project={}: no such file in the upload", o.project));
    }
  } else {
    if (body.size() > opts_.upload.max_bytes)
      return refuse(413, fmt::format("the project is larger than {} bytes (the server's "
                                     "--max-upload)",
                                     opts_.upload.max_bytes));
    write_bytes(in / kJsonProjectName, body);
    files = {kJsonProjectName};
    o.project = kJsonProjectName;
  }

  // Checked now, so that a project with errors is answered at once with
  // them rather than queued to fail.
  LoadOptions load;
  load.root = in;
  load.limits = opts_.limits;
  Diagnostics diags;
  if (!check_project(in / o.project, load, diags)) {
    diags.sort();
    result = refuse(422, fmt::format("{}: the project has errors", o.project));
    result.error->errors = diagnostics_json(diags, in);
    return result;
  }
  const std::string key = content_key(in, files, o);

  std::lock_guard lock(mutex_);
  if (std::optional<JobRecord> same =
          store_->find_key(key, {JobState::queued, JobState::running, JobState::done})) {
    result.id = same->id;
    result.coalesced = true;
    std::lock_guard mlock(metrics_mutex_);
    ++submissions_["coalesced"];
    return result;
  }
  if (queue_.size() >= opts_.max_queued) {
    double mean_s = 1.0;
    {
      std::lock_guard mlock(metrics_mutex_);
      if (duration_count_ > 0) mean_s = duration_sum_s_ / double(duration_count_);
    }
    const double wait = mean_s * double(queue_.size()) / opts_.workers;
    const int retry = int(std::clamp(std::ceil(wait), 1.0, 300.0));
    result = refuse(429, fmt::format("the queue is full ({} bakes waiting, the server's "
                                     "--queue); try again in {} s",
                                     queue_.size(), retry));
    result.error->retry_after = retry;
    return result;
  }
  fs::rename(staging, job_dir(id), ec);
  if (ec) return refuse(500, fmt::format("cannot create a job folder: {}", ec.message()));
  cleanup.dir.clear();
  JobRecord r;
  r.id = id;
  r.key = key;
  r.project = o.project;
  r.options = options_json(o).dump();
  r.created_ms = now_ms();
  r.errors = diagnostics_json(diags, in).dump();  // the check's warnings
  store_->insert(r);
  queue_.push_back(id);
  active_[id] = std::make_shared<Active>();
  wake_.notify_all();  // shutdown() waits on it too
  result.id = id;
  std::lock_guard mlock(metrics_mutex_);
  ++submissions_["created"];
  return result;
}

void BakeService::worker() {
  while (true) {
    std::string id;
    std::shared_ptr<Active> active;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      id = queue_.front();
      queue_.pop_front();
      active = active_.at(id);
      // Marked running under the lock, so that a cancel sees either a
      // queued bake in the queue or a running one with a flag to set.
      std::optional<JobRecord> r = store_->get(id);
      r->state = JobState::running;
      r->started_ms = now_ms();
      r->message.clear();
      store_->update(*r);
      ++running_;
    }
    try {
      run(id, *active);
    } catch (const std::exception& e) {
      // The records could not be written (a full disk, say): the server
      // keeps serving, and the bake is failed if its record can be.
      fmt::print(stderr, "kiln serve: bake {}: {}\n", id, e.what());
      try {
        if (std::optional<JobRecord> r = store_->get(id)) {
          r->state = JobState::failed;
          r->finished_ms = now_ms();
          r->message = std::string("internal error: ") + e.what();
          store_->update(*r);
        }
      } catch (const std::exception&) {
      }
    }
    std::lock_guard lock(mutex_);
    --running_;
    active_.erase(id);
    wake_.notify_all();
  }
}

void BakeService::run(const std::string& id, Active& active) {
  const fs::path dir = job_dir(id);
  const fs::path in = dir / "in";
  const fs::path tmp = dir / "out.tmp";
  JobRecord r = *store_->get(id);
  const BakeRequestOptions o = parse_options(r.options);
  std::error_code ec;
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp, ec);

  BakeOptions bo;
  bo.out_dir = tmp;
  bo.load.root = in;
  bo.load.limits = opts_.limits;
  int threads = opts_.bake_threads > 0
                    ? opts_.bake_threads
                    : std::max(1, int(std::thread::hardware_concurrency()) / opts_.workers);
  if (o.jobs > 0) threads = std::min(threads, o.jobs);
  bo.threads = threads;
  bo.gltf_files = o.gltf;
  bo.preview.draco = o.preview_draco;
  bo.preview.quantize = o.preview_quantize;
  bo.pack_level = o.pack_level;
  bo.cache = caches_->results();
  bo.store = caches_->store();
  bo.cancel = &active.cancel;
  bo.on_progress = [&](const BakeProgress& e) {
    active.done = e.done;
    active.total = e.total;
  };

  Diagnostics diags;
  BakeReport report;
  auto t0 = std::chrono::steady_clock::now();
  try {
    report = bake_project(in / r.project, bo, diags);
  } catch (const std::exception& e) {
    diags.file_error((in / r.project).string(), e.what());
    report.ok = false;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  diags.sort();

  if (report.ok) {
    fs::rename(tmp, dir / "out", ec);
    if (ec) {
      report.ok = false;
      diags.file_error((in / r.project).string(),
                       "cannot move the outputs into place: " + ec.message());
    }
  }
  if (!report.ok) fs::remove_all(tmp, ec);
  r.ops_done = active.done;
  r.ops_total = active.total;
  r.errors = diagnostics_json(diags, in).dump();
  if (report.cancelled && !active.user_cancelled) {
    // A server shutdown: the bake is the next server's to finish.
    r.state = JobState::queued;
    r.started_ms = 0;
    r.ops_done = 0;
    r.message = "interrupted by a server shutdown; baked again when the server next starts";
    store_->update(r);
    return;
  }
  r.finished_ms = now_ms();
  if (report.ok) {
    r.state = JobState::done;
    r.ops_done = r.ops_total;
    r.message.clear();
  } else if (report.cancelled) {
    r.state = JobState::cancelled;
    r.message = "cancelled by DELETE /v1/bakes/" + id;
  } else {
    r.state = JobState::failed;
    const size_t n = diags.error_count();
    r.message = fmt::format("{} error{}; nothing written", n, n == 1 ? "" : "s");
  }
  if (report.ok || !report.cancelled)
    r.report = strip_dirs(report_json({report}, seconds * 1000.0), {in, tmp}).dump();
  store_->update(r);

  std::lock_guard lock(metrics_mutex_);
  for (const OpReport& op : report.ops) ++(op.cached ? ops_cached_ : ops_run_);
  if (!report.cancelled) {
    ++duration_count_;
    duration_sum_s_ += seconds;
    for (size_t i = 0; i < std::size(kDurationBounds); ++i)
      if (seconds <= kDurationBounds[i]) ++duration_buckets_[i];
  }
}

json BakeService::record_json(const JobRecord& r) const {
  json j{{"id", r.id},
         {"state", job_state_name(r.state)},
         {"project", r.project},
         {"options", json::parse(r.options, nullptr, false)},
         {"created", iso_time(r.created_ms)},
         {"progress", {{"done", r.ops_done}, {"total", r.ops_total}}}};
  if (r.started_ms) j["started"] = iso_time(r.started_ms);
  if (r.finished_ms) j["finished"] = iso_time(r.finished_ms);
  if (!r.message.empty()) j["message"] = r.message;
  json errors = json::array(), warnings = json::array();
  json diags = json::parse(r.errors, nullptr, false);
  if (!diags.is_array()) diags = json::array();  // a record written by no kiln
  for (const json& d : diags)
    (d.is_object() && d.value("severity", "") == "error" ? errors : warnings).push_back(d);
  j["errors"] = errors;
  j["warnings"] = warnings;
  if (!r.report.empty()) j["report"] = json::parse(r.report, nullptr, false);
  if (r.state == JobState::done) {
    json files = json::array();
    std::vector<std::pair<std::string, uintmax_t>> found;
    std::error_code ec;
    for (const fs::directory_entry& e : fs::directory_iterator(job_dir(r.id) / "out", ec))
      if (e.is_regular_file(ec)) found.emplace_back(e.path().filename().string(), e.file_size(ec));
    std::sort(found.begin(), found.end());
    for (const auto& [name, bytes] : found)
      files.push_back({{"name", name},
                       {"bytes", bytes},
                       {"url", fmt::format("/v1/bakes/{}/files/{}", r.id, name)}});
    j["files"] = files;
  }
  return j;
}

std::optional<json> BakeService::describe(const std::string& id) const {
  std::optional<JobRecord> r;
  {
    std::lock_guard lock(mutex_);
    r = store_->get(id);
    if (!r) return std::nullopt;
    auto it = active_.find(id);
    if (r->state == JobState::running && it != active_.end()) {
      r->ops_done = it->second->done;
      r->ops_total = it->second->total;
    }
  }
  json j = record_json(*r);
  // Once every op has run, a bake still encodes and writes its outputs,
  // which for big textures takes a while: said, so that 40 of 40 ops done
  // does not look like a stuck bake.
  if (r->state == JobState::running)
    j["progress"]["phase"] = r->ops_total > 0 && r->ops_done == r->ops_total ? "outputs" : "ops";
  if (r->state == JobState::running || r->state == JobState::queued) {
    std::lock_guard lock(mutex_);
    auto it = active_.find(id);
    if (it != active_.end() && it->second->user_cancelled) j["cancelling"] = true;
    if (r->state == JobState::queued) {
      auto at = std::find(queue_.begin(), queue_.end(), id);
      if (at != queue_.end()) j["queue_position"] = size_t(at - queue_.begin()) + 1;
    }
  }
  return j;
}

json BakeService::list(size_t limit, int64_t before_seq) const {
  json bakes = json::array();
  std::vector<JobRecord> records = store_->list(limit, before_seq);
  for (const JobRecord& r : records) {
    json j{{"id", r.id},
           {"state", job_state_name(r.state)},
           {"project", r.project},
           {"created", iso_time(r.created_ms)},
           {"url", "/v1/bakes/" + r.id}};
    if (r.finished_ms) j["finished"] = iso_time(r.finished_ms);
    bakes.push_back(std::move(j));
  }
  json out{{"bakes", bakes}};
  if (records.size() == limit && !records.empty()) out["next_before"] = records.back().seq;
  return out;
}

std::variant<std::pair<int, json>, ServiceError> BakeService::cancel(const std::string& id) {
  std::unique_lock lock(mutex_);
  std::optional<JobRecord> r = store_->get(id);
  if (!r) return ServiceError{404, fmt::format("no bake '{}'", id)};
  if (r->state == JobState::queued) {
    queue_.erase(std::remove(queue_.begin(), queue_.end(), id), queue_.end());
    active_.erase(id);
    r->state = JobState::cancelled;
    r->finished_ms = now_ms();
    r->message = "cancelled by DELETE /v1/bakes/" + id + " before it started";
    store_->update(*r);
    lock.unlock();
    return std::pair{200, record_json(*r)};
  }
  if (r->state == JobState::running) {
    auto it = active_.find(id);
    if (it != active_.end()) {
      it->second->user_cancelled = true;
      it->second->cancel = true;
    }
    lock.unlock();
    json j = record_json(*r);
    j["cancelling"] = true;
    return std::pair{202, j};
  }
  return ServiceError{409, fmt::format("bake '{}' is {}; only a queued or running bake can be "
                                       "cancelled",
                                       id, job_state_name(r->state))};
}

std::variant<fs::path, ServiceError> BakeService::output(const std::string& id,
                                                         const std::string& name) const {
  std::optional<JobRecord> r = store_->get(id);
  if (!r) return ServiceError{404, fmt::format("no bake '{}'", id)};
  if (r->state != JobState::done)
    return ServiceError{409, fmt::format("bake '{}' is {}; its files are served once it is done",
                                         id, job_state_name(r->state))};
  // Output names are plain file names (bake checks them); anything else,
  // and links, are not among a bake's outputs.
  std::optional<fs::path> p = file_in(job_dir(id) / "out", name);
  if (!p) return ServiceError{404, fmt::format("bake '{}' has no file '{}'", id, name)};
  return *p;
}

json BakeService::health() const {
  std::lock_guard lock(mutex_);
  return {{"status", accepting_ ? "ok" : "stopping"},
          {"version", KILN_VERSION},
          {"queued", queue_.size()},
          {"running", running_},
          {"workers", opts_.workers}};
}

std::string BakeService::metrics() const {
  std::string m;
  size_t queued = 0, running = 0;
  {
    std::lock_guard lock(mutex_);
    queued = queue_.size();
    running = running_;
  }
  m += "# HELP kiln_serve_queue_length Bakes waiting for a worker.\n"
       "# TYPE kiln_serve_queue_length gauge\n";
  m += fmt::format("kiln_serve_queue_length {}\n", queued);
  m += "# HELP kiln_serve_running Bakes being baked now.\n# TYPE kiln_serve_running gauge\n";
  m += fmt::format("kiln_serve_running {}\n", running);
  m += "# HELP kiln_serve_workers Bakes that may run at once.\n# TYPE kiln_serve_workers gauge\n";
  m += fmt::format("kiln_serve_workers {}\n", opts_.workers);
  m += "# HELP kiln_serve_bakes Recorded bakes by state.\n# TYPE kiln_serve_bakes gauge\n";
  for (const auto& [state, n] : store_->count_by_state())
    m += fmt::format("kiln_serve_bakes{{state=\"{}\"}} {}\n", job_state_name(state), n);

  std::lock_guard lock(metrics_mutex_);
  m += "# HELP kiln_serve_submissions_total Submissions by outcome.\n"
       "# TYPE kiln_serve_submissions_total counter\n";
  for (const char* outcome : {"created", "coalesced", "refused"}) {
    auto it = submissions_.find(outcome);
    m += fmt::format("kiln_serve_submissions_total{{outcome=\"{}\"}} {}\n", outcome,
                     it == submissions_.end() ? 0 : it->second);
  }
  m += "# HELP kiln_serve_ops_total Ops of finished bakes, loaded from the cache or run.\n"
       "# TYPE kiln_serve_ops_total counter\n";
  m += fmt::format("kiln_serve_ops_total{{result=\"cached\"}} {}\n", ops_cached_);
  m += fmt::format("kiln_serve_ops_total{{result=\"run\"}} {}\n", ops_run_);
  const uint64_t ops = ops_cached_ + ops_run_;
  m += "# HELP kiln_serve_op_cache_hit_ratio Share of ops loaded from the cache (0 before any).\n"
       "# TYPE kiln_serve_op_cache_hit_ratio gauge\n";
  m += fmt::format("kiln_serve_op_cache_hit_ratio {}\n",
                   ops ? double(ops_cached_) / double(ops) : 0.0);
  m += "# HELP kiln_serve_bake_duration_seconds Time of finished bakes, done or failed.\n"
       "# TYPE kiln_serve_bake_duration_seconds histogram\n";
  for (size_t i = 0; i < std::size(kDurationBounds); ++i)
    m += fmt::format("kiln_serve_bake_duration_seconds_bucket{{le=\"{}\"}} {}\n",
                     kDurationBounds[i], duration_buckets_[i]);
  m += fmt::format("kiln_serve_bake_duration_seconds_bucket{{le=\"+Inf\"}} {}\n", duration_count_);
  m += fmt::format("kiln_serve_bake_duration_seconds_sum {}\n", duration_sum_s_);
  m += fmt::format("kiln_serve_bake_duration_seconds_count {}\n", duration_count_);
  return m;
}

void BakeService::stop_accepting() {
  accepting_ = false;
}

void BakeService::shutdown(double timeout_s) {
  stop_accepting();
  std::unique_lock lock(mutex_);
  stopping_ = true;
  wake_.notify_all();
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(int64_t(std::max(0.0, timeout_s) * 1000.0));
  wake_.wait_until(lock, deadline, [&] { return running_ == 0; });
  for (auto& [id, active] : active_) active->cancel = true;
  lock.unlock();
  for (std::thread& t : workers_)
    if (t.joinable()) t.join();
  workers_.clear();
}

}  // namespace kiln
