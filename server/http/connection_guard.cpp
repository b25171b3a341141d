#include "server/http/connection_guard.h"

#include <dirent.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdlib>
#include <set>
#include <vector>

namespace gran {

namespace {

using Clock = std::chrono::steady_clock;

// The registration number of the connection this thread serves (0: none).
thread_local std::uint64_t t_conn = 0;

int local_port(int fd) {
  sockaddr_storage a{};
  socklen_t n = sizeof a;
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n) != 0) return -1;
  if (a.ss_family == AF_INET) return ntohs(reinterpret_cast<sockaddr_in*>(&a)->sin_port);
  if (a.ss_family == AF_INET6) return ntohs(reinterpret_cast<sockaddr_in6*>(&a)->sin6_port);
  return -1;
}

bool connected(int fd) {
  sockaddr_storage a{};
  socklen_t n = sizeof a;
  return ::getpeername(fd, reinterpret_cast<sockaddr*>(&a), &n) == 0;
}

}  // namespace

// httplib's ThreadPool with each task registered as a connection.
class ConnectionGuard::Queue final : public httplib::TaskQueue {
 public:
  Queue(ConnectionGuard& guard, int threads)
      : guard_(guard), pool_(static_cast<std::size_t>(threads)) {}
  void enqueue(std::function<void()> fn) override {
    // Called on the listening thread right after accept(): the connection's
    // socket is the one of our port not yet registered.
    std::uint64_t id = 0;
    {
      std::lock_guard lock(guard_.mu_);
      Conn c;
      c.phase = Phase::kQueued;  // no deadline until a thread takes it
      c.fd = guard_.find_new_socket_locked();
      c.since = Clock::now();
      id = guard_.next_++;
      guard_.conns_[id] = c;
    }
    pool_.enqueue([this, id, fn = std::move(fn)] {
      t_conn = id;
      {
        // The clock of the head starts when a thread takes the connection.
        std::lock_guard lock(guard_.mu_);
        auto it = guard_.conns_.find(id);
        if (it != guard_.conns_.end()) {
          it->second.phase = Phase::kHead;
          it->second.since = Clock::now();
        }
      }
      fn();
      t_conn = 0;
      std::lock_guard lock(guard_.mu_);
      guard_.conns_.erase(id);
    });
  }
  void shutdown() override { pool_.shutdown(); }

 private:
  ConnectionGuard& guard_;
  httplib::ThreadPool pool_;
};

ConnectionGuard::ConnectionGuard(int threads, ConnectionLimits limits)
    : threads_(threads), limits_(limits) {
  watchdog_ = std::thread([this] { watch(); });
}

ConnectionGuard::~ConnectionGuard() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  watchdog_.join();
}

void ConnectionGuard::set_port(int port) {
  std::lock_guard lock(mu_);
  port_ = port;
}

httplib::TaskQueue* ConnectionGuard::make_queue() { return new Queue(*this, threads_); }

int ConnectionGuard::find_new_socket_locked() const {
  if (port_ < 0) return -1;
  std::set<int> known;
  for (const auto& [id, c] : conns_) known.insert(c.fd);
  std::vector<int> candidates;
  if (DIR* d = ::opendir("/proc/self/fd")) {
    while (dirent* e = ::readdir(d)) {
      char* end = nullptr;
      const long fd = std::strtol(e->d_name, &end, 10);
      if (end == e->d_name || *end != '\0' || known.count(static_cast<int>(fd))) continue;
      struct stat st {};
      if (::fstat(static_cast<int>(fd), &st) != 0 || !S_ISSOCK(st.st_mode)) continue;
      if (local_port(static_cast<int>(fd)) == port_ && connected(static_cast<int>(fd))) {
        candidates.push_back(static_cast<int>(fd));
      }
    }
    ::closedir(d);
  }
  // accept() returns the lowest free number; several candidates only when an
  // earlier connection was not registered (none should be): take the newest.
  return candidates.empty() ? -1 : *std::max_element(candidates.begin(), candidates.end());
}

void ConnectionGuard::set_phase(Phase phase) {
  if (t_conn == 0) return;
  std::lock_guard lock(mu_);
  auto it = conns_.find(t_conn);
  if (it == conns_.end()) return;
  it->second.phase = phase;
  it->second.since = Clock::now();
}

void ConnectionGuard::head_received() { set_phase(Phase::kBody); }
void ConnectionGuard::handling() { set_phase(Phase::kHandling); }
void ConnectionGuard::streaming() { set_phase(Phase::kStreaming); }
void ConnectionGuard::answered() { set_phase(Phase::kHead); }

int ConnectionGuard::cut() const {
  std::lock_guard lock(mu_);
  return cut_;
}

void ConnectionGuard::watch() {
  std::unique_lock lock(mu_);
  while (!cv_.wait_for(lock, std::chrono::milliseconds(200), [this] { return stop_; })) {
    const auto now = Clock::now();
    auto age = [&](const Conn& c) { return std::chrono::duration<double>(now - c.since).count(); };
    int waiting = 0;
    for (const auto& [id, c] : conns_) waiting += c.phase == Phase::kHead ? 1 : 0;
    const bool crowded = 2 * waiting > threads_;
    for (auto& [id, c] : conns_) {
      if (c.cut || c.fd < 0) continue;
      const double a = age(c);
      const bool late = (c.phase == Phase::kHead &&
                         (a > limits_.head_seconds || (crowded && a > limits_.crowded_seconds))) ||
                        (c.phase == Phase::kBody && a > limits_.body_seconds);
      if (!late) continue;
      // The thread's read fails at once; httplib then closes the socket.
      ::shutdown(c.fd, SHUT_RDWR);
      c.cut = true;
      ++cut_;
    }
  }
}

}  // namespace gran
