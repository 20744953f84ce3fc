#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "baker/serve/job_store.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using kiln::JobRecord;
using kiln::JobState;
using kiln::JobStore;
using kiln::StoreError;

JobRecord record(const std::string& id, const std::string& key = "k",
                 JobState state = JobState::queued) {
  JobRecord r;
  r.id = id;
  r.key = key;
  r.state = state;
  r.project = "project.json";
  r.options = R"({"threads":2})";
  r.created_ms = 1700000000000;
  r.errors = "[]";
  return r;
}

void expect_same(const JobRecord& a, const JobRecord& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.key, b.key);
  EXPECT_EQ(a.project, b.project);
  EXPECT_EQ(a.options, b.options);
  EXPECT_EQ(a.created_ms, b.created_ms);
  EXPECT_EQ(a.started_ms, b.started_ms);
  EXPECT_EQ(a.finished_ms, b.finished_ms);
  EXPECT_EQ(a.ops_done, b.ops_done);
  EXPECT_EQ(a.ops_total, b.ops_total);
  EXPECT_EQ(a.errors, b.errors);
  EXPECT_EQ(a.report, b.report);
  EXPECT_EQ(a.message, b.message);
}

std::vector<std::string> ids_of(const std::vector<JobRecord>& rs) {
  std::vector<std::string> out;
  for (const JobRecord& r : rs) out.push_back(r.id);
  return out;
}

// Runs `sql` on `file` through SQLite directly, bypassing JobStore.
void run_sql(const fs::path& file, const char* sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  EXPECT_EQ(sqlite3_exec(db, sql, nullptr, nullptr, &err), SQLITE_OK) << (err ? err : "");
  sqlite3_free(err);
  sqlite3_close(db);
}

TEST(JobStore, GetReturnsEveryFieldAsInsertedWhateverTheText) {
  kiln::test::TempDir dir;
  JobStore store(dir.path() / "jobs.db");
  JobRecord r = record("a-1", "key with 'quotes'; DROP TABLE bakes; --", JobState::failed);
  r.project = "sub dir/\"quoted\" ünïcödé 模型.json";
  r.options = R"({"a":"it's","b":"\"x\"","c":null})";
  r.created_ms = 1700000000123;
  r.started_ms = -1;  // signed values survive too
  r.finished_ms = INT64_MAX;
  r.ops_done = 12;
  r.ops_total = UINT64_MAX;  // stored as int64, read back unchanged
  r.errors = R"([{"op":"t","message":"bad 'x'"}])";
  r.report = std::string(3 << 20, 'r') + "\xF0\x9F\x8D\x95";  // 3 MiB and an emoji
  r.message = std::string("before NUL\0after NUL", 20);
  r.seq = 999;  // ignored: insert assigns it
  r.seq = store.insert(r);
  EXPECT_GT(r.seq, 0);

  const std::optional<JobRecord> got = store.get("a-1");
  ASSERT_TRUE(got);
  expect_same(*got, r);
  EXPECT_FALSE(store.get("a-2"));
  EXPECT_FALSE(store.get("a-1' OR '1'='1"));
  EXPECT_EQ(store.list(10).size(), 1u);
}

TEST(JobStore, SeqIncreasesInSubmissionOrder) {
  kiln::test::TempDir dir;
  JobStore store(dir.path() / "jobs.db");
  int64_t last = 0;
  for (const char* id : {"z", "a", "m", "b"}) {
    const int64_t seq = store.insert(record(id));
    EXPECT_GT(seq, last) << id;
    EXPECT_EQ(store.get(id)->seq, seq);
    last = seq;
  }
}

TEST(JobStore, UpdateOverwritesEveryFieldButSeqAndReportsAnUnknownId) {
  kiln::test::TempDir dir;
  JobStore store(dir.path() / "jobs.db");
  const int64_t seq = store.insert(record("a", "k1"));
  store.insert(record("b", "k2"));

  JobRecord changed = record("a", "k3", JobState::done);
  changed.seq = 12345;  // not written
  changed.project = "";
  changed.options = "{}";
  changed.started_ms = 10;
  changed.finished_ms = 20;
  changed.ops_done = 7;
  changed.ops_total = 7;
  changed.errors = R"(["w"])";
  changed.report = R"({"ok":true})";
  changed.message = "done";
  EXPECT_TRUE(store.update(changed));

  changed.seq = seq;
  expect_same(*store.get("a"), changed);
  EXPECT_EQ(store.get("b")->key, "k2");

  EXPECT_FALSE(store.update(record("nobody")));
  EXPECT_FALSE(store.get("nobody"));
  EXPECT_EQ(store.list(10).size(), 2u);
}

TEST(JobStore, InsertingAnExistingIdThrowsNamingTheFileAndId) {
  kiln::test::TempDir dir;
  const fs::path file = dir.path() / "jobs.db";
  JobStore store(file);
  store.insert(record("dup", "k1"));
  try {
    store.insert(record("dup", "k2"));
    FAIL() << "no StoreError";
  } catch (const StoreError& e) {
    const std::string what = e.what();
    EXPECT_TRUE(what.starts_with("\"" + file.string() + "\"")) << what;
    EXPECT_NE(what.find("dup"), std::string::npos) << what;
  }
  EXPECT_EQ(store.get("dup")->key, "k1");
  EXPECT_EQ(store.list(10).size(), 1u);
}

TEST(JobStore, FindKeyReturnsTheNewestRecordInTheGivenStatesOnly) {
  kiln::test::TempDir dir;
  JobStore store(dir.path() / "jobs.db");
  store.insert(record("old-done", "k", JobState::done));
  store.insert(record("newer-done", "k", JobState::done));
  store.insert(record("running", "k", JobState::running));
  store.insert(record("newest-failed", "k", JobState::failed));
  store.insert(record("other-key", "k2", JobState::done));

  EXPECT_EQ(store.find_key("k", {JobState::done})->id, "newer-done");
  EXPECT_EQ(store.find_key("k", {JobState::done, JobState::running})->id, "running");
  EXPECT_EQ(store.find_key("k", {JobState::running, JobState::done, JobState::done})->id,
            "running");
  EXPECT_EQ(store.find_key("k", {JobState::failed, JobState::done})->id, "newest-failed");
  EXPECT_FALSE(store.find_key("k", {JobState::queued, JobState::cancelled}));
  EXPECT_FALSE(store.find_key("k", {}));
  EXPECT_FALSE(store.find_key("k3", {JobState::done}));
  EXPECT_EQ(store.find_key("k2", {JobState::done})->id, "other-key");
}

TEST(JobStore, ListPagesNewestFirstBelowBeforeSeq) {
  kiln::test::TempDir dir;
  JobStore store(dir.path() / "jobs.db");
  std::vector<int64_t> seqs;
  for (const char* id : {"1", "2", "3", "4", "5"}) seqs.push_back(store.insert(record(id)));

  EXPECT_EQ(ids_of(store.list(100)), (std::vector<std::string>{"5", "4", "3", "2", "1"}));
  const std::vector<JobRecord> first = store.list(2);
  EXPECT_EQ(ids_of(first), (std::vector<std::string>{"5", "4"}));
  const std::vector<JobRecord> second = store.list(2, first.back().seq);
  EXPECT_EQ(ids_of(second), (std::vector<std::string>{"3", "2"}));
  EXPECT_EQ(ids_of(store.list(2, second.back().seq)), (std::vector<std::string>{"1"}));
  EXPECT_TRUE(store.list(2, seqs[0]).empty());
  EXPECT_TRUE(store.list(0).empty());
  EXPECT_EQ(store.list(SIZE_MAX, -5).size(), 5u);  // before_seq <= 0: no bound
}

TEST(JobStore, InStatesListsOldestFirst) {
  kiln::test::TempDir dir;
  JobStore store(dir.path() / "jobs.db");
  store.insert(record("r1", "k", JobState::running));
  store.insert(record("d1", "k", JobState::done));
  store.insert(record("q1", "k", JobState::queued));
  store.insert(record("r2", "k", JobState::running));
  store.insert(record("c1", "k", JobState::cancelled));

  EXPECT_EQ(ids_of(store.in_states({JobState::queued, JobState::running})),
            (std::vector<std::string>{"r1", "q1", "r2"}));
  EXPECT_EQ(ids_of(store.in_states({JobState::cancelled})), (std::vector<std::string>{"c1"}));
  EXPECT_TRUE(store.in_states({JobState::failed}).empty());
  EXPECT_TRUE(store.in_states({}).empty());
}

TEST(JobStore, CountByStateNamesEveryStateIncludingEmptyOnes) {
  kiln::test::TempDir dir;
  JobStore store(dir.path() / "jobs.db");
  const std::map<JobState, size_t> empty = store.count_by_state();
  EXPECT_EQ(empty.size(), 5u);
  for (const auto& [state, n] : empty) EXPECT_EQ(n, 0u) << kiln::job_state_name(state);

  store.insert(record("a", "k", JobState::done));
  store.insert(record("b", "k", JobState::done));
  store.insert(record("c", "k", JobState::running));
  const std::map<JobState, size_t> counts = store.count_by_state();
  EXPECT_EQ(counts, (std::map<JobState, size_t>{{JobState::queued, 0},
                                                {JobState::running, 1},
                                                {JobState::done, 2},
                                                {JobState::failed, 0},
                                                {JobState::cancelled, 0}}));
}

TEST(JobStore, RecordsSurviveClosingAndReopening) {
  kiln::test::TempDir dir;
  const fs::path file = dir.path() / "jobs.db";
  JobRecord r = record("kept", "k", JobState::running);
  r.report = "{}";
  {
    JobStore store(file);
    r.seq = store.insert(r);
    store.insert(record("second"));
  }
  JobStore store(file);
  expect_same(*store.get("kept"), r);
  EXPECT_EQ(ids_of(store.list(10)), (std::vector<std::string>{"second", "kept"}));
  // Numbering goes on after the records there are.
  EXPECT_GT(store.insert(record("third")), store.get("second")->seq);
}

TEST(JobStore, ARecordWrittenBeforeTheProcessIsKilledSurvives) {
  kiln::test::TempDir dir;
  const fs::path file = dir.path() / "jobs.db";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    try {
      // Never closed: the store (and its connection) die with the process.
      auto* store = new JobStore(file);
      JobRecord r = record("killed", "k");
      store->insert(r);
      r.state = JobState::running;
      r.ops_done = 3;
      r.message = "half way";
      store->update(r);
      store->insert(record("also"));
      ::raise(SIGKILL);
    } catch (...) {
    }
    ::_exit(1);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "status " << status;

  JobStore store(file);
  const std::optional<JobRecord> got = store.get("killed");
  ASSERT_TRUE(got);
  EXPECT_EQ(got->state, JobState::running);
  EXPECT_EQ(got->ops_done, 3u);
  EXPECT_EQ(got->message, "half way");
  EXPECT_TRUE(store.get("also"));
}

TEST(JobStore, OpeningAFileThatIsNotADatabaseThrowsNamingTheFile) {
  kiln::test::TempDir dir;
  std::string garbage;
  for (int i = 0; i < 8192; ++i) garbage += char('a' + (i * 7919) % 26);
  const fs::path file = dir.write("not a db.db", garbage);
  try {
    JobStore store(file);
    FAIL() << "no StoreError";
  } catch (const StoreError& e) {
    const std::string what = e.what();
    EXPECT_TRUE(what.starts_with("\"" + file.string() + "\"")) << what;
    EXPECT_NE(what.find("not a database"), std::string::npos) << what;  // sqlite's message
  }
}

TEST(JobStore, OpeningADatabaseOfANewerSchemaThrowsAndLeavesItAlone) {
  kiln::test::TempDir dir;
  const fs::path file = dir.path() / "newer.db";
  run_sql(file, "CREATE TABLE later(x); PRAGMA user_version = 99;");
  const auto size = fs::file_size(file);
  try {
    JobStore store(file);
    FAIL() << "no StoreError";
  } catch (const StoreError& e) {
    EXPECT_EQ(std::string(e.what()),
              "\"" + file.string() + "\": written by a newer kiln (schema 99)");
  }
  EXPECT_EQ(fs::file_size(file), size);
  EXPECT_FALSE(fs::exists(file.string() + "-wal"));
}

TEST(JobStore, OpeningAFileInAMissingFolderThrowsNamingTheFile) {
  kiln::test::TempDir dir;
  const fs::path file = dir.path() / "missing" / "jobs.db";
  try {
    JobStore store(file);
    FAIL() << "no StoreError";
  } catch (const StoreError& e) {
    EXPECT_TRUE(std::string(e.what()).starts_with("\"" + file.string() + "\"")) << e.what();
  }
}

TEST(JobStore, ARecordInAnUnknownStateThrowsNamingItsId) {
  kiln::test::TempDir dir;
  const fs::path file = dir.path() / "jobs.db";
  {
    JobStore store(file);
    store.insert(record("odd"));
  }
  run_sql(file, "UPDATE bakes SET state = 'paused'");
  JobStore store(file);
  try {
    store.get("odd");
    FAIL() << "no StoreError";
  } catch (const StoreError& e) {
    const std::string what = e.what();
    EXPECT_TRUE(what.starts_with("\"" + file.string() + "\"")) << what;
    EXPECT_NE(what.find("\"odd\""), std::string::npos) << what;
    EXPECT_NE(what.find("paused"), std::string::npos) << what;
  }
  EXPECT_THROW(store.count_by_state(), StoreError);
}

TEST(JobStore, ConcurrentInsertsAndUpdatesLoseNothing) {
  kiln::test::TempDir dir;
  JobStore store(dir.path() / "jobs.db");
  constexpr int kThreads = 8, kPerThread = 200;
  std::vector<std::vector<int64_t>> seqs(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kPerThread; ++i) {
        JobRecord r = record(std::to_string(t) + "-" + std::to_string(i));
        seqs[t].push_back(store.insert(r));
        r.state = JobState::done;
        r.ops_done = uint64_t(i);
        store.update(r);
        store.count_by_state();  // readers interleave with the writers
      }
    });
  }
  for (std::thread& th : threads) th.join();

  EXPECT_EQ(store.count_by_state()[JobState::done], size_t(kThreads * kPerThread));
  EXPECT_EQ(store.list(SIZE_MAX).size(), size_t(kThreads * kPerThread));
  std::set<int64_t> distinct;
  for (int t = 0; t < kThreads; ++t) {
    // Each thread's records are numbered in the order it inserted them.
    EXPECT_TRUE(std::is_sorted(seqs[t].begin(), seqs[t].end())) << t;
    for (int i = 0; i < kPerThread; ++i) {
      const std::optional<JobRecord> r = store.get(std::to_string(t) + "-" + std::to_string(i));
      ASSERT_TRUE(r) << t << "-" << i;
      EXPECT_EQ(r->seq, seqs[t][size_t(i)]);
      EXPECT_EQ(r->state, JobState::done);
      EXPECT_EQ(r->ops_done, uint64_t(i));
      distinct.insert(r->seq);
    }
  }
  EXPECT_EQ(distinct.size(), size_t(kThreads * kPerThread));
}

TEST(JobStateName, RoundTripsEveryStateAndRejectsUnknownNames) {
  for (JobState s : {JobState::queued, JobState::running, JobState::done, JobState::failed,
                     JobState::cancelled}) {
    EXPECT_EQ(kiln::parse_job_state(kiln::job_state_name(s)), s);
  }
  EXPECT_EQ(kiln::job_state_name(JobState::cancelled), "cancelled");
  EXPECT_EQ(kiln::job_state_name(JobState::queued), "queued");
  EXPECT_FALSE(kiln::parse_job_state("paused"));
  EXPECT_FALSE(kiln::parse_job_state(""));
  EXPECT_FALSE(kiln::parse_job_state("Done"));
  EXPECT_FALSE(kiln::parse_job_state("done "));
}

}  // namespace
