// SIGINT and SIGTERM as a request to stop, for commands that must finish
// cleanly: the first one is noted, a second one ends the process at once.
#pragma once

#include <atomic>

namespace kiln {

// While one exists, the first SIGINT or SIGTERM sets requested() and makes
// fd() readable; the command then stops at its next safe point and exits
// with exit_code(). A second signal ends the process with that signal's
// default action (the way out of a command that does not stop). At most one
// StopSignals exists at a time; the destructor restores the previous
// handlers.
class StopSignals {
 public:
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  // True once a stop was requested; safe to read from any thread, and to
  // hand down to bakes as their cancel flag.
  const std::atomic<bool>& requested() const;

  // The signal that requested the stop, or 0.
  int signal() const;

  // 128 + signal(): what a shell reports for a process the signal ended.
  int exit_code() const { return 128 + signal(); }

  // The read end of a pipe that holds one byte once a stop is requested, for
  // commands that wait in poll(); the byte is never consumed by StopSignals.
  int fd() const;
};

}  // namespace kiln
