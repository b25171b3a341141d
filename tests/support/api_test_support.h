// Helpers of the in-process HTTP tests: a server on a free loopback port for
// the length of a test, JSON calls, polling a session until it stops.
#pragma once

#include <chrono>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "server/http/http_server.h"

namespace gran_test {

using nlohmann::json;

inline gran::ServerOptions test_options() {
  gran::ServerOptions o;
  o.port = 0;
  o.web_root = std::string(GRAN_SOURCE_DIR) + "/web";
  o.presets_dir = std::string(GRAN_SOURCE_DIR) + "/assets/presets";
  o.threads = 12;
  return o;
}

/// A fresh directory granserve-NAME-PID under the system's temporary one,
/// removed with everything in it when the test ends (failed or not).
class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(std::filesystem::temp_directory_path() /
              ("granserve-" + name + "-" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// test_options() keeping its sessions, sweeps and phase diagrams in `dir`.
inline gran::ServerOptions with_data_dir(const std::filesystem::path& dir) {
  gran::ServerOptions o = test_options();
  o.data_dir = dir.string();
  return o;
}

class ServerGuard {
 public:
  explicit ServerGuard(gran::ServerOptions options = test_options()) : server_(options) {
    port_ = server_.bind();
    thread_ = std::thread([this] { server_.listen(); });
    server_.wait_until_ready();
  }
  ~ServerGuard() { stop(); }
  void stop() {
    if (!thread_.joinable()) return;
    server_.stop();
    thread_.join();
  }
  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(60, 0);
    return c;
  }
  int port() const { return port_; }
  gran::HttpServer& server() { return server_; }

 private:
  gran::HttpServer server_;
  int port_ = 0;
  std::thread thread_;
};

struct Reply {
  int status = 0;
  json body;
  std::string text;
  httplib::Headers headers;
};

inline Reply to_reply(const httplib::Result& res) {
  Reply r;
  if (!res) {
    ADD_FAILURE() << "no HTTP response: " << httplib::to_string(res.error());
    return r;
  }
  r.status = res->status;
  r.text = res->body;
  r.headers = res->headers;
  if (res->get_header_value("Content-Type").find("json") != std::string::npos) {
    r.body = json::parse(res->body, nullptr, false);
  }
  return r;
}

inline Reply get(const ServerGuard& g, const std::string& path) {
  return to_reply(g.client().Get(path.c_str()));
}
inline Reply post(const ServerGuard& g, const std::string& path, const std::string& body) {
  return to_reply(g.client().Post(path.c_str(), body, "application/json"));
}
inline Reply post(const ServerGuard& g, const std::string& path, const json& body) {
  return post(g, path, body.dump());
}
inline Reply patch(const ServerGuard& g, const std::string& path, const json& body) {
  return to_reply(g.client().Patch(path.c_str(), body.dump(), "application/json"));
}
inline Reply del(const ServerGuard& g, const std::string& path) {
  return to_reply(g.client().Delete(path.c_str()));
}

/// The id of a new session of `body`; fails the test unless 201.
inline std::string create(const ServerGuard& g, const json& body) {
  const Reply r = post(g, "/api/sessions", body);
  EXPECT_EQ(r.status, 201) << r.text;
  return r.body.value("id", "");
}

/// Polls the session until its state is not "running" (at most 60 s: the
/// sanitizer build is slow); returns the last status.
inline json wait_until_stopped(const ServerGuard& g, const std::string& id) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  json status;
  while (std::chrono::steady_clock::now() < deadline) {
    status = get(g, "/api/sessions/" + id).body;
    if (status.value("state", "") != "running") return status;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ADD_FAILURE() << "session " << id << " still running after 60 s";
  return status;
}

/// Polls until `pred(status)` holds (at most 60 s).
inline json wait_for(const ServerGuard& g, const std::string& id,
                     const std::function<bool(const json&)>& pred) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  json status;
  while (std::chrono::steady_clock::now() < deadline) {
    status = get(g, "/api/sessions/" + id).body;
    if (pred(status)) return status;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ADD_FAILURE() << "condition not reached for session " << id << ": " << status.dump();
  return status;
}

/// Expects a JSON error of `status` whose field is `field` (empty: any).
inline void expect_error(const Reply& r, int status, const std::string& field = "") {
  EXPECT_EQ(r.status, status) << r.text;
  ASSERT_TRUE(r.body.is_object()) << r.text;
  ASSERT_TRUE(r.body.contains("error")) << r.text;
  EXPECT_EQ(r.body["error"]["code"], status) << r.text;
  EXPECT_FALSE(r.body["error"]["message"].get<std::string>().empty());
  if (!field.empty()) {
    EXPECT_EQ(r.body["error"]["field"], field) << r.text;
  }
}

}  // namespace gran_test

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

namespace gran_test {

/// A TCP client that sends one request and then reads only when asked: a
/// slow (or stuck) stream consumer. Its receive buffer is small so that the
/// server's writes back up quickly.
class RawClient {
 public:
  RawClient(int port, const std::string& request) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    int small = 4096;
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<std::uint16_t>(port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
    if (connected_) {
      connected_ = ::send(fd_, request.data(), request.size(), MSG_NOSIGNAL) ==
                   static_cast<ssize_t>(request.size());
    }
  }
  ~RawClient() { close(); }
  bool connected() const { return connected_; }
  /// Reads what is there (waits up to timeout_ms for the first byte).
  std::string read_some(int timeout_ms = 2000) {
    timeval tv{timeout_ms / 1000, (timeout_ms % 1000) * 1000};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    char buf[4096];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
  }
  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

inline std::string stream_request(const std::string& path) {
  return "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nAccept: text/event-stream\r\n\r\n";
}

/// One server-sent event.
struct SseEvent {
  std::string event = "message";
  std::string id;
  std::string data;
};

/// Parses complete events out of `buffer`, leaving a partial one in it.
inline std::vector<SseEvent> take_events(std::string& buffer) {
  std::vector<SseEvent> out;
  std::size_t end;
  while ((end = buffer.find("\n\n")) != std::string::npos) {
    const std::string block = buffer.substr(0, end);
    buffer.erase(0, end + 2);
    SseEvent e;
    bool any = false;
    std::size_t pos = 0;
    while (pos <= block.size()) {
      std::size_t nl = block.find('\n', pos);
      if (nl == std::string::npos) nl = block.size();
      const std::string line = block.substr(pos, nl - pos);
      pos = nl + 1;
      if (line.rfind("id: ", 0) == 0) e.id = line.substr(4), any = true;
      if (line.rfind("data: ", 0) == 0) e.data = line.substr(6), any = true;
      if (line.rfind("event: ", 0) == 0) e.event = line.substr(7), any = true;
    }
    if (any && !e.data.empty()) out.push_back(e);
  }
  return out;
}

/// Reads the stream at `path` until `enough(events)` holds (or 60 s pass).
inline std::vector<SseEvent> read_stream(const ServerGuard& g, const std::string& path,
                                         const std::function<bool(const std::vector<SseEvent>&)>& enough,
                                         httplib::Headers headers = {}) {
  std::vector<SseEvent> events;
  std::string buffer;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  httplib::Client c = g.client();
  c.Get(path.c_str(), headers, [&](const char* data, std::size_t len) {
    buffer.append(data, len);
    for (SseEvent& e : take_events(buffer)) events.push_back(std::move(e));
    return !enough(events) && std::chrono::steady_clock::now() < deadline;
  });
  return events;
}

/// The sample events only.
inline std::vector<SseEvent> samples_of(const std::vector<SseEvent>& events) {
  std::vector<SseEvent> out;
  for (const SseEvent& e : events) {
    if (e.event == "message") out.push_back(e);
  }
  return out;
}

}  // namespace gran_test
