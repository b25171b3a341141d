// The event stream (GET /api/sessions/{id}/stream): order, resumption with
// Last-Event-ID, live delivery, and that slow, stuck or vanished clients never
// block the simulation or the server.
#include "tests/support/api_test_support.h"

#include <algorithm>

namespace {

using namespace gran_test;

std::size_t count_samples(const std::vector<SseEvent>& events) {
  return samples_of(events).size();
}

TEST(HttpStream, DeliversSamplesInOrderFromSince) {
  ServerGuard g;
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 20}}).status, 200);
  wait_until_stopped(g, "s1");
  const auto events = read_stream(g, "/api/sessions/s1/stream?since=5",
                                  [](const auto& ev) { return count_samples(ev) >= 15; });
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().event, "status");
  EXPECT_EQ(json::parse(events.front().data)["state"], "finished");
  const auto samples = samples_of(events);
  ASSERT_EQ(samples.size(), 15u);
  const json occ = get(g, "/api/sessions/s1/occupation?since=5").body["samples"];
  for (std::size_t i = 0; i < samples.size(); ++i) {
    EXPECT_EQ(samples[i].id, std::to_string(5 + i));
    // The stream carries exactly what /occupation returns.
    EXPECT_EQ(json::parse(samples[i].data), occ[i]);
  }
}

// ?every=k decimates a series for a chart: the samples whose index is a
// multiple of k, the same in /occupation (JSON and CSV) and the stream;
// `next` still counts the samples scanned, so paging is unchanged.
TEST(HttpStream, EveryKeepsTheSamplesWhoseIndexIsAMultiple) {
  ServerGuard g;
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 30}}).status, 200);
  wait_until_stopped(g, "s1");
  const json all = get(g, "/api/sessions/s1/occupation").body;
  ASSERT_EQ(all["samples"].size(), 30u);
  const json dec = get(g, "/api/sessions/s1/occupation?since=3&every=4").body;
  EXPECT_EQ(dec["next"], 30);
  ASSERT_EQ(dec["samples"].size(), 7u);  // 4, 8, ..., 28
  for (std::size_t k = 0; k < dec["samples"].size(); ++k) {
    EXPECT_EQ(dec["samples"][k], all["samples"][4 * (k + 1)]);
  }
  // Paging: a limit scans that many samples, whatever `every` keeps of them.
  const json page = get(g, "/api/sessions/s1/occupation?since=0&limit=10&every=4").body;
  EXPECT_EQ(page["next"], 10);
  EXPECT_EQ(page["samples"].size(), 3u);  // 0, 4, 8
  const std::string csv = get(g, "/api/sessions/s1/occupation?every=10&format=csv").text;
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 3) << csv;  // header, 0, 10, 20
  const auto events = read_stream(g, "/api/sessions/s1/stream?since=1&every=5",
                                  [](const auto& ev) { return count_samples(ev) >= 5; });
  const auto samples = samples_of(events);
  ASSERT_EQ(samples.size(), 5u);  // 5, 10, 15, 20, 25
  for (std::size_t k = 0; k < samples.size(); ++k) {
    EXPECT_EQ(samples[k].id, std::to_string(5 * (k + 1)));
    EXPECT_EQ(json::parse(samples[k].data), all["samples"][5 * (k + 1)]);
  }
  expect_error(get(g, "/api/sessions/s1/occupation?every=0"), 400, "every");
  expect_error(get(g, "/api/sessions/s1/occupation?every=abc"), 400, "every");
  expect_error(get(g, "/api/sessions/s1/stream?every=2000000"), 400, "every");
}

TEST(HttpStream, ResumesAfterLastEventId) {
  ServerGuard g;
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 12}}).status, 200);
  wait_until_stopped(g, "s1");
  // An EventSource reconnects with its original URL and Last-Event-ID: the
  // header wins over ?since.
  const auto events =
      read_stream(g, "/api/sessions/s1/stream?since=0",
                  [](const auto& ev) { return count_samples(ev) >= 2; }, {{"Last-Event-ID", "9"}});
  const auto samples = samples_of(events);
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(samples[0].id, "10");
  EXPECT_EQ(samples[1].id, "11");
  expect_error(get(g, "/api/sessions/s1/stream?since=x"), 400, "since");
}

TEST(HttpStream, SamplesArriveLiveWithStatusAndChangeEvents) {
  ServerGuard g;
  std::thread runner([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    post(g, "/api/sessions/s1/run", json::object());
    wait_for(g, "s1", [](const json& s) { return s["samples"].get<int>() >= 3; });
    patch(g, "/api/sessions/s1/config", json{{"drive", {{"amplitude", 0.3}}}});
  });
  bool saw_change = false;
  const auto events = read_stream(g, "/api/sessions/s1/stream", [&](const auto& ev) {
    for (const SseEvent& e : ev) saw_change = saw_change || e.event == "change";
    return saw_change && count_samples(ev) >= 10;
  });
  runner.join();
  post(g, "/api/sessions/s1/pause", json::object());
  EXPECT_TRUE(saw_change);
  const auto samples = samples_of(events);
  ASSERT_GE(samples.size(), 10u);
  for (std::size_t i = 0; i < samples.size(); ++i) EXPECT_EQ(samples[i].id, std::to_string(i));
  bool saw_running = false;
  for (const SseEvent& e : events) {
    if (e.event == "status" && json::parse(e.data)["state"] == "running") saw_running = true;
  }
  EXPECT_TRUE(saw_running);
}

TEST(HttpStream, StuckClientNeverBlocksTheSimulation) {
  ServerGuard g;
  // A backlog of samples bigger than the socket buffers, then a client that
  // asks for all of it and never reads.
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 3000}}).status, 200);
  wait_until_stopped(g, "s1");
  RawClient stuck(g.port(), stream_request("/api/sessions/s1/stream?since=0"));
  ASSERT_TRUE(stuck.connected());
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(g.server().open_streams(), 1);
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 3000}}).status, 200);
  const json s = wait_until_stopped(g, "s1");
  EXPECT_EQ(s["state"], "finished");
  EXPECT_EQ(s["samples"], 6000);
  // The rest of the API stays responsive meanwhile.
  EXPECT_EQ(get(g, "/api/health").status, 200);
  EXPECT_EQ(get(g, "/api/sessions/s1/occupation?since=5990").body["samples"].size(), 10u);
}

TEST(HttpStream, VanishedClientReleasesItsStream) {
  ServerGuard g;
  {
    RawClient gone(g.port(), stream_request("/api/sessions/s1/stream"));
    ASSERT_TRUE(gone.connected());
    EXPECT_NE(gone.read_some().find("200"), std::string::npos);
  }  // closed without a word
  // The next write fails and frees the HTTP thread.
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json::object()).status, 200);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (g.server().open_streams() > 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(g.server().open_streams(), 0);
  EXPECT_EQ(post(g, "/api/sessions/s1/pause", json::object()).status, 200);
}

// A browser tab closed on an idle session: nothing is written to its stream
// for 15 s (the keepalive), and a write was the only way to notice; the
// connection guard's hang-up watch frees it within a poll. With the few
// streams a server has, a test page that opened and closed a few tabs got
// 503 for its next stream.
TEST(HttpStream, AClientThatGoesFromAnIdleSessionFreesItsStreamAtOnce) {
  gran::ServerOptions o = test_options();
  o.threads = 4;  // at most 2 streams
  ServerGuard g(o);
  for (int round = 0; round < 3; ++round) {
    {
      RawClient a(g.port(), stream_request("/api/sessions/s1/stream"));
      RawClient b(g.port(), stream_request("/api/sessions/s1/stream"));
      ASSERT_FALSE(a.read_some().empty());
      ASSERT_FALSE(b.read_some().empty());
      EXPECT_EQ(g.server().open_streams(), 2);
    }  // both closed, the session idle: no write would come for 15 s
    // The watchdog looks every 0.2 s and the stream every 0.25 s; 5 s is
    // far below the 15 s keepalive that freed them before.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (g.server().open_streams() > 0 && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    EXPECT_EQ(g.server().open_streams(), 0) << "round " << round;
  }
}

TEST(HttpStream, TooManyStreamsGive503AndTheApiStaysUp) {
  gran::ServerOptions o = test_options();
  o.threads = 4;  // at most 2 streams
  ServerGuard g(o);
  EXPECT_EQ(g.server().max_streams(), 2);
  RawClient a(g.port(), stream_request("/api/sessions/s1/stream"));
  RawClient b(g.port(), stream_request("/api/sessions/s1/stream"));
  ASSERT_FALSE(a.read_some().empty());
  ASSERT_FALSE(b.read_some().empty());
  expect_error(get(g, "/api/sessions/s1/stream"), 503);
  EXPECT_EQ(get(g, "/api/health").status, 200);
}

TEST(HttpStream, DeletingTheSessionEndsItsStream) {
  ServerGuard g;
  const std::string id = create(g, json{{"preset", "snapshot"}});
  std::thread deleter([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    del(g, "/api/sessions/" + id);
  });
  const auto t0 = std::chrono::steady_clock::now();
  read_stream(g, "/api/sessions/" + id + "/stream", [](const auto&) { return false; });
  deleter.join();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));
}

TEST(HttpStream, StopEndsOpenStreamsPromptly) {
  auto g = std::make_unique<ServerGuard>();
  RawClient a(g->port(), stream_request("/api/sessions/s1/stream"));
  ASSERT_FALSE(a.read_some().empty());
  const auto t0 = std::chrono::steady_clock::now();
  g->stop();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(3));
}

}  // namespace
