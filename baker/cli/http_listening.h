// What kiln's HTTP commands (`view`, `serve`) share: stopping on SIGINT or
// SIGTERM, taken by sigwait, and a listener thread.
#pragma once

#include <signal.h>

#include <atomic>
#include <thread>

#include <httplib.h>

namespace kiln {

// Restores the default actions of SIGINT and SIGTERM (a shell starts
// background commands with SIGINT ignored, and an ignored signal never
// reaches sigwait), blocks both in the calling thread and every thread it
// starts afterwards, so that none of httplib's threads is interrupted by
// them, and ignores SIGPIPE (a client closing a connection mid-answer must
// not end the server). Call before any thread starts; returns the set to
// wait on.
sigset_t block_stop_signals();

// Socket options with only SO_REUSEADDR: httplib's default adds
// SO_REUSEPORT, with which a second server on the same port would bind too
// and share the connections instead of reporting the port as taken.
void reuse_address_only(socket_t sock);

// Runs `server.listen_after_bind()` on a thread of its own.
class Listener {
 public:
  explicit Listener(httplib::Server& server);
  ~Listener() { stop(); }
  Listener(const Listener&) = delete;
  Listener& operator=(const Listener&) = delete;

  // Waits for one of `signals` (blocked by block_stop_signals) and returns
  // it. A listener that stops by itself sends this process SIGTERM, so the
  // wait ends then too, and failed() says so.
  int wait(const sigset_t& signals);

  // Stops the server and joins the thread; idempotent.
  void stop();

  bool failed() const { return failed_; }

 private:
  httplib::Server& server_;
  std::atomic<bool> stopping_{false};
  std::atomic<bool> failed_{false};
  std::thread thread_;
};

}  // namespace kiln
