#include "baker/serve/job_store.h"

#include <sqlite3.h>

#include <array>
#include <limits>

#include "formats/io/read_file.h"

namespace kiln {

namespace fs = std::filesystem;

namespace {

// The layout kSchema creates (it sets PRAGMA user_version to this); a file
// with a higher user_version was written by a newer kiln and is left
// untouched.
constexpr int kSchemaVersion = 1;

constexpr std::array<JobState, 5> kAllStates = {JobState::queued, JobState::running, JobState::done,
                                                JobState::failed, JobState::cancelled};

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS bakes (
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  id TEXT UNIQUE NOT NULL,
  state TEXT NOT NULL,
  key TEXT NOT NULL,
  project TEXT,
  options TEXT,
  created_ms INTEGER,
  started_ms INTEGER,
  finished_ms INTEGER,
  ops_done INTEGER,
  ops_total INTEGER,
  errors TEXT,
  report TEXT,
  message TEXT
);
CREATE INDEX IF NOT EXISTS bakes_key ON bakes(key);
CREATE INDEX IF NOT EXISTS bakes_state ON bakes(state);
PRAGMA user_version = 1;
)sql";

// Every query reads the columns in this order (see read_record).
#define KILN_BAKE_COLUMNS                                                                  \
  "seq, id, state, key, project, options, created_ms, started_ms, finished_ms, ops_done, " \
  "ops_total, errors, report, message"

std::string prefix(const fs::path& file) {
  std::string s = in_quotes(file.string());
  s += ": ";
  return s;
}

// SQLite's own messages ("file is not a database", "database is locked",
// "disk I/O error") say enough once the file is named.
[[noreturn]] void fail(sqlite3* db, const fs::path& file) {
  throw StoreError(prefix(file) + (db ? sqlite3_errmsg(db) : "out of memory"));
}

// One prepared statement. Text is bound without a copy (SQLITE_STATIC), so
// whatever is bound must outlive the last step().
class Statement {
 public:
  Statement(sqlite3* db, const fs::path& file, const char* sql) : db_(db), file_(file) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK) fail(db_, file_);
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  void bind(int i, std::string_view text) {
    // A non-null pointer even for "": a null one would bind SQL NULL.
    check(sqlite3_bind_text64(stmt_, i, text.empty() ? "" : text.data(), text.size(), SQLITE_STATIC,
                              SQLITE_UTF8));
  }
  void bind(int i, int64_t v) { check(sqlite3_bind_int64(stmt_, i, v)); }
  void bind_null(int i) { check(sqlite3_bind_null(stmt_, i)); }

  // True while there is a row to read.
  bool step() {
    int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail(db_, file_);
  }

  int64_t int64_at(int col) const { return sqlite3_column_int64(stmt_, col); }
  std::string text_at(int col) const {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, col));
    // Read by length: the text may hold NUL bytes.
    return p ? std::string(p, size_t(sqlite3_column_bytes(stmt_, col))) : std::string();
  }

 private:
  void check(int rc) {
    if (rc != SQLITE_OK) fail(db_, file_);
  }

  sqlite3* db_;
  const fs::path& file_;
  sqlite3_stmt* stmt_ = nullptr;
};

void exec(sqlite3* db, const fs::path& file, const char* sql) {
  if (sqlite3_exec(db, sql, nullptr, nullptr, nullptr) != SQLITE_OK) fail(db, file);
}

int user_version(sqlite3* db, const fs::path& file) {
  Statement st(db, file, "PRAGMA user_version");
  return st.step() ? int(st.int64_at(0)) : 0;
}

// Binds the record's fields other than id and seq to ?1..?13 in column order.
void bind_fields(Statement& st, const JobRecord& r) {
  st.bind(1, job_state_name(r.state));
  st.bind(2, r.key);
  st.bind(3, r.project);
  st.bind(4, r.options);
  st.bind(5, r.created_ms);
  st.bind(6, r.started_ms);
  st.bind(7, r.finished_ms);
  st.bind(8, int64_t(r.ops_done));
  st.bind(9, int64_t(r.ops_total));
  st.bind(10, r.errors);
  st.bind(11, r.report);
  st.bind(12, r.message);
}

// Binds the names of `states` to ?first..?first+4, one slot per state and
// NULL (which IN never matches) for the states left out, so the SQL text is
// fixed whatever the set.
void bind_states(Statement& st, int first, const std::vector<JobState>& states) {
  for (size_t i = 0; i < kAllStates.size(); ++i) {
    const int slot = first + int(i);
    bool wanted = false;
    for (JobState s : states) wanted = wanted || s == kAllStates[i];
    if (wanted) {
      st.bind(slot, job_state_name(kAllStates[i]));
    } else {
      st.bind_null(slot);
    }
  }
}

JobRecord read_record(const Statement& st, const fs::path& file) {
  JobRecord r;
  r.seq = st.int64_at(0);
  r.id = st.text_at(1);
  const std::string state = st.text_at(2);
  const std::optional<JobState> parsed = parse_job_state(state);
  // Only this file writes the column: another value means a damaged database.
  if (!parsed) {
    throw StoreError(prefix(file) + "bake " + in_quotes(r.id) + " has an unknown state " +
                     in_quotes(state));
  }
  r.state = *parsed;
  r.key = st.text_at(3);
  r.project = st.text_at(4);
  r.options = st.text_at(5);
  r.created_ms = st.int64_at(6);
  r.started_ms = st.int64_at(7);
  r.finished_ms = st.int64_at(8);
  r.ops_done = uint64_t(st.int64_at(9));
  r.ops_total = uint64_t(st.int64_at(10));
  r.errors = st.text_at(11);
  r.report = st.text_at(12);
  r.message = st.text_at(13);
  return r;
}

std::vector<JobRecord> read_all(Statement& st, const fs::path& file) {
  std::vector<JobRecord> out;
  while (st.step()) out.push_back(read_record(st, file));
  return out;
}

}  // namespace

std::string_view job_state_name(JobState s) {
  switch (s) {
    case JobState::queued:
      return "queued";
    case JobState::running:
      return "running";
    case JobState::done:
      return "done";
    case JobState::failed:
      return "failed";
    case JobState::cancelled:
      return "cancelled";
  }
  return "unknown";
}

std::optional<JobState> parse_job_state(std::string_view name) {
  for (JobState s : kAllStates) {
    if (job_state_name(s) == name) return s;
  }
  return std::nullopt;
}

JobStore::JobStore(const fs::path& file) : file_(file) {
  // NOMUTEX: mutex_ already serialises every use of the connection.
  const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX;
  const int rc = sqlite3_open_v2(file_.c_str(), &db_, flags, nullptr);
  try {
    if (rc != SQLITE_OK) fail(db_, file_);
    // Another process (a second server, `sqlite3` in a shell) may hold the
    // lock for a moment.
    sqlite3_busy_timeout(db_, 5000);

    // Read before anything is written, so a file that is not a database, or
    // one of a newer schema, is refused unchanged.
    const int version = user_version(db_, file_);
    if (version > kSchemaVersion) {
      throw StoreError(prefix(file_) + "written by a newer kiln (schema " +
                       std::to_string(version) + ")");
    }

    // In WAL mode with synchronous=NORMAL a commit has reached the operating
    // system before the call returns, so it survives the process being killed
    // (what the header promises). A power loss may drop the last commits but
    // leaves the file consistent; FULL would fsync every commit for that.
    exec(db_, file_, "PRAGMA journal_mode=WAL");
    exec(db_, file_, "PRAGMA synchronous=NORMAL");

    if (version < kSchemaVersion) {
      // IMMEDIATE, and IF NOT EXISTS, for two servers creating one file at once.
      exec(db_, file_, "BEGIN IMMEDIATE");
      try {
        exec(db_, file_, kSchema);
        exec(db_, file_, "COMMIT");
      } catch (...) {
        sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
        throw;
      }
    }
  } catch (...) {
    sqlite3_close(db_);  // accepts nullptr
    db_ = nullptr;
    throw;
  }
}

JobStore::~JobStore() {
  sqlite3_close(db_);
}

int64_t JobStore::insert(const JobRecord& r) {
  std::lock_guard lock(mutex_);
  Statement st(db_, file_,
               "INSERT INTO bakes (state, key, project, options, created_ms, started_ms, "
               "finished_ms, ops_done, ops_total, errors, report, message, id) "
               "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13)");
  bind_fields(st, r);
  st.bind(13, r.id);
  try {
    st.step();
  } catch (const StoreError&) {
    // id is the only unique column the caller sets.
    if (sqlite3_extended_errcode(db_) == SQLITE_CONSTRAINT_UNIQUE) {
      throw StoreError(prefix(file_) + "a bake with id " + in_quotes(r.id) + " exists already");
    }
    throw;
  }
  return sqlite3_last_insert_rowid(db_);
}

bool JobStore::update(const JobRecord& r) {
  std::lock_guard lock(mutex_);
  Statement st(db_, file_,
               "UPDATE bakes SET state = ?1, key = ?2, project = ?3, options = ?4, "
               "created_ms = ?5, started_ms = ?6, finished_ms = ?7, ops_done = ?8, "
               "ops_total = ?9, errors = ?10, report = ?11, message = ?12 WHERE id = ?13");
  bind_fields(st, r);
  st.bind(13, r.id);
  st.step();
  return sqlite3_changes(db_) > 0;
}

std::optional<JobRecord> JobStore::get(const std::string& id) const {
  std::lock_guard lock(mutex_);
  Statement st(db_, file_, "SELECT " KILN_BAKE_COLUMNS " FROM bakes WHERE id = ?1");
  st.bind(1, id);
  if (!st.step()) return std::nullopt;
  return read_record(st, file_);
}

std::optional<JobRecord> JobStore::find_key(const std::string& key,
                                            const std::vector<JobState>& states) const {
  std::lock_guard lock(mutex_);
  Statement st(db_, file_,
               "SELECT " KILN_BAKE_COLUMNS
               " FROM bakes WHERE key = ?1 AND state IN (?2, ?3, ?4, ?5, ?6)"
               " ORDER BY seq DESC LIMIT 1");
  st.bind(1, key);
  bind_states(st, 2, states);
  if (!st.step()) return std::nullopt;
  return read_record(st, file_);
}

std::vector<JobRecord> JobStore::list(size_t limit, int64_t before_seq) const {
  std::lock_guard lock(mutex_);
  constexpr int64_t kMax = std::numeric_limits<int64_t>::max();
  Statement st(db_, file_,
               "SELECT " KILN_BAKE_COLUMNS " FROM bakes WHERE seq < ?1 ORDER BY seq DESC LIMIT ?2");
  st.bind(1, before_seq > 0 ? before_seq : kMax);
  st.bind(2, limit > size_t(kMax) ? kMax : int64_t(limit));
  return read_all(st, file_);
}

std::vector<JobRecord> JobStore::in_states(const std::vector<JobState>& states) const {
  std::lock_guard lock(mutex_);
  Statement st(db_, file_,
               "SELECT " KILN_BAKE_COLUMNS
               " FROM bakes WHERE state IN (?1, ?2, ?3, ?4, ?5) ORDER BY seq");
  bind_states(st, 1, states);
  return read_all(st, file_);
}

std::map<JobState, size_t> JobStore::count_by_state() const {
  std::lock_guard lock(mutex_);
  std::map<JobState, size_t> counts;
  for (JobState s : kAllStates) counts[s] = 0;
  Statement st(db_, file_, "SELECT state, COUNT(*) FROM bakes GROUP BY state");
  while (st.step()) {
    const std::string name = st.text_at(0);
    const std::optional<JobState> s = parse_job_state(name);
    if (!s) throw StoreError(prefix(file_) + "a bake has an unknown state " + in_quotes(name));
    counts[*s] = size_t(st.int64_at(1));
  }
  return counts;
}

}  // namespace kiln
