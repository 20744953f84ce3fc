// The records of `kiln serve`'s bakes, kept in an SQLite database so that a
// restarted server still lists them and resumes the unfinished ones.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

struct sqlite3;

namespace kiln {

enum class JobState { queued, running, done, failed, cancelled };

// "queued", "running", "done", "failed", "cancelled".
std::string_view job_state_name(JobState s);
std::optional<JobState> parse_job_state(std::string_view name);

struct JobRecord {
  std::string id;   // unique, chosen by the caller (URL-safe)
  int64_t seq = 0;  // submission order, assigned by JobStore::insert
  JobState state = JobState::queued;
  std::string key;         // content key: equal keys are the same bake
  std::string project;     // project file, relative to the job's upload folder
  std::string options;     // the bake options, as JSON text
  int64_t created_ms = 0;  // Unix time in milliseconds; 0: not yet
  int64_t started_ms = 0;
  int64_t finished_ms = 0;
  uint64_t ops_done = 0;  // progress
  uint64_t ops_total = 0;
  std::string errors;   // JSON array text of the diagnostics, "[]" when none
  std::string report;   // JSON text of the bake report; empty until finished
  std::string message;  // one line on why a bake failed or was cancelled
};

// A database that cannot be opened, read or written; what() names its file.
class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One database file. Safe for concurrent use by several threads (calls are
// serialised); a record written by a call that returned survives the process
// being killed.
class JobStore {
 public:
  // Opens `file`, creating it and its schema when missing. Throws StoreError
  // for a file that is not such a database (or of a newer schema).
  explicit JobStore(const std::filesystem::path& file);
  ~JobStore();
  JobStore(const JobStore&) = delete;
  JobStore& operator=(const JobStore&) = delete;

  // Adds a record (its id must be new) and returns its seq.
  int64_t insert(const JobRecord& r);

  // Overwrites every field of the record with r.id (seq is kept). Returns
  // false when there is none.
  bool update(const JobRecord& r);

  std::optional<JobRecord> get(const std::string& id) const;

  // The newest record with this key in one of `states`.
  std::optional<JobRecord> find_key(const std::string& key,
                                    const std::vector<JobState>& states) const;

  // Records newest first: at most `limit`, with seq < before_seq when that
  // is above 0 (paging).
  std::vector<JobRecord> list(size_t limit, int64_t before_seq = 0) const;

  // Every record in one of `states`, oldest first.
  std::vector<JobRecord> in_states(const std::vector<JobState>& states) const;

  // How many records are in each state (every state present, 0 when none).
  std::map<JobState, size_t> count_by_state() const;

 private:
  std::filesystem::path file_;
  sqlite3* db_ = nullptr;
  mutable std::mutex mutex_;
};

}  // namespace kiln
