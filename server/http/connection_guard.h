// Bounds on slow clients (slowloris): httplib 0.11 times out each read, not a
// request, so a client sending one header byte every 2 s holds an HTTP
// thread for ever, and as many such clients as --threads block every route.
//
// The guard wraps httplib's thread pool. Each accepted connection is
// registered with its socket, and its request moves through
//   waiting for a head -> reading the body -> handled -> waiting ...
// (the pre-routing handler marks the head, the route wrapper the start of
// the handler, the logger the end of the answer; an event stream is exempt
// once it streams). A watchdog shuts a connection's socket down (so that
// httplib's read fails and the thread comes back) when
//   - its request head has not arrived within `head_seconds` of the
//     connection's start or of its previous answer,
//   - its body has not arrived within `body_seconds` of its head,
//   - or, with more than half of the threads waiting for heads, it has been
//     waiting longer than `crowded_seconds`: a share of the threads always
//     stays free for clients that send their request at once.
//
// Before a thread takes a connection, it is parked: a poller thread
// (epoll, edge-triggered) peeks at what has arrived and hands the connection
// to the pool only once its request head is complete, with the body when it
// is small enough to wait in the kernel's buffer (kParkedPeekBytes). Idle and
// trickling connections then cost a file descriptor, not a thread: 1,000 of
// them leave /api/health as quick as without them. A parked connection
// whose head has not arrived within `head_seconds` is shut down; at most
// `max_parked` are parked (the oldest is cut for a new one).
#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string_view>
#include <thread>

#include <httplib.h>

namespace gran {

struct ConnectionLimits {
  double head_seconds = 10.0;
  double body_seconds = 60.0;
  double crowded_seconds = 1.0;
  int max_parked = 4096;
};

/// How much of a parked connection's input is peeked at: a head with a body
/// up to this size is handed to a thread whole.
inline constexpr int kParkedPeekBytes = 64 * 1024;

/// Whether `peeked` (the first bytes of a connection's input, at most
/// kParkedPeekBytes) is enough for a thread to take the connection: a whole
/// head and its Content-Length body, or more than the peek can hold.
bool request_ready(std::string_view peeked);

class ConnectionGuard {
 public:
  ConnectionGuard(int threads, ConnectionLimits limits);
  ~ConnectionGuard();
  ConnectionGuard(const ConnectionGuard&) = delete;
  ConnectionGuard& operator=(const ConnectionGuard&) = delete;

  /// The port whose accepted sockets are guarded (set once bound).
  void set_port(int port);
  /// A task queue for httplib's new_task_queue (one per listen()).
  httplib::TaskQueue* make_queue();

  // Called on the connection's own thread.
  void head_received();  ///< pre-routing: the head is in, the body follows
  void handling();       ///< the route's handler starts (the body is in)
  void streaming();      ///< an event stream: no deadline any more
  void answered();       ///< the logger: the answer is out; keep-alive waits
  /// While this connection's handler runs, `gone` is called (once, on the
  /// watchdog's thread, within ~0.2 s) if its client hangs up; an empty
  /// function clears it (so do the answer and the connection's end).
  void set_client_gone(std::function<void()> gone);

  /// Connections cut so far (for tests and the load benchmark).
  int cut() const;

 private:
  class Queue;
  enum class Phase { kParked, kQueued, kHead, kBody, kHandling, kStreaming };
  // A socket is named by its descriptor and its inode: a descriptor number
  // is reused as soon as it is closed, an open socket's inode is its own.
  struct Socket {
    int fd = -1;
    unsigned long ino = 0;
  };
  struct Conn {
    int fd = -1;
    unsigned long ino = 0;  // the socket's inode (see Socket)
    Phase phase = Phase::kHead;
    std::chrono::steady_clock::time_point since;
    bool cut = false;
    std::function<void()> gone;  // see set_client_gone
  };
  Socket find_new_socket_locked() const;
  void watch();
  void set_phase(Phase phase);

  const int threads_;
  const ConnectionLimits limits_;
  int port_ = -1;
  mutable std::mutex mu_;
  std::map<std::uint64_t, Conn> conns_;  // by registration number
  std::uint64_t next_ = 1;
  int cut_ = 0;
  bool stop_ = false;
  std::condition_variable cv_;
  std::thread watchdog_;
};

}  // namespace gran
