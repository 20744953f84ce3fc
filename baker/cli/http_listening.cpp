#include "baker/cli/http_listening.h"

#include <pthread.h>
#include <sys/socket.h>
#include <unistd.h>

namespace kiln {

sigset_t block_stop_signals() {
  signal(SIGINT, SIG_DFL);
  signal(SIGTERM, SIG_DFL);
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  signal(SIGPIPE, SIG_IGN);
  return set;
}

void reuse_address_only(socket_t sock) {
  int yes = 1;
  setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
}

Listener::Listener(httplib::Server& server) : server_(server) {
  thread_ = std::thread([this] {
    server_.listen_after_bind();
    if (!stopping_) {
      failed_ = true;
      kill(getpid(), SIGTERM);
    }
  });
}

int Listener::wait(const sigset_t& signals) {
  int sig = 0;
  sigwait(&signals, &sig);
  return sig;
}

void Listener::stop() {
  if (!thread_.joinable()) return;
  stopping_ = true;
  server_.stop();
  thread_.join();
}

}  // namespace kiln
