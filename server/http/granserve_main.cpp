// granserve: the executable is the server library plus main().
#include <sys/resource.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server/io/usage_error.h"
#include "server/http/http_server.h"
#include "server/http/server_options.h"

int main(int argc, char** argv) {
  gran::ServerOptions options;
  try {
    bool help = false;
    options = gran::parse_server_options(std::vector<std::string>(argv + 1, argv + argc), help);
    if (help) {
      std::fputs(gran::server_usage(), stdout);
      return 0;
    }
  } catch (const gran::UsageError& e) {
    std::fprintf(stderr, "granserve: %s\n%s", e.message.c_str(), gran::server_usage());
    return 2;
  }

  // SIGINT/SIGTERM are taken by a waiting thread, not an async handler, so
  // that stopping runs ordinary code (saving sessions, joining workers).
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGUSR1);  // from main, when listen() returned by itself
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  // A client that vanishes mid-response must not kill the server.
  std::signal(SIGPIPE, SIG_IGN);

  // Parked connections cost a descriptor each (connection_guard.h): the
  // soft limit (often 1,024) is raised to the hard one, at most 65,536.
  rlimit files{};
  if (getrlimit(RLIMIT_NOFILE, &files) == 0 && files.rlim_cur < files.rlim_max) {
    files.rlim_cur = std::min<rlim_t>(files.rlim_max, 65536);
    setrlimit(RLIMIT_NOFILE, &files);
  }

  try {
    gran::HttpServer server(options);
    const int port = server.bind();
    if (server.token().empty()) {
      std::printf("granserve listening on http://%s:%d\n", options.host.c_str(), port);
    } else {
      // The URL with the token: the page sets its cookie on this first visit.
      std::printf("granserve listening on http://%s:%d/?token=%s\n", options.host.c_str(), port,
                  server.token().c_str());
    }
    std::fflush(stdout);
    // The port stays open (answering 503 to writes) until the sessions are
    // saved, and the data dir's lock is held until the server is gone.
    std::optional<gran::SessionManager::SaveCount> saved_on_signal;
    std::thread waiter([&] {
      int sig = 0;
      sigwait(&signals, &sig);
      if (sig == SIGUSR1) return;  // listen() returned by itself
      std::fprintf(stderr, "granserve: signal %d, saving and stopping\n", sig);
      saved_on_signal = server.save_and_stop();
    });
    server.listen();
    // listen() also returns when the server failed; wake the waiter then.
    // The waiter blocks SIGTERM and takes it with sigwait(): this wakes it,
    // it does not terminate it.
    pthread_kill(waiter.native_handle(), SIGUSR1);  // NOLINT(bugprone-bad-signal-to-kill-thread)
    waiter.join();
    // Every session is in --data-dir (restored at the next start).
    const gran::SessionManager::SaveCount saved =
        saved_on_signal ? *saved_on_signal : server.save_sessions();
    if (!options.data_dir.empty()) {
      std::fprintf(stderr, "granserve: saved %d session(s) to %s\n", saved.saved,
                   options.data_dir.c_str());
    }
    if (saved.failed > 0) {
      std::fprintf(stderr,
                   "granserve: %d session(s) could not be saved; their last saved copies are "
                   "kept in %s\n",
                   saved.failed, options.data_dir.c_str());
      return 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "granserve: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
