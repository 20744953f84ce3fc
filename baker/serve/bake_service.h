// The bake queue behind `kiln serve`: submissions are unpacked into a job
// folder, checked, recorded and baked by a fixed number of workers; records
// and outputs live in the data folder and outlast the process.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <utility>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "baker/cache/bake_caches.h"
#include "baker/serve/job_store.h"
#include "baker/serve/upload.h"
#include "formats/io/limits.h"
#include "formats/pack/pack_level.h"

namespace kiln {

struct ServiceOptions {
  std::filesystem::path data;  // records (bakes.db), job folders (jobs/)
  // Op results and outputs, shared with `kiln bake`; none unless enabled.
  CacheSettings cache = no_cache();
  int workers = 1;         // bakes running at once
  size_t max_queued = 64;  // bakes waiting; a submission beyond is refused (429)
  int bake_threads = 0;    // threads per bake; 0: the cores shared among the workers
  UploadLimits upload;     // the unpacked size of a submission, and its entries
  Limits limits;           // the caps every project is baked under
};

// What a submission asks for besides the project (the query of POST /v1/bakes).
struct BakeRequestOptions {
  std::string project;  // project file inside a tar; empty: the only top-level *.kiln.json
  int jobs = 0;         // threads for this bake; 0: the server's
  bool gltf = false;    // also .gltf files beside each .glb
  bool preview_draco = false;
  bool preview_quantize = false;
  std::optional<PackLevel> pack_level;  // pack_level=; empty: the project's, else default
};

// A refusal: the HTTP status, a one-line message and, for a project with
// errors, its diagnostics (as job_errors_json writes them).
struct ServiceError {
  int status = 400;
  std::string message;
  nlohmann::json errors = nlohmann::json::array();
  int retry_after = 0;  // seconds, for 429 and 503
};

struct SubmitResult {
  std::optional<ServiceError> error;
  std::string id;          // the bake's id (a new one, or the one it joined)
  bool coalesced = false;  // an equal bake was queued, running or done
};

class BakeService {
 public:
  // Opens (or creates) the data folder and its records, requeues the bakes
  // a previous server left queued or running, and starts the workers.
  // Throws StoreError or std::runtime_error naming the folder, also when
  // another BakeService (in any process) has it open.
  explicit BakeService(ServiceOptions opts);
  // Stops the workers as shutdown(0) does.
  ~BakeService();
  BakeService(const BakeService&) = delete;
  BakeService& operator=(const BakeService&) = delete;

  // A project as one JSON document (`tar` false) or a tar of a project
  // folder. Unpacks and checks it; a project with errors is refused (422)
  // and nothing is recorded.
  SubmitResult submit(std::span<const uint8_t> body, bool tar, const BakeRequestOptions& opts);

  // The record of a bake as GET /v1/bakes/{id} answers; nullopt: no such bake.
  std::optional<nlohmann::json> describe(const std::string& id) const;

  // Bakes newest first (GET /v1/bakes).
  nlohmann::json list(size_t limit, int64_t before_seq) const;

  // Cancels a queued bake at once (200 with its record), a running one at
  // its next safe point (202 with its record as it still runs), or refuses:
  // 404 for an unknown bake, 409 for a finished one.
  std::variant<std::pair<int, nlohmann::json>, ServiceError> cancel(const std::string& id);

  // The path of output `name` of a done bake, or an error: 404 for an
  // unknown bake or file, 409 for a bake that is not done.
  std::variant<std::filesystem::path, ServiceError> output(const std::string& id,
                                                           const std::string& name) const;

  // The Prometheus text exposition of the service's counters.
  std::string metrics() const;

  // Queue length and workers, for GET /v1/health.
  nlohmann::json health() const;

  // From now on submissions are refused (503).
  void stop_accepting();
  bool accepting() const { return accepting_; }

  // Waits up to `timeout_s` for the running bakes to finish, then interrupts
  // the rest, which are queued again for the next server, and stops the
  // workers. Queued bakes stay queued. Idempotent.
  void shutdown(double timeout_s);

 private:
  struct Active {
    std::atomic<bool> cancel{false};
    std::atomic<bool> user_cancelled{false};
    std::atomic<uint64_t> done{0};
    std::atomic<uint64_t> total{0};
  };

  void worker();
  void run(const std::string& id, Active& active);
  void recover();
  std::filesystem::path job_dir(const std::string& id) const;
  nlohmann::json record_json(const JobRecord& r) const;

  ServiceOptions opts_;
  // An flock on data/serve.lock, held while the service lives (and released
  // even when the constructor throws past it).
  struct FolderLock {
    int fd = -1;
    ~FolderLock();
  } lock_;
  std::unique_ptr<JobStore> store_;
  std::unique_ptr<BakeCaches> caches_;

  mutable std::mutex mutex_;  // guards queue_, active_, stopping_, submit's check-and-insert
  std::condition_variable wake_;
  std::deque<std::string> queue_;
  std::map<std::string, std::shared_ptr<Active>> active_;  // queued and running
  bool stopping_ = false;
  size_t running_ = 0;
  std::atomic<bool> accepting_{true};
  std::vector<std::thread> workers_;

  // Counters for /metrics (since this process started).
  mutable std::mutex metrics_mutex_;
  uint64_t ops_cached_ = 0;
  uint64_t ops_run_ = 0;
  std::map<std::string, uint64_t> submissions_;  // by outcome
  std::vector<uint64_t> duration_buckets_;       // cumulative counts per bound
  uint64_t duration_count_ = 0;
  double duration_sum_s_ = 0.0;
};

}  // namespace kiln
