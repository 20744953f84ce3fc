// Runs a check in a child process that permission bits bind: as the user
// nobody when the tests run as root (as CI does), whom a missing write bit
// does not stop; as the current user otherwise.
#pragma once

#include <pwd.h>
#include <sys/wait.h>
#include <unistd.h>

#include <functional>
#include <string>

namespace kiln::test {

// Runs `body` in a forked child, as above, and returns what it returned: an
// empty string when its check passed, else what failed. The child shares
// nothing back but that text, so `body` must not rely on GoogleTest's
// assertions.
inline std::string run_unprivileged(const std::function<std::string()>& body) {
  int pipe_fds[2];
  if (::pipe(pipe_fds) != 0) return "pipe failed";
  const pid_t pid = ::fork();
  if (pid < 0) return "fork failed";
  if (pid == 0) {
    ::close(pipe_fds[0]);
    std::string failure;
    if (::geteuid() == 0) {
      const passwd* nobody = ::getpwnam("nobody");
      if (!nobody || ::setgid(nobody->pw_gid) != 0 || ::setuid(nobody->pw_uid) != 0)
        failure = "cannot become the user nobody";
    }
    if (failure.empty()) failure = body();
    if (!failure.empty()) (void)!::write(pipe_fds[1], failure.data(), failure.size());
    ::_exit(failure.empty() ? 0 : 1);
  }
  ::close(pipe_fds[1]);
  std::string failure;
  char buf[512];
  for (ssize_t n; (n = ::read(pipe_fds[0], buf, sizeof buf)) > 0;) failure.append(buf, size_t(n));
  ::close(pipe_fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (!WIFEXITED(status)) return "the child process died: " + failure;
  if (WEXITSTATUS(status) != 0 && failure.empty()) return "the child process failed";
  return failure;
}

}  // namespace kiln::test
