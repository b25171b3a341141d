#include "server/http/connection_guard.h"

#include <dirent.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <set>
#include <utility>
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

// The inode of the socket `fd` names now (0: not a socket).
unsigned long socket_inode(int fd) {
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISSOCK(st.st_mode)) return 0;
  return static_cast<unsigned long>(st.st_ino);
}

bool connected(int fd) {
  sockaddr_storage a{};
  socklen_t n = sizeof a;
  return ::getpeername(fd, reinterpret_cast<sockaddr*>(&a), &n) == 0;
}

}  // namespace

namespace {

// Whether the header line at `line` starts with `name` (lower case, with
// its colon), case-insensitively.
bool header_is(std::string_view text, std::size_t line, std::string_view name) {
  if (text.size() - line < name.size()) return false;
  for (std::size_t i = 0; i < name.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(text[line + i])) != name[i]) return false;
  }
  return true;
}

// Whether the peer of `fd` has closed its side (or the connection failed):
// a request being handled has all its input, so any end of input means the
// client is gone.
bool client_hung_up(int fd) {
  pollfd p{};
  p.fd = fd;
  p.events = POLLIN | POLLRDHUP;
  if (::poll(&p, 1, 0) <= 0) return false;
  if ((p.revents & (POLLRDHUP | POLLHUP | POLLERR | POLLNVAL)) != 0) return true;
  char c = 0;
  return (p.revents & POLLIN) != 0 && ::recv(fd, &c, 1, MSG_PEEK | MSG_DONTWAIT) == 0;
}

}  // namespace

bool request_ready(std::string_view peeked) {
  constexpr auto kCap = static_cast<std::size_t>(kParkedPeekBytes);
  if (peeked.size() >= kCap) return true;
  const std::size_t end = peeked.find("\r\n\r\n");
  if (end == std::string_view::npos) return false;
  // The body's length from Content-Length. A client that waits for
  // "100 Continue" sends its body only once a thread reads the request, and
  // a malformed length is httplib's and the screen's to refuse: both go to a
  // thread at once.
  std::size_t length = 0;
  for (std::size_t pos = peeked.find("\r\n"); pos != std::string_view::npos && pos < end;
       pos = peeked.find("\r\n", pos + 2)) {
    const std::size_t line = pos + 2;
    if (header_is(peeked, line, "expect:")) return true;
    if (!header_is(peeked, line, "content-length:")) continue;
    std::size_t i = line + std::string_view("content-length:").size();
    while (i < end && (peeked[i] == ' ' || peeked[i] == '\t')) ++i;
    if (i == end || !std::isdigit(static_cast<unsigned char>(peeked[i]))) return true;
    length = 0;
    for (; i < end && std::isdigit(static_cast<unsigned char>(peeked[i])); ++i) {
      if (length > kCap) return true;  // a body larger than the peek: no need to read on
      length = 10 * length + static_cast<std::size_t>(peeked[i] - '0');
    }
  }
  const std::size_t whole = end + 4 + length;
  return whole <= peeked.size() || whole > kCap;
}

// httplib's ThreadPool with each task registered as a connection, and
// parked (epoll) until its request has arrived.
class ConnectionGuard::Queue final : public httplib::TaskQueue {
 public:
  Queue(ConnectionGuard& guard, int threads)
      : guard_(guard), pool_(static_cast<std::size_t>(threads)) {
    epoll_ = ::epoll_create1(EPOLL_CLOEXEC);
    wake_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
    if (epoll_ >= 0 && wake_ >= 0) {
      epoll_event ev{};
      ev.events = EPOLLIN;
      ev.data.u64 = 0;  // registration numbers start at 1
      ::epoll_ctl(epoll_, EPOLL_CTL_ADD, wake_, &ev);
      poller_ = std::thread([this] { poll(); });
    }
  }
  ~Queue() override {
    stop_poller();
    if (epoll_ >= 0) ::close(epoll_);
    if (wake_ >= 0) ::close(wake_);
  }

  void enqueue(std::function<void()> fn) override {
    // Called on the listening thread right after accept(): the connection's
    // socket is the one of our port not yet registered.
    std::uint64_t id = 0;
    int fd = -1;
    {
      std::lock_guard lock(guard_.mu_);
      Conn c;
      c.phase = Phase::kParked;
      const Socket sock = guard_.find_new_socket_locked();
      c.fd = sock.fd;
      c.ino = sock.ino;
      c.since = Clock::now();
      id = guard_.next_++;
      fd = c.fd;
      guard_.conns_[id] = c;
    }
    {
      std::lock_guard lock(mu_);
      if (fd >= 0 && poller_.joinable() && !stopping_) {
        if (static_cast<int>(parked_.size()) >= guard_.limits_.max_parked) {
          cut_locked(parked_.begin()->first);  // the oldest
        }
        parked_[id] = Parked{fd, std::move(fn)};
        epoll_event ev{};
        ev.events = EPOLLIN | EPOLLRDHUP | EPOLLET;
        ev.data.u64 = id;
        // Ready input already there is reported at once.
        if (::epoll_ctl(epoll_, EPOLL_CTL_ADD, fd, &ev) == 0) return;
        fn = std::move(parked_[id].fn);
        parked_.erase(id);
      }
    }
    dispatch(id, std::move(fn));
  }

  void shutdown() override {
    stop_poller();
    pool_.shutdown();
  }

 private:
  struct Parked {
    int fd = -1;
    std::function<void()> fn;
  };

  void stop_poller() {
    {
      std::lock_guard lock(mu_);
      if (stopping_) return;
      stopping_ = true;
    }
    if (poller_.joinable()) {
      const std::uint64_t one = 1;
      (void)!::write(wake_, &one, sizeof one);
      poller_.join();
    }
    // What is still parked closes: its thread's read fails at once.
    std::map<std::uint64_t, Parked> left;
    {
      std::lock_guard lock(mu_);
      left.swap(parked_);
    }
    for (auto& [id, p] : left) {
      ::shutdown(p.fd, SHUT_RDWR);
      dispatch(id, std::move(p.fn));
    }
  }

  // Hands the connection to a thread.
  void dispatch(std::uint64_t id, std::function<void()> fn) {
    {
      std::lock_guard lock(guard_.mu_);
      auto it = guard_.conns_.find(id);
      if (it != guard_.conns_.end()) it->second.phase = Phase::kQueued;  // no deadline yet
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

  // Takes `id` out of the parked set (under mu_); the caller dispatches.
  std::function<void()> unpark_locked(std::uint64_t id) {
    auto it = parked_.find(id);
    if (it == parked_.end()) return {};
    ::epoll_ctl(epoll_, EPOLL_CTL_DEL, it->second.fd, nullptr);
    std::function<void()> fn = std::move(it->second.fn);
    parked_.erase(it);
    return fn;
  }

  // Shuts a parked connection down and hands it to a thread to close.
  void cut_locked(std::uint64_t id) {
    auto it = parked_.find(id);
    if (it == parked_.end()) return;
    ::shutdown(it->second.fd, SHUT_RDWR);
    {
      std::lock_guard lock(guard_.mu_);
      ++guard_.cut_;
    }
    std::function<void()> fn = unpark_locked(id);
    // dispatch takes guard_.mu_ and the pool's lock, never mu_: no cycle.
    dispatch(id, std::move(fn));
  }

  void poll() {
    std::vector<char> peek(static_cast<std::size_t>(kParkedPeekBytes));
    std::vector<epoll_event> events(256);
    for (;;) {
      const int n = ::epoll_wait(epoll_, events.data(), static_cast<int>(events.size()), 200);
      std::lock_guard lock(mu_);
      if (stopping_) return;
      for (int i = 0; i < n; ++i) {
        const std::uint64_t id = events[i].data.u64;
        auto it = parked_.find(id);
        if (id == 0 || it == parked_.end()) continue;
        const ssize_t got =
            ::recv(it->second.fd, peek.data(), peek.size(), MSG_PEEK | MSG_DONTWAIT);
        const bool ready = got <= 0 ? !(got < 0 && (errno == EAGAIN || errno == EWOULDBLOCK))
                                    : request_ready(std::string_view(
                                          peek.data(), static_cast<std::size_t>(got)));
        if (ready) dispatch(id, unpark_locked(id));
      }
      // Heads that take too long are cut, as a thread's would be.
      const auto now = Clock::now();
      std::vector<std::uint64_t> late;
      {
        std::lock_guard glock(guard_.mu_);
        for (const auto& [id, p] : parked_) {
          auto c = guard_.conns_.find(id);
          if (c != guard_.conns_.end() &&
              std::chrono::duration<double>(now - c->second.since).count() >
                  guard_.limits_.head_seconds) {
            late.push_back(id);
          }
        }
      }
      for (std::uint64_t id : late) cut_locked(id);
    }
  }

  ConnectionGuard& guard_;
  httplib::ThreadPool pool_;
  int epoll_ = -1;
  int wake_ = -1;
  std::mutex mu_;  // parked_ and stopping_; taken before guard_.mu_
  std::map<std::uint64_t, Parked> parked_;
  bool stopping_ = false;
  std::thread poller_;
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

ConnectionGuard::Socket ConnectionGuard::find_new_socket_locked() const {
  if (port_ < 0) return {};
  // A registered connection's socket may be closed, and its number given to
  // the socket just accepted, before its registration ends: a socket is
  // known by its number and its inode, never by its number alone (that once
  // registered a new connection under an older one's socket, parked it on
  // the wrong descriptor, and its request waited head_seconds for a thread).
  std::set<std::pair<int, unsigned long>> known;
  for (const auto& [id, c] : conns_) known.emplace(c.fd, c.ino);
  std::vector<Socket> candidates;
  if (DIR* d = ::opendir("/proc/self/fd")) {
    while (dirent* e = ::readdir(d)) {
      char* end = nullptr;
      const long number = std::strtol(e->d_name, &end, 10);
      if (end == e->d_name || *end != '\0') continue;
      const int fd = static_cast<int>(number);
      const unsigned long ino = socket_inode(fd);
      if (ino == 0 || known.count({fd, ino})) continue;
      if (local_port(fd) == port_ && connected(fd)) candidates.push_back({fd, ino});
    }
    ::closedir(d);
  }
  // Only the listening thread accepts, and it registers each socket before
  // the next accept(): the one unknown socket of our port is the new one.
  // Several would mean a socket came in another way; guessing among them
  // parks a connection on another's socket, so none is taken (the
  // connection then goes to a thread at once, unparked).
  return candidates.size() == 1 ? candidates.front() : Socket{};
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
void ConnectionGuard::answered() {
  set_client_gone({});
  set_phase(Phase::kHead);
}

void ConnectionGuard::set_client_gone(std::function<void()> gone) {
  if (t_conn == 0) return;
  std::lock_guard lock(mu_);  // waits for a call of the previous one
  auto it = conns_.find(t_conn);
  if (it != conns_.end()) it->second.gone = std::move(gone);
}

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
      // Between a connection's close and the end of its registration, its
      // number may name the next connection's socket: that one is not ours.
      if (c.fd >= 0 && socket_inode(c.fd) != c.ino) continue;
      if (c.gone && c.fd >= 0 && client_hung_up(c.fd)) {
        // The handler's work is abandoned; it answers into a closed socket.
        std::function<void()> gone = std::move(c.gone);
        c.gone = nullptr;
        gone();
      }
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
