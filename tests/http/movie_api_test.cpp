// Replays of a stored run (server/sessions/replay.h) and GET
// /api/sessions/{id}/movie. The replays are driven in-process through the
// server's own sessions, so that a replayed state can be compared with the
// session's at the same cycle; the movies are decoded back with libav
// (tests/support/movie_decode.h), or, in a build without it, answer 501.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server/io/errors.h"
#include "server/sessions/replay.h"
#include "server/sessions/session.h"
#include "server/sessions/session_manager.h"
#include "tests/support/api_test_support.h"
#ifdef GRAN_HAVE_LIBAV
#include "tests/support/movie_decode.h"
#endif

namespace {

using namespace gran_test;

/// The largest difference of the disks' positions (cm) of two snapshots of
/// the same disks; +inf when they do not match in number or species.
double max_position_difference(const gran::Snapshot& a, const gran::Snapshot& b) {
  if (a.disks.size() != b.disks.size()) return INFINITY;
  double d = 0.0;
  for (std::size_t i = 0; i < a.disks.size(); ++i) {
    if (a.disks[i].species != b.disks[i].species) return INFINITY;
    d = std::max({d, std::fabs(a.disks[i].x - b.disks[i].x), std::fabs(a.disks[i].z - b.disks[i].z)});
  }
  return d;
}

/// Runs session `id` for `cycles` more cycles and waits until it stops.
void run_cycles(const ServerGuard& g, const std::string& id, double cycles) {
  ASSERT_EQ(post(g, "/api/sessions/" + id + "/run", json{{"cycles", cycles}}).status, 200);
  EXPECT_EQ(wait_until_stopped(g, id)["state"], "finished");
}

/// A change of live keys, which must be taken.
void live_change(const ServerGuard& g, const std::string& id, const json& keys) {
  const Reply r = patch(g, "/api/sessions/" + id + "/config", keys);
  ASSERT_EQ(r.status, 200) << r.text;
}

/// The DomainError `call` throws; none (and a failure) when it throws none.
template <class Call>
std::optional<gran::DomainError> domain_error(Call call) {
  try {
    call();
  } catch (const gran::DomainError& e) {
    return e;
  }
  ADD_FAILURE() << "no DomainError";
  return std::nullopt;
}

/// Expects the same state seen at nearly the same moment. A run stops a
/// hair (1e-9 of the target cycle) past its target, and once more for each
/// chunk that the event budget cut within that hair; the session's budget
/// adapts to its speed, the replay's is fixed, so the two may stop a few
/// hairs apart: 1e-8 s bounds that here (one hair at cycle 50 and 30 Hz is
/// 1.7e-9 s). From the same state they then differ only in where each disk
/// has got to: positions are continuous (a collision changes velocities
/// only), so by at most v_max |dt|, with v_max = 1e3 cm/s above any speed
/// in this box (a fall from its top, 41 cm, reaches 284 cm/s), plus 1e-12 cm
/// of round-off. When the replay serves the session's own checkpoint the
/// two are equal to the bit. A different state (a live change missed, the
/// wrong checkpoint) is off by 0.1 s in t or a millimetre in position.
void expect_same_state(const gran::Snapshot& replayed, const gran::Snapshot& own) {
  const double dt = std::fabs(replayed.t - own.t);
  EXPECT_LE(dt, 1e-8) << "replayed t " << replayed.t << ", the session's " << own.t;
  EXPECT_LE(max_position_difference(replayed, own), 1e3 * dt + 1e-12);
}

TEST(Replay, AReplayedStateEqualsTheSessionsOwnAtThatCycle) {
  ServerGuard g;
  const std::string id = create(g, json{{"preset", "snapshot"}, {"seed", 3}});
  run_cycles(g, id, 30);
  auto session = g.server().sessions().get(id);
  const gran::Snapshot own30 = session->snapshot();
  // A live change, then more of the run under it.
  live_change(g, id, json{{"drive", {{"frequency", 30.0}}}});
  run_cycles(g, id, 20);
  const gran::Snapshot own50 = session->snapshot();

  const gran::RunRecord record = session->run_record();
  EXPECT_EQ(record.first_cycle, 0.0);
  EXPECT_EQ(record.last_cycle, 50.0);
  // The start of the first run, and right after the live change (the second
  // run starts from that very state: not taken twice).
  ASSERT_EQ(record.checkpoints.size(), 2u);
  EXPECT_EQ(record.checkpoints[1]->changes, 1u);

  gran::Replay replay(record, {});
  for (double c = 0; c < 30; c += 10) replay.at(c);
  // Cycle 30 is served by the checkpoint of the live change, taken there.
  const gran::Snapshot at30 = replay.at(30);
  EXPECT_EQ(at30.t, own30.t);
  EXPECT_EQ(max_position_difference(at30, own30), 0.0);
  replay.at(40);
  expect_same_state(replay.at(50), own50);
  EXPECT_EQ(replay.loads(), 2);  // from cycle 0, then from the live change
  EXPECT_EQ(replay.changes_applied(), 0);
  // The session itself was not disturbed: it is still at cycle 50.
  EXPECT_EQ(get(g, "/api/sessions/" + id).body["cycle"], 50.0);
}

TEST(Replay, PeriodicCheckpointsAreReloadedOnTheWay) {
  ServerGuard g;
  const std::string id = create(g, json{{"preset", "snapshot"}, {"seed", 5}});
  auto session = g.server().sessions().get(id);
  session->set_checkpoint_seconds(0.0);  // one after every chunk of work
  run_cycles(g, id, 400);
  const gran::Snapshot own = session->snapshot();
  const gran::RunRecord record = session->run_record();
  // A chunk ends at least at every energy window (20 cycles): 20 chunks or
  // more, so as many checkpoints (thinned to the bound in a slow build), the
  // start still covered.
  EXPECT_GE(record.checkpoints.size(), 20u);
  EXPECT_LE(record.checkpoints.size(), gran::kMaxCheckpoints);
  EXPECT_EQ(record.first_cycle, 0.0);
  gran::Replay replay(record, {});
  for (double c = 0; c < 400; c += 7) replay.at(c);
  // Reloading at each checkpoint passed (a continuation of the same state)
  // ends where the session is.
  EXPECT_GE(replay.loads(), 15);
  expect_same_state(replay.at(400), own);
}

TEST(Replay, ALiveChangeWithoutItsCheckpointIsAppliedOnTheWay) {
  ServerGuard g;
  const std::string id = create(g, json{{"preset", "snapshot"}, {"seed", 4}});
  run_cycles(g, id, 20);
  live_change(g, id, json{{"drive", {{"frequency", 30.0}}}});
  run_cycles(g, id, 10);
  auto session = g.server().sessions().get(id);
  const gran::Snapshot own = session->snapshot();
  gran::RunRecord record = session->run_record();
  ASSERT_EQ(record.checkpoints.size(), 2u);
  record.checkpoints.pop_back();  // as if thinned away
  gran::Replay replay(record, {});
  const gran::Snapshot at30 = replay.at(30);
  EXPECT_EQ(replay.changes_applied(), 1);
  // The change lands within 1e-8 cycles of where it did in the session (both
  // stop a hair past cycle 20), 1e-9 s at 47 Hz, so the clock at cycle 30
  // agrees to that; without it, t would be 10/47 - 10/30 = 0.12 s off. (The
  // positions themselves drift apart: the run is chaotic.)
  EXPECT_NEAR(at30.t, own.t, 1e-6);
}

TEST(Replay, RangesOutsideTheStoredRunAreRefused) {
  ServerGuard g;
  const std::string id = create(g, json{{"preset", "snapshot"}});
  auto session = g.server().sessions().get(id);
  // A session that never ran has nothing to replay.
  const auto never = domain_error([&] { session->run_record(); });
  ASSERT_TRUE(never);
  EXPECT_EQ(never->kind(), gran::ErrorKind::kConflict);
  run_cycles(g, id, 5);
  const gran::RunRecord record = session->run_record();
  EXPECT_NO_THROW(gran::check_replay_range(record, 0, 5));
  EXPECT_NO_THROW(gran::check_replay_range(record, 2, 2));
  struct Case {
    double from, to;
    std::string field;
  };
  for (const Case& c : std::vector<Case>{{-1, 5, "from"}, {0, 6, "to"}, {3, 2, "to"}}) {
    // (Named members, not a structured binding: clang 14 cannot capture one.)
    const double from = c.from, to = c.to;
    const std::string& field = c.field;
    SCOPED_TRACE(std::to_string(from) + " to " + std::to_string(to));
    const auto e = domain_error([&] { gran::check_replay_range(record, from, to); });
    ASSERT_TRUE(e);
    EXPECT_EQ(e->field(), field);
    if (from > to) {
      EXPECT_EQ(e->kind(), gran::ErrorKind::kBadInput);
    } else {  // the message says which cycles there are
      EXPECT_EQ(e->kind(), gran::ErrorKind::kConflict);
      EXPECT_NE(std::string(e->what()).find("cycles 0 to 5"), std::string::npos) << e->what();
    }
  }
}

TEST(Replay, ResetStartsTheRecordAgain) {
  ServerGuard g;
  const std::string id = create(g, json{{"preset", "snapshot"}});
  run_cycles(g, id, 5);
  ASSERT_EQ(post(g, "/api/sessions/" + id + "/reset", json::object()).status, 200);
  auto session = g.server().sessions().get(id);
  const gran::RunRecord record = session->run_record();
  ASSERT_EQ(record.checkpoints.size(), 1u);  // t = 0 of the reset engine
  EXPECT_EQ(record.checkpoints[0]->events, 0u);
  EXPECT_EQ(record.last_cycle, 0.0);
}

TEST(Replay, TheMeanFieldHasNothingToReplay) {
  ServerGuard g;
  const std::string id = create(g, json{{"preset", "mft_solut-B"}});
  run_cycles(g, id, 2);
  const auto e = domain_error([&] { g.server().sessions().get(id)->run_record(); });
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind(), gran::ErrorKind::kConflict);
  EXPECT_TRUE(get(g, "/api/sessions/" + id).body["checkpoints"].is_null());
}

TEST(Replay, CheckpointsComeBackWithARestoredSession) {
  ServerGuard g;
  const std::string id = create(g, json{{"preset", "snapshot"}, {"seed", 6}});
  run_cycles(g, id, 10);
  live_change(g, id, json{{"drive", {{"amplitude", 0.25}}}});
  run_cycles(g, id, 10);
  const gran::Snapshot own = g.server().sessions().get(id)->snapshot();
  const Reply state = get(g, "/api/sessions/" + id + "/state?samples=false");
  ASSERT_EQ(state.status, 200);
  EXPECT_EQ(state.body["version"], 2);
  ASSERT_EQ(state.body["checkpoints"].size(), 2u);
  const Reply restored = post(g, "/api/sessions", json{{"state", state.body}});
  ASSERT_EQ(restored.status, 201) << restored.text.substr(0, 300);
  auto copy = g.server().sessions().get(restored.body["id"]);
  const gran::RunRecord record = copy->run_record();
  EXPECT_EQ(record.first_cycle, 0.0);
  EXPECT_EQ(record.last_cycle, 20.0);
  ASSERT_EQ(record.checkpoints.size(), 3u);  // the two saved, and the restored state
  gran::Replay replay(record, {});
  replay.at(5);
  expect_same_state(replay.at(20), own);

  // A damaged checkpoint is refused when the document is read.
  json bad = state.body;
  bad["checkpoints"][0]["engine"] = "AAAA";
  expect_error(post(g, "/api/sessions", json{{"state", bad}}), 400, "state.checkpoints.engine");
  bad = state.body;
  bad["checkpoints"][1]["changes"] = 7;
  expect_error(post(g, "/api/sessions", json{{"state", bad}}), 400, "state.checkpoints.changes");
  bad = state.body;
  std::swap(bad["checkpoints"][0], bad["checkpoints"][1]);
  expect_error(post(g, "/api/sessions", json{{"state", bad}}), 400, "state.checkpoints.cycle");
  bad = state.body;
  bad["checkpoints"][1]["cycle"] = 15.0;  // not the cycle of its state
  expect_error(post(g, "/api/sessions", json{{"state", bad}}), 400, "state.checkpoints.engine");
  bad = state.body;
  bad["engine"] = bad["checkpoints"][0]["engine"];  // the state at cycle 0: the checkpoint
  expect_error(post(g, "/api/sessions", json{{"state", bad}}), 400,  // at 10 comes after it
               "state.checkpoints.cycle");
  bad = state.body;
  bad["checkpoints"][0]["config"] = "x";
  expect_error(post(g, "/api/sessions", json{{"state", bad}}), 400, "state.checkpoints.config");
  for (const json& odd : {json(5), json::array({3}), json::array({json::object()})}) {
    bad = state.body;
    bad["checkpoints"] = odd;
    const Reply r = post(g, "/api/sessions", json{{"state", bad}});
    EXPECT_EQ(r.status, 400) << odd.dump() << ": " << r.text.substr(0, 200);
  }
  // A version 1 document (no checkpoints) still restores.
  json v1 = state.body;
  v1["version"] = 1;
  v1.erase("checkpoints");
  EXPECT_EQ(post(g, "/api/sessions", json{{"state", v1}}).status, 201);
}

TEST(Replay, AStopFlagCancelsAReplay) {
  ServerGuard g;
  const std::string id = create(g, json{{"preset", "snapshot"}});
  run_cycles(g, id, 200);
  bool stop = false;
  gran::Replay replay(g.server().sessions().get(id)->run_record(), [&] { return stop; });
  replay.at(1);
  stop = true;
  const auto e = domain_error([&] { replay.at(200); });
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind(), gran::ErrorKind::kUnavailable);
}

// --- GET /api/sessions/{id}/movie ---------------------------------------

std::string movie_path(const std::string& id, const std::string& query) {
  return "/api/sessions/" + id + "/movie" + (query.empty() ? "" : "?" + query);
}

TEST(MovieApi, BadParametersAreRefusedByName) {
  ServerGuard g;
  run_cycles(g, "s1", 20);
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"from=-1", "from"},          {"from=abc", "from"},
      {"to=x", "to"},
      {"fps=0", "fps"},             {"fps=61", "fps"},
      {"fps=2.5", "fps"},           {"every=0", "every"},
      {"every=1e-4", "every"},      {"every=nan", "every"},
      {"width=33", "width"},        {"width=8", "width"},
      {"width=1922", "width"},      {"height=31&caption=0", "height"},
      {"height=32", "height"},  // a caption needs 64
      {"caption=2", "caption"},     {"format=avi", "format"},
      {"speed=2", "speed"},
  };
  for (const auto& [query, field] : bad) {
    SCOPED_TRACE(query);
    const Reply r = get(g, movie_path("s1", query));
    expect_error(r, 400, field);
    if (!r.body.is_object()) continue;
    const std::string message = r.body["error"]["message"];
    // Each names the parameter, the value given and what is allowed.
    EXPECT_NE(message.find(field), std::string::npos) << message;
    EXPECT_NE(message.find("allowed"), std::string::npos) << message;
  }
  expect_error(get(g, movie_path("s9", "")), 404);
}

#ifdef GRAN_HAVE_LIBAV

// What depends on the stored run is checked once an encoder is known to be
// there (without one, every well-formed request is a 501).
TEST(MovieApi, WhatCannotBeReplayedIs409) {
  ServerGuard g;
  // Never run: nothing stored yet.
  expect_error(get(g, movie_path("s1", "")), 409);
  run_cycles(g, "s1", 10);
  const Reply after = get(g, movie_path("s1", "from=5&to=11"));
  expect_error(after, 409, "to");
  EXPECT_NE(after.text.find("covers cycles 0 to 10"), std::string::npos) << after.text;
  expect_error(get(g, movie_path("s1", "from=10.5")), 409, "from");  // to defaults to 10
  // The mean field has no particles, as for snapshot.png.
  const std::string mf = create(g, json{{"preset", "mft_solut-B"}});
  run_cycles(g, mf, 2);
  expect_error(get(g, movie_path(mf, "")), 409);
  // Within the run, but backwards, or too many frames: 400s.
  expect_error(get(g, movie_path("s1", "from=8&to=5")), 400, "to");
  const Reply many = get(g, movie_path("s1", "every=0.001"));  // 10001 frames
  expect_error(many, 400, "every");
  EXPECT_NE(many.text.find("at most 3000"), std::string::npos) << many.text;
}

TEST(MovieApi, AnMp4OfTheFramesAsked) {
  ServerGuard g;
  const std::string id = create(g, json{{"preset", "snapshot"}, {"seed", 8}});
  run_cycles(g, id, 20);
  const Reply r = get(g, movie_path(id, "from=5&to=15&every=2&width=96&height=64"));
  ASSERT_EQ(r.status, 200) << r.text.substr(0, 300);
  EXPECT_EQ(r.headers.find("Content-Type")->second, "video/mp4");
  EXPECT_EQ(r.headers.find("Content-Disposition")->second,
            "attachment; filename=\"" + id + "-cycles-5-15.mp4\"");
  EXPECT_EQ(r.headers.find("X-Movie-Frames")->second, "6");  // 5, 7, ..., 15
  ASSERT_GT(r.text.size(), 8u);
  EXPECT_EQ(r.text.substr(4, 4), "ftyp");
  const gran_test::DecodedMovie movie = gran_test::decode_movie(r.text);
  ASSERT_EQ(movie.error, "");
  EXPECT_EQ(movie.codec, "h264");
  EXPECT_EQ(movie.width, 96);
  EXPECT_EQ(movie.height, 64);
  EXPECT_DOUBLE_EQ(movie.fps, 25.0);
  EXPECT_EQ(movie.frames.size(), 6u);
}

TEST(MovieApi, AWebmOfTheWholeRunByDefault) {
  ServerGuard g;
  run_cycles(g, "s1", 12);
  const Reply r = get(g, movie_path("s1", "format=webm&fps=10&width=48&height=32&caption=0"));
  ASSERT_EQ(r.status, 200) << r.text.substr(0, 300);
  EXPECT_EQ(r.headers.find("Content-Type")->second, "video/webm");
  EXPECT_EQ(r.headers.find("Content-Disposition")->second,
            "attachment; filename=\"s1-cycles-0-12.webm\"");
  ASSERT_GT(r.text.size(), 4u);
  EXPECT_EQ(r.text.substr(0, 4), std::string("\x1A\x45\xDF\xA3"));  // EBML
  const gran_test::DecodedMovie movie = gran_test::decode_movie(r.text);
  ASSERT_EQ(movie.error, "");
  EXPECT_EQ(movie.codec, "vp9");
  EXPECT_EQ(movie.width, 48);
  EXPECT_EQ(movie.height, 32);
  EXPECT_DOUBLE_EQ(movie.fps, 10.0);
  EXPECT_EQ(movie.frames.size(), 13u);  // cycles 0 to 12, one apart
}

TEST(MovieApi, TheSizeFollowsTheBoxWhenNotGiven) {
  ServerGuard g;
  run_cycles(g, "s1", 1);
  // The snapshot box is 17 x 41.2 cm: taller than wide.
  const Reply r = get(g, movie_path("s1", "height=200&caption=0"));
  ASSERT_EQ(r.status, 200) << r.text.substr(0, 300);
  const gran_test::DecodedMovie movie = gran_test::decode_movie(r.text);
  EXPECT_EQ(movie.height, 200);
  // 17 / (41.2 + 4 % of it for the base's band) of 200 is 79.4: even, 80.
  EXPECT_EQ(movie.width, 80);
  EXPECT_EQ(r.headers.find("X-Movie-Size")->second, "80x200");
}

TEST(MovieApi, OneMovieAtATimeAndAStopCancelsIt) {
  ServerGuard g;
  run_cycles(g, "s1", 299);
  // 2991 frames: about 6 s of work in a release build, 5 times that with
  // the sanitizers.
  auto long_movie = std::async(std::launch::async, [&] {
    return get(g, movie_path("s1", "every=0.1&width=160&height=120&caption=0"));
  });
  // The long one takes the slot within milliseconds of its request.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const Reply busy = get(g, movie_path("s1", "from=0&to=0&width=32&height=32&caption=0"));
  expect_error(busy, 503);
  const auto retry = busy.headers.find("Retry-After");
  ASSERT_NE(retry, busy.headers.end());
  EXPECT_GT(std::stoi(retry->second), 0);
  // The session itself answers meanwhile, and can run.
  EXPECT_EQ(get(g, "/api/sessions/s1").status, 200);
  ASSERT_EQ(long_movie.wait_for(std::chrono::seconds(0)), std::future_status::timeout)
      << "the long movie ended already: the test would prove nothing";
  // Stopping the server cancels it between two frames.
  const auto t0 = std::chrono::steady_clock::now();
  g.stop();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Between two frames, or two replay chunks (at most 2e5 events), of ms
  // each; without the stop flag, the rest of the movie: seconds more.
  EXPECT_LT(seconds, 2.0);
  ASSERT_EQ(long_movie.wait_for(std::chrono::seconds(10)), std::future_status::ready);
  const int status = long_movie.get().status;
  EXPECT_NE(status, 200);  // 503 "cancelled", or no answer at all once stopped
}

// HEAD says what the movie would be without making it (it rendered the whole
// movie), and a movie whose session is deleted stops at its next frame (an
// abandoned one held the only slot for minutes).
TEST(MovieApi, HeadRendersNothingAndADeletedSessionStopsItsMovie) {
  ServerGuard g;
  run_cycles(g, "s1", 200);
  httplib::Client c = g.client();
  auto head = c.Head(movie_path("s1", "every=0.1&width=640&height=640").c_str());
  ASSERT_TRUE(head);
  EXPECT_EQ(head->status, 200);
  EXPECT_EQ(head->get_header_value("X-Movie-Frames"), "2001");
  EXPECT_TRUE(head->body.empty());
  // A long movie (2001 frames of 640 x 640), then its session deleted.
  std::atomic<int> status{0};
  std::string body;
  std::thread movie([&] {
    const Reply r = get(g, movie_path("s1", "every=0.1&width=640&height=640"));
    body = r.text;
    status = r.status;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  EXPECT_EQ(status.load(), 0) << "still rendering";
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(del(g, "/api/sessions/s1").status, 204);
  movie.join();
  EXPECT_EQ(status.load(), 503) << body;
  EXPECT_NE(body.find("its session was deleted"), std::string::npos) << body;
  // Not a timing test: the whole movie would take a minute here; a stop
  // takes one frame (seconds under the sanitizers).
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(30));
}

// A client that hung up 3 s into a long movie left it rendering for minutes,
// holding the only slot. The connection guard sees the hang-up and the movie
// stops at its next frame; while it renders, /api/analyses lists it with its
// progress.
TEST(MovieApi, AMovieStopsWhenItsClientHangsUp) {
  ServerGuard g;
  run_cycles(g, "s1", 200);
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(g.port()));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  const std::string request = "GET " + movie_path("s1", "every=0.1&width=640&height=640") +
                              " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
  ASSERT_EQ(::send(fd, request.data(), request.size(), MSG_NOSIGNAL),
            static_cast<ssize_t>(request.size()));
  // Listed while it renders (2001 frames of 640 x 640: a minute here).
  json listed;
  for (int k = 0; k < 100 && listed.empty(); ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const json running = get(g, "/api/analyses").body["running"];
    for (const json& a : running) {
      if (a["analysis"] == "movie") listed = a;
    }
  }
  ASSERT_FALSE(listed.empty()) << get(g, "/api/analyses").text;
  EXPECT_EQ(listed["session"], "s1");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  double progress = 0;
  const json running = get(g, "/api/analyses").body["running"];
  for (const json& a : running) progress = a["progress"];
  EXPECT_GT(progress, 0.0);
  EXPECT_LT(progress, 1.0);
  ::close(fd);
  // The slot is free again once the movie stopped (not a timing test: the
  // rest of the movie would take a minute; a stop takes a frame and the
  // guard's 0.2 s look).
  Reply next;
  for (int k = 0; k < 300; ++k) {
    next = get(g, movie_path("s1", "from=0&to=0&width=32&height=32&caption=0"));
    if (next.status != 503) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(next.status, 200) << next.text.substr(0, 300);
  EXPECT_TRUE(get(g, "/api/analyses").body["running"].empty());
}

#else  // built without libav

TEST(MovieApi, WithoutLibavTheMovieIs501NamingThePackage) {
  ServerGuard g;
  run_cycles(g, "s1", 2);
  const Reply r = get(g, movie_path("s1", ""));
  expect_error(r, 501);
  EXPECT_NE(r.text.find("libavcodec-dev"), std::string::npos) << r.text;
}

#endif

}  // namespace
