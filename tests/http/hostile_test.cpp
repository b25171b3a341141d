// Hostile and careless clients (the hardening issue): each test is one class
// of defect, tried with several payloads of the class, and failed before its
// fix. The server must answer a JSON 4xx naming the problem, and stay up.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/api_test_support.h"
#include "server/http/connection_guard.h"
#include "server/io/json_reader.h"

namespace gran_test {
namespace {

std::string nested(const std::string& open, const std::string& leaf, const std::string& close,
                   int depth) {
  std::string s;
  s.reserve(depth * (open.size() + close.size()) + leaf.size());
  for (int i = 0; i < depth; ++i) s += open;
  s += leaf;
  for (int i = 0; i < depth; ++i) s += close;
  return s;
}

// Class 1: deep nesting. 1e5 levels crashed the server (stack overflow in
// merge_patch and dump) on every body-taking route.
TEST(Hostile, DeeplyNestedBodiesAreRefusedByTheDepthLimit) {
  ServerGuard g;
  const std::string id = create(g, {{"preset", "panels4-C"}});
  const std::vector<std::string> bodies = {
      nested("{\"a\":", "1", "}", 100000),
      nested("[", "1", "]", 100000),
      "{\"cycles\":" + nested("[", "1", "]", 50000) + "}",
      "{\"config\":" + nested("{\"box\":", "{}", "}", 5000) + "}",
  };
  const std::vector<std::pair<std::string, std::string>> routes = {
      {"POST", "/api/sessions"},
      {"POST", "/api/phase-diagrams"},
      {"POST", "/api/sessions/" + id + "/run"},
      {"PATCH", "/api/sessions/" + id + "/config"},
  };
  for (const auto& [method, path] : routes) {
    for (const std::string& body : bodies) {
      SCOPED_TRACE(method + " " + path + " " + body.substr(0, 20));
      httplib::Client c = g.client();
      const Reply r = to_reply(method == "POST" ? c.Post(path, body, "application/json")
                                                : c.Patch(path, body, "application/json"));
      expect_error(r, 400);
      EXPECT_NE(r.text.find("nested deeper than"), std::string::npos) << r.text.substr(0, 300);
    }
  }
  EXPECT_EQ(get(g, "/api/health").status, 200);
}

// Class 4: numbers a double cannot hold gave 500 "out_of_range.406".
TEST(Hostile, NumbersOutOfTheRangeOfADoubleAre400) {
  ServerGuard g;
  const std::string big(400, '9');
  const std::vector<std::string> bodies = {
      "{\"config\": {\"drive\": {\"frequency\": 1e999}}}",
      "{\"config\": {\"box\": {\"width\": -1e400}}}", "{\"seed\": " + big + "}",
      "{\"config\": {\"species\": [{\"count\": " + big + "}]}}"};
  for (const std::string& body : bodies) {
    SCOPED_TRACE(body.substr(0, 60));
    const Reply r = post(g, "/api/sessions", body);
    expect_error(r, 400);
    EXPECT_NE(r.text.find("range"), std::string::npos) << r.text;
  }
}

// Class 3: tiny sampling intervals filled gigabytes in seconds, after which
// pause, DELETE and SIGTERM no longer took effect.
TEST(Hostile, SamplingDenserThanTheBoundIsRefused) {
  ServerGuard g;
  for (const json& body :
       {json{{"preset", "mft_solut-B"}, {"sample_every", 1e-7}},
        json{{"preset", "panels4-C"}, {"sample_every", 1e-6}},
        json{{"preset", "panels4-C"}, {"sample_every", 0.0}},
        json{{"preset", "panels4-C"}, {"sample_every", 1e300}}}) {
    SCOPED_TRACE(body.dump());
    const Reply r = post(g, "/api/sessions", body);
    expect_error(r, 400, "sample_every");
    EXPECT_NE(r.text.find("samples per unit"), std::string::npos) << r.text;
  }
  // The densest allowed sampling still pauses and deletes at once: a chunk
  // holds at most kMaxSamplesPerChunk samples.
  const std::string id = create(g, {{"preset", "mft_solut-B"}, {"sample_every", 1e-3}});
  ASSERT_EQ(post(g, "/api/sessions/" + id + "/run", json::object()).status, 200);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(post(g, "/api/sessions/" + id + "/pause", std::string()).status, 200);
  EXPECT_EQ(del(g, "/api/sessions/" + id).status, 204);
  // Not a timing test: minutes would mean the bound is gone (seconds are
  // the sanitizer build on a loaded machine).
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(60));
}

// Class 8: memory without a bound. A session stops at --max-samples; a
// config asks for at most --max-disks disks.
TEST(Hostile, SessionsAreBoundedInSamplesAndDisks) {
  gran::ServerOptions o = test_options();
  o.max_samples = 1500;
  o.max_disks = 5000;
  ServerGuard g(o);
  const std::string id = create(g, {{"preset", "mft_solut-B"}, {"sample_every", 0.01}});
  ASSERT_EQ(post(g, "/api/sessions/" + id + "/run", json::object()).status, 200);
  const json st = wait_until_stopped(g, id);
  EXPECT_EQ(st["state"], "paused");
  EXPECT_EQ(st["samples"].get<long long>(), 1500);  // exactly: its last chunk stops short
  EXPECT_TRUE(st["limit"].is_string());
  expect_error(post(g, "/api/sessions/" + id + "/run", json::object()), 409);
  // The event-driven engine too, sampled off the period (every 0.3 cycles).
  const std::string ed = create(g, {{"preset", "snapshot"}, {"sample_every", 0.3}});
  ASSERT_EQ(post(g, "/api/sessions/" + ed + "/run", json::object()).status, 200);
  const json se = wait_until_stopped(g, ed);
  EXPECT_EQ(se["state"], "paused");
  EXPECT_EQ(se["samples"].get<long long>(), 1500);
  const Reply big = post(g, "/api/sessions",
                         json{{"preset", "panels4-C"},
                              {"config", {{"species", {{{"count", 10000000}}, {{"count", 30}}}}}}});
  expect_error(big, 400, "config.species");
  EXPECT_NE(big.text.find("--max-disks"), std::string::npos) << big.text;
}

// Every path that sets a disk count is held to --max-disks before anything
// is built: a count written as a float, a PATCH of an idle session, a
// sweep's "set" and a sweep's axis (each was a way around it).
TEST(Hostile, NoPathAroundMaxDisks) {
  gran::ServerOptions o = test_options();
  o.max_disks = 5000;
  o.default_session = "none";
  ServerGuard g(o);
  const json floats = {{"preset", "panels4-C"},
                       {"config", {{"species", {{{"count", 6000.0}}, {{"count", 30}}}}}}};
  Reply r = post(g, "/api/sessions", floats);
  expect_error(r, 400, "config.species");
  EXPECT_NE(r.text.find("6030 disks"), std::string::npos) << r.text;

  const std::string id = create(g, {{"preset", "panels4-C"}});
  r = patch(g, "/api/sessions/" + id + "/config", {{"species", {{{"count", 4000000}}, {{"count", 30}}}}});
  expect_error(r, 400, "config.species");
  EXPECT_EQ(get(g, "/api/sessions/" + id + "/config").body["config"]["species"][0]["count"], 60)
      << "a refused PATCH changes nothing";

  const json sweep_set = {{"preset", "panels4-C"}, {"set", {"species.0.count=20000"}},
                          {"axes", {"drive.frequency=40,50"}}, {"cycles", 1}};
  expect_error(post(g, "/api/sweeps", sweep_set), 400, "set.species");
  // 6000 disks fit a 1000 cm tall box: only --max-disks refuses the point.
  const json sweep_axis = {{"preset", "panels4-C"}, {"set", {"box.height=1000"}},
                           {"axes", {"species.0.count=10,6000"}}, {"cycles", 1}};
  r = post(g, "/api/sweeps", sweep_axis);
  expect_error(r, 400, "axes");
  EXPECT_NE(r.text.find("--max-disks"), std::string::npos) << r.text;
  EXPECT_EQ(get(g, "/api/sweeps").body["sweeps"].size(), 0u) << "nothing queued";
}

// Analyses reserve their memory before they copy the series, from one
// budget (--analysis-mib): one that cannot fit is 503 with Retry-After,
// naming the budget; a bad parameter is refused before any of it; many at
// once answer 200 or 503, never 500, and the server stays up.
TEST(Hostile, AnalysesShareOneMemoryBudget) {
  gran::ServerOptions o = test_options();
  o.analysis_mib = 16;
  o.default_session = "none";
  ServerGuard g(o);
  const std::string id = create(g, {{"preset", "mft_solut-B"}, {"sample_every", 0.01}});
  ASSERT_EQ(post(g, "/api/sessions/" + id + "/run", json{{"cycles", 300}}).status, 200);
  ASSERT_EQ(wait_until_stopped(g, id)["state"], "finished");  // 30000 samples: ~30 MB estimated
  expect_error(get(g, "/api/sessions/" + id + "/analysis/spectrum?overlap=2"), 400, "overlap");
  httplib::Client c = g.client();
  auto r = c.Get(("/api/sessions/" + id + "/analysis/spectrum").c_str());
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503) << r->body;
  EXPECT_NE(r->body.find("--analysis-mib"), std::string::npos) << r->body;
  EXPECT_EQ(r->get_header_value("Retry-After"), "2");
}

TEST(Hostile, ManyConcurrentAnalysesNeverFailTheServer) {
  gran::ServerOptions o = test_options();
  o.analysis_mib = 64;  // about two of these at once
  o.default_session = "none";
  ServerGuard g(o);
  const std::string id = create(g, {{"preset", "mft_solut-B"}, {"sample_every", 0.01}});
  ASSERT_EQ(post(g, "/api/sessions/" + id + "/run", json{{"cycles", 300}}).status, 200);
  ASSERT_EQ(wait_until_stopped(g, id)["state"], "finished");
  std::atomic<int> ok{0}, busy{0}, other{0};
  std::vector<std::thread> clients;
  for (int k = 0; k < 12; ++k) {
    clients.emplace_back([&] {
      const Reply r = get(g, "/api/sessions/" + id + "/analysis/spectrum");
      (r.status == 200 ? ok : r.status == 503 ? busy : other)++;
    });
  }
  for (std::thread& t : clients) t.join();
  EXPECT_EQ(other.load(), 0);
  EXPECT_GE(ok.load(), 1);
  EXPECT_EQ(ok.load() + busy.load(), 12);
  EXPECT_EQ(get(g, "/api/health").status, 200);
}

// Class 8, the whole server: the series of all sessions together are
// bounded by --max-series-mib. Session a holds one block of samples; b runs
// without a limit until the two fill 1 MiB (far below --max-samples), then
// pauses with the reason; a run is refused while the memory is used up, and
// deleting b frees its share.
TEST(Hostile, TheSeriesOfAllSessionsAreBoundedTogether) {
  gran::ServerOptions o = test_options();
  o.max_series_mib = 1;
  o.default_session = "";
  ServerGuard g(o);
  // mft_solut-B at 100 samples per tau_s: 11 doubles a sample, so a block of
  // 4096 samples takes 360 kB and 1 MiB is reached at the third block.
  const std::string a = create(g, {{"preset", "mft_solut-B"}, {"sample_every", 0.01}});
  const std::string b = create(g, {{"preset", "mft_solut-B"}, {"sample_every", 0.01}});
  ASSERT_EQ(post(g, "/api/sessions/" + a + "/run", json{{"cycles", 20}}).status, 200);
  EXPECT_EQ(wait_until_stopped(g, a)["state"], "finished");
  ASSERT_EQ(post(g, "/api/sessions/" + b + "/run", json::object()).status, 200);
  const json sb = wait_until_stopped(g, b);
  EXPECT_EQ(sb["state"], "paused");
  // b stopped once the blocks of a and b passed 1 MiB: within one chunk
  // (<= 20000 samples) of its second block, far below --max-samples (2e6).
  EXPECT_GT(sb["samples"].get<long long>(), 4096);
  EXPECT_LE(sb["samples"].get<long long>(), 2 * 4096 + 20000);
  EXPECT_NE(sb["limit"].get<std::string>().find("--max-series-mib"), std::string::npos) << sb;
  const Reply refused = post(g, "/api/sessions/" + a + "/run", json{{"cycles", 1}});
  expect_error(refused, 409);
  EXPECT_NE(refused.text.find("--max-series-mib"), std::string::npos) << refused.text;
  // Deleting b frees its blocks: a runs again.
  ASSERT_EQ(del(g, "/api/sessions/" + b).status, 204);
  const Reply again = post(g, "/api/sessions/" + a + "/run", json{{"cycles", 1}});
  EXPECT_EQ(again.status, 200) << again.text;
}

// Class 5: physical parameters without a sane range (1e308 Hz or 1e-300 Hz,
// where no cycle ever completes, were accepted).
TEST(Hostile, PhysicalParametersHaveRanges) {
  ServerGuard g;
  for (const auto& [field, config] : std::vector<std::pair<std::string, json>>{
           {"config.drive.frequency", {{"drive", {{"frequency", 1e308}}}}},
           {"config.drive.frequency", {{"drive", {{"frequency", 1e-300}}}}},
           {"config.drive.amplitude", {{"drive", {{"amplitude", 1e9}}}}},
           {"config.gravity", {{"gravity", 1e300}}},
           {"config.box.width", {{"box", {{"width", 1e200}}}}},
           {"config.initial.temperature", {{"initial", {{"temperature", 1e300}}}}},
           {"config.drive.scale", {{"drive", {{"scale", 1e5}}}}}}) {
    SCOPED_TRACE(config.dump());
    expect_error(post(g, "/api/sessions", json{{"preset", "panels4-C"}, {"config", config}}), 400,
                 field);
  }
  for (const auto& [field, config] : std::vector<std::pair<std::string, json>>{
           {"config.R_MF", {{"R_MF", 1e300}}},
           {"config.t_end", {{"t_end", 1e300}}},
           {"config.tau_s", {{"tau_s", 1e-300}}}}) {
    SCOPED_TRACE(config.dump());
    expect_error(post(g, "/api/sessions", json{{"preset", "mft_solut-B"}, {"config", config}}), 400,
                 field);
  }
}

// One raw request on a fresh connection (no client library normalizing it);
// returns the status code of the answer (0 if none came).
int raw_status(int port, const std::string& request) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return 0;
  }
  timeval tv{10, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  ::send(fd, request.data(), request.size(), MSG_NOSIGNAL);
  char buf[256] = {};
  const ssize_t n = ::recv(fd, buf, sizeof buf - 1, 0);
  ::close(fd);
  if (n < 12) return 0;
  return std::atoi(buf + 9);  // "HTTP/1.1 400 ..."
}

// Class 12: HTTP framing RFC 9112 says to refuse (they were accepted: a
// Content-Length of "abc" read as 0 answered 201). Class 9: chunked bodies,
// which bypassed --max-body-mib (a 1 GiB chunked POST answered 201).
TEST(Hostile, BadFramingAndChunkedBodiesAreRefused) {
  ServerGuard g;
  const std::string head =
      "POST /api/sessions HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n";
  const std::string body = "{\"preset\": \"panels4-C\"}";
  const std::string n = std::to_string(body.size());
  EXPECT_EQ(raw_status(g.port(), head + "Content-Length: abc\r\n\r\n" + body), 400);
  EXPECT_EQ(raw_status(g.port(), head + "Content-Length: -5\r\n\r\n" + body), 400);
  EXPECT_EQ(raw_status(g.port(), head + "Content-Length: " + n + "\r\nContent-Length: 3\r\n\r\n" + body), 400);
  EXPECT_EQ(raw_status(g.port(), head + "Content-Length: " + n +
                                     "\r\nTransfer-Encoding: chunked\r\n\r\n" + body), 400);
  std::string nul = head + "X-Note: a";
  nul += '\0';
  nul += "b\r\nContent-Length: " + n + "\r\n\r\n" + body;
  EXPECT_EQ(raw_status(g.port(), nul), 400);
  char hex[16];
  std::snprintf(hex, sizeof hex, "%zx", body.size());
  EXPECT_EQ(raw_status(g.port(), head + "Transfer-Encoding: chunked\r\n\r\n" + hex + "\r\n" +
                                     body + "\r\n0\r\n\r\n"),
            411);
  // A well-framed request still works, and the server stayed up.
  EXPECT_EQ(raw_status(g.port(), head + "Content-Length: " + n + "\r\nConnection: close\r\n\r\n" + body), 201);
  EXPECT_EQ(get(g, "/api/health").status, 200);
}

// Class 10: slowloris. As many connections as --threads, each sending one
// header byte every 300 ms, held every thread for ever; /api/health never
// answered. The connection guard cuts heads that take too long, and sooner
// when half of the threads wait for heads. (Not a timing test: the bound of
// 30 s is far above the guard's 1-10 s; before the guard it never answered.)
TEST(Hostile, SlowClientsCannotHoldEveryThread) {
  gran::ServerOptions o = test_options();
  o.threads = 4;
  ServerGuard g(o);
  std::atomic<bool> stop{false};
  std::vector<std::thread> slow;
  for (int k = 0; k < 8; ++k) {
    slow.emplace_back([&, k] {
      const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
      sockaddr_in addr{};
      addr.sin_family = AF_INET;
      addr.sin_port = htons(static_cast<std::uint16_t>(g.port()));
      addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
      if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) return;
      const std::string head = "GET /api/health HTTP/1.1\r\nX-Slow-" + std::to_string(k) + ": " +
                               std::string(400, 'a');
      for (std::size_t i = 0; i < head.size() && !stop; ++i) {
        if (::send(fd, &head[i], 1, MSG_NOSIGNAL) <= 0) break;  // cut: done
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
      }
      ::close(fd);
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  httplib::Client c("127.0.0.1", g.port());
  c.set_read_timeout(30, 0);
  c.set_connection_timeout(30, 0);
  const auto res = c.Get("/api/health");
  stop = true;
  for (std::thread& t : slow) t.join();
  ASSERT_TRUE(res) << httplib::to_string(res.error());
  EXPECT_EQ(res->status, 200);
}

int dial(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (fd >= 0 && ::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// Room for `wanted` more descriptors in this process (tests and server
// share it): the soft limit is raised towards the hard one.
bool room_for_descriptors(rlim_t wanted) {
  rlimit r{};
  if (::getrlimit(RLIMIT_NOFILE, &r) != 0) return false;
  if (r.rlim_cur < wanted && r.rlim_cur < r.rlim_max) {
    r.rlim_cur = std::min<rlim_t>(r.rlim_max, wanted);
    ::setrlimit(RLIMIT_NOFILE, &r);
    ::getrlimit(RLIMIT_NOFILE, &r);
  }
  return r.rlim_cur >= wanted;
}

// Class 28: idle and trickling connections each held an HTTP thread until
// the guard cut it (1 s when crowded): 1,000 of them queued /api/health
// behind ~30 s of cuts on 32 threads (an estimate from the guard's rule, not
// measured). They are parked now (a poller, not a
// thread, waits for their heads), and health answers while all of them are
// open. (Not a timing test: 10 s per answer is far above the few ms of an
// unloaded health; before parking, by the same rule, the first answer
// would wait ~1000 / 12 s on this test's 12 threads.)
TEST(Hostile, IdleAndTricklingConnectionsHoldNoThread) {
  constexpr int kIdle = 500;
  constexpr int kTrickling = 500;
  if (!room_for_descriptors(kIdle + kTrickling + 256)) {
    GTEST_SKIP() << "RLIMIT_NOFILE's hard limit leaves no room for 1,000 connections";
  }
  ServerGuard g;
  std::vector<int> idle;
  for (int k = 0; k < kIdle; ++k) idle.push_back(dial(g.port()));
  std::vector<int> trickling;
  for (int k = 0; k < kTrickling; ++k) trickling.push_back(dial(g.port()));
  std::atomic<bool> stop{false};
  std::thread trickle([&] {
    const std::string head = "GET /api/health HTTP/1.1\r\nX-Slow: " + std::string(400, 'a');
    for (std::size_t i = 0; i < head.size() && !stop; ++i) {
      for (int fd : trickling) {
        if (fd >= 0) ::send(fd, &head[i], 1, MSG_NOSIGNAL | MSG_DONTWAIT);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (int k = 0; k < 20; ++k) {
    httplib::Client c("127.0.0.1", g.port());
    c.set_read_timeout(10, 0);
    c.set_connection_timeout(10, 0);
    const auto res = c.Get("/api/health");
    ASSERT_TRUE(res) << "answer " << k << ": " << httplib::to_string(res.error());
    EXPECT_EQ(res->status, 200);
  }
  // A request whose body comes 300 ms after its head waits parked, whole.
  const int fd = dial(g.port());
  const std::string body = "{\"preset\": \"panels4-C\"}";
  const std::string head =
      "POST /api/sessions HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
      "Connection: close\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n";
  ::send(fd, head.data(), head.size(), MSG_NOSIGNAL);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::send(fd, body.data(), body.size(), MSG_NOSIGNAL);
  timeval tv{10, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  char buf[64] = {};
  const ssize_t n = ::recv(fd, buf, sizeof buf - 1, 0);
  ::close(fd);
  ASSERT_GE(n, 12);
  EXPECT_EQ(std::atoi(buf + 9), 201) << buf;
  stop = true;
  trickle.join();
  for (int f : idle) ::close(f);
  for (int f : trickling) ::close(f);
}

// What the poller waits for before a thread takes a connection.
TEST(Hostile, AParkedRequestIsReadyWhenItsHeadAndBodyHaveArrived) {
  using gran::request_ready;
  EXPECT_FALSE(request_ready(""));
  EXPECT_FALSE(request_ready("GET / HTTP/1.1\r\nHost: x\r\n"));
  EXPECT_TRUE(request_ready("GET / HTTP/1.1\r\nHost: x\r\n\r\n"));
  const std::string post = "POST /api/sessions HTTP/1.1\r\ncontent-LENGTH:  5\r\n\r\n";
  EXPECT_FALSE(request_ready(post + "{\"a\""));
  EXPECT_TRUE(request_ready(post + "{\"a\"}"));
  // A client waiting for 100 Continue, a body larger than the peek, and a
  // length httplib will refuse all go to a thread at once.
  EXPECT_TRUE(request_ready("POST / HTTP/1.1\r\nExpect: 100-continue\r\nContent-Length: 9\r\n\r\n"));
  EXPECT_TRUE(request_ready("POST / HTTP/1.1\r\nContent-Length: 99999999999999999999\r\n\r\n"));
  EXPECT_TRUE(request_ready("POST / HTTP/1.1\r\nContent-Length: abc\r\n\r\n"));
  EXPECT_TRUE(request_ready(std::string(gran::kParkedPeekBytes, 'a')));
}

// Class 16: %2F decoded before routing (/api/sessions/s1%2fconfig answered 200).
TEST(Hostile, EncodedSlashesInPathsAreRefused) {
  ServerGuard g;
  for (const char* path : {"/api/sessions/s1%2fconfig", "/api/sessions/s1%2Fconfig",
                           "/api%2fhealth", "/api/sessions/s1%5cconfig", "/api/health%00"}) {
    SCOPED_TRACE(path);
    expect_error(get(g, path), 400, "path");
  }
  EXPECT_EQ(get(g, "/api/sessions/s1/config").status, 200);
}

// Class 15: the web root served everything in it (package.json,
// node_modules) and followed symbolic links.
TEST(Hostile, OnlyThePagesOwnFilesAreServed) {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / ("gran_webroot_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "js");
  fs::create_directories(root / "node_modules" / "uplot" / "dist");
  std::ofstream(root / "index.html") << "<html></html>";
  std::ofstream(root / "style.css") << "body{}";
  std::ofstream(root / "package.json") << "{}";
  std::ofstream(root / "js" / "app.js") << "export {};";
  std::ofstream(root / "node_modules" / "uplot" / "dist" / "uPlot.esm.js") << "export {};";
  std::ofstream(root / "node_modules" / "uplot" / "package.json") << "{}";
  fs::create_symlink("/etc/hostname", root / "js" / "leak.js");
  gran::ServerOptions o = test_options();
  o.web_root = root.string();
  ServerGuard g(o);
  for (const char* ok : {"/", "/index.html", "/style.css", "/js/app.js",
                         "/node_modules/uplot/dist/uPlot.esm.js"}) {
    EXPECT_EQ(get(g, ok).status, 200) << ok;
  }
  for (const char* no : {"/package.json", "/node_modules/uplot/package.json", "/js/leak.js",
                         "/js/../package.json", "/.git/config", "/js/app.js.map"}) {
    EXPECT_EQ(get(g, no).status, 404) << no;
  }
  g.stop();
  fs::remove_all(root);
}

// The page linked docs/reproduction.md as text the server did not serve
// (404). The documentation is served read-only under /docs/: top-level
// Markdown, figures and notebooks, never another file of the tree, never
// through a symbolic link.
TEST(Hostile, TheDocsAreServedAndNothingElseOfTheTree) {
  namespace fs = std::filesystem;
  const fs::path docs = fs::temp_directory_path() / ("gran_docs_" + std::to_string(::getpid()));
  fs::remove_all(docs);
  fs::create_directories(docs / "figures");
  std::ofstream(docs / "reproduction.md") << "# Reproduction\n";
  std::ofstream(docs / "figures" / "fig_a.png") << "\x89PNG";
  std::ofstream(docs / "notes.sh") << "echo no";
  fs::create_symlink("/etc/hostname", docs / "leak.md");
  ::setenv("GRAN_DOCS_DIR", docs.c_str(), 1);
  {
    ServerGuard g;
    const Reply md = get(g, "/docs/reproduction.md");
    EXPECT_EQ(md.status, 200);
    EXPECT_EQ(md.text, "# Reproduction\n");
    EXPECT_NE(md.headers.find("Content-Type")->second.find("text/plain"), std::string::npos);
    EXPECT_EQ(get(g, "/docs/figures/fig_a.png").headers.find("Content-Type")->second, "image/png");
    for (const char* no : {"/docs/leak.md", "/docs/notes.sh", "/docs/../CMakeLists.txt",
                           "/docs/missing.md", "/docs/figures/../reproduction.md", "/docs/"}) {
      EXPECT_EQ(get(g, no).status, 404) << no;
    }
  }
  ::unsetenv("GRAN_DOCS_DIR");
  fs::remove_all(docs);
}

// Class 13: a JSON body sent as a form (curl -d's default) over 8 KiB got a
// 413 saying "larger than 64 MiB"; the message now names the form limit.
// A body is JSON: one labelled as a form (curl -d without -H) is refused
// before it is read, with the header that would make it pass.
TEST(Hostile, AFormLabelledBodyIsRefusedBeforeItIsRead) {
  ServerGuard g;
  const std::string body = "{\"preset\": \"panels4-C\", \"pad\": \"" + std::string(9000, 'x') + "\"}";
  const Reply r =
      to_reply(g.client().Post("/api/sessions", body, "application/x-www-form-urlencoded"));
  expect_error(r, 415, "Content-Type");
  EXPECT_NE(r.text.find("application/json"), std::string::npos) << r.text;
}

// The depth limit itself: the deepest document granserve writes (a saved
// state) is far inside it; one level past it is refused.
TEST(Hostile, ParseJsonTextTakesDocumentsUpToTheLimit) {
  using gran::kMaxJsonDepth;
  using gran::parse_json_text;
  EXPECT_NO_THROW(parse_json_text(nested("[", "1", "]", kMaxJsonDepth), "x"));
  EXPECT_THROW(parse_json_text(nested("[", "1", "]", kMaxJsonDepth + 1), "x"), gran::FieldError);
  try {
    parse_json_text("{\"a\": 1e999}", "body");
    FAIL();
  } catch (const gran::FieldError& e) {
    EXPECT_NE(std::string(e.what()).find("body: a number out of the range"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace gran_test
