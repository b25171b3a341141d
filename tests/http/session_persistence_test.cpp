// --data-dir: every session is saved when the server stops and comes back,
// with its id, series and state, at the next start.
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <sstream>
#include <thread>
#include <vector>

#include <unistd.h>

#include "server/sessions/session_manager.h"
#include "tests/support/api_test_support.h"

namespace {

using namespace gran_test;
namespace fs = std::filesystem;

TEST(SessionPersistence, SessionsSurviveARestart) {
  TempDir dir("restart");
  json series, config;
  {
    ServerGuard g(with_data_dir(dir.path()));
    const std::string id = create(g, json{{"preset", "snapshot"}, {"seed", 5}});
    EXPECT_EQ(id, "s2");
    ASSERT_EQ(post(g, "/api/sessions/s2/run", json{{"cycles", 4}}).status, 200);
    wait_until_stopped(g, "s2");
    ASSERT_EQ(patch(g, "/api/sessions/s2/config", json{{"drive", {{"frequency", 45.0}}}}).status,
              200);
    ASSERT_EQ(post(g, "/api/sessions/s1/run", json::object()).status, 200);  // running at stop
    series = get(g, "/api/sessions/s2/occupation").body["samples"];
    config = get(g, "/api/sessions/s2").body["config"];
    g.stop();
    EXPECT_EQ(g.server().save_sessions().saved, 2);
  }
  EXPECT_TRUE(fs::exists(dir.path() / "sessions" / "s1.json"));
  EXPECT_TRUE(fs::exists(dir.path() / "sessions" / "s2.json"));
  {
    ServerGuard g(with_data_dir(dir.path()));
    const json list = get(g, "/api/sessions").body["sessions"];
    ASSERT_EQ(list.size(), 2u);  // restored: no extra default session
    EXPECT_EQ(list[0]["id"], "s1");
    EXPECT_EQ(list[0]["state"], "paused");  // a running session comes back paused
    EXPECT_EQ(list[1]["id"], "s2");
    EXPECT_EQ(list[1]["state"], "finished");
    const json s2 = get(g, "/api/sessions/s2").body;
    EXPECT_EQ(s2["config"], config);
    EXPECT_EQ(s2["changes"].size(), 1u);
    EXPECT_EQ(get(g, "/api/sessions/s2/occupation").body["samples"], series);
    // It runs on, and new ids do not collide with restored ones.
    ASSERT_EQ(post(g, "/api/sessions/s2/run", json{{"cycles", 2}}).status, 200);
    EXPECT_EQ(wait_until_stopped(g, "s2")["samples"], 6);
    EXPECT_EQ(create(g, json{{"preset", "snapshot"}}), "s3");
    // A deleted session does not come back.
    EXPECT_EQ(del(g, "/api/sessions/s1").status, 204);
    g.stop();
    EXPECT_EQ(g.server().save_sessions().saved, 2);
  }
  EXPECT_FALSE(fs::exists(dir.path() / "sessions" / "s1.json"));
  {
    ServerGuard g(with_data_dir(dir.path()));
    const json list = get(g, "/api/sessions").body["sessions"];
    ASSERT_EQ(list.size(), 2u);
    EXPECT_EQ(list[0]["id"], "s2");
    EXPECT_EQ(list[1]["id"], "s3");
    // The newest session deleted before a restart: its id is not given again.
    EXPECT_EQ(del(g, "/api/sessions/s3").status, 204);
    g.stop();
    EXPECT_EQ(g.server().save_sessions().saved, 1);
  }  // the server gone, the data dir is free for the next
  ServerGuard again(with_data_dir(dir.path()));
  EXPECT_EQ(create(again, json{{"preset", "snapshot"}}), "s4");
}

// SIGTERM's stop (granserve_main): the port closed at once while saving went
// on, so a restart script's successor could start before the last save.
// save_and_stop() saves first, answering writes 503 meanwhile: every create
// confirmed during the stop is on disk after it, and none is answered once
// the saving began.
TEST(SessionPersistence, TheStopSavesBeforeThePortCloses) {
  TempDir dir("stop-order");
  std::vector<std::string> confirmed;
  gran::ServerOptions o = with_data_dir(dir.path());
  o.max_sessions = 1000;  // creates for the whole 100 ms before the stop
  {
    ServerGuard g(o);
    ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 200000}}).status, 200);
    std::atomic<bool> done{false};
    gran::SessionManager::SaveCount saved{};
    std::thread stopper([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      saved = g.server().save_and_stop();
      done = true;
    });
    while (!done) {
      httplib::Client c = g.client();
      c.set_connection_timeout(1, 0);
      const auto res = c.Post("/api/sessions", R"({"preset": "snapshot"})", "application/json");
      if (!res) break;  // the port closed: the saving is over
      if (res->status == 201) {
        confirmed.push_back(json::parse(res->body)["id"]);
      } else {
        EXPECT_EQ(res->status, 503) << res->body;
        EXPECT_NE(res->body.find("stopping"), std::string::npos) << res->body;
      }
    }
    stopper.join();
    EXPECT_EQ(saved.failed, 0);  // (a create in flight when it began saved itself)
  }
  ASSERT_FALSE(confirmed.empty());
  ServerGuard g(o);
  for (const std::string& id : confirmed) {
    EXPECT_EQ(get(g, "/api/sessions/" + id).status, 200) << id;
  }
  EXPECT_EQ(get(g, "/api/sessions").body["sessions"].size(), confirmed.size() + 1);
}

TEST(SessionPersistence, ARefusedCreationUsesUpNoId) {
  ServerGuard g;  // s1 is the default session
  expect_error(post(g, "/api/sessions", json{{"preset", "snapshot"}, {"seed", -1}}), 400);
  expect_error(post(g, "/api/sessions", json{{"preset", "no-such"}}), 400, "preset");
  EXPECT_EQ(create(g, json{{"preset", "snapshot"}}), "s2");
}

TEST(SessionPersistence, UnreadableFilesAreKeptAsideNotLost) {
  TempDir dir("unreadable");
  fs::create_directories(dir.path() / "sessions");
  std::ofstream(dir.path() / "sessions" / "s7.json") << "{ not json";
  ServerGuard g(with_data_dir(dir.path()));
  EXPECT_TRUE(fs::exists(dir.path() / "sessions" / "s7.json.unreadable"));
  const json list = get(g, "/api/sessions").body["sessions"];
  ASSERT_EQ(list.size(), 1u);  // the default session
  EXPECT_EQ(list[0]["preset"], "snapshot");
}

// One file per id: s01.json would alias s1.json (one of the two was dropped
// without a trace); it is set aside like any file that is not a session.
TEST(SessionPersistence, AnIdWithALeadingZeroIsNotASession) {
  EXPECT_EQ(gran::session_number("s01"), 0u);
  EXPECT_EQ(gran::session_number("s0"), 0u);
  EXPECT_EQ(gran::session_number("s10"), 10u);
  TempDir dir("alias");
  {
    ServerGuard g(with_data_dir(dir.path()));  // writes s1.json, the default session
  }
  fs::copy_file(dir.path() / "sessions" / "s1.json", dir.path() / "sessions" / "s01.json");
  ServerGuard g(with_data_dir(dir.path()));
  EXPECT_TRUE(fs::exists(dir.path() / "sessions" / "s01.json.unreadable"));
  EXPECT_EQ(get(g, "/api/sessions").body["sessions"].size(), 1u);
}

// Ids stop at s999999999999999999 (19 characters, the most session_number
// reads back): past it a create is refused with 503 instead of handing out
// an id that collides (2^64 - 1 wrapped to s0) or that no file can name.
// A data dir whose next-session-number file holds `counter`, no default session.
gran::ServerOptions with_counter(const TempDir& dir, const std::string& counter) {
  fs::create_directories(dir.path() / "sessions");
  std::ofstream(dir.path() / "next-session-number") << counter << "\n";
  gran::ServerOptions o = with_data_dir(dir.path());
  o.default_session = "none";
  return o;
}

TEST(SessionPersistence, IdsThatRunOutAreRefusedNotReused) {
  TempDir dir("ids");
  ServerGuard g(with_counter(dir, "999999999999999999"));
  EXPECT_EQ(create(g, json{{"preset", "snapshot"}}), "s999999999999999999");
  const Reply r = post(g, "/api/sessions", json{{"preset", "snapshot"}});
  expect_error(r, 503);
  EXPECT_NE(r.text.find("ids are used up"), std::string::npos) << r.text;
  EXPECT_EQ(get(g, "/api/sessions").body["sessions"].size(), 1u);
  // A counter past the last id (2^64 - 1 wrapped to s0) is reported, and
  // the ids go on after the sessions found.
  TempDir bad("ids-bad");
  ServerGuard gb(with_counter(bad, "18446744073709551615"));
  EXPECT_EQ(create(gb, json{{"preset", "snapshot"}}), "s1");
}

// One server per data dir: a second one refuses to start, naming the
// holder's pid, and the dir is free again once the first is gone.
TEST(SessionPersistence, TwoServersCannotShareADataDir) {
  TempDir dir("lock");
  {
    ServerGuard first(with_data_dir(dir.path()));
    try {
      gran::ServerOptions o = with_data_dir(dir.path());
      o.lock_wait_seconds = 0.3;  // it waits that long for the first, then refuses
      gran::HttpServer second(o);
      ADD_FAILURE() << "a second server started on " << dir.path();
    } catch (const std::runtime_error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("in use by another granserve (pid " + std::to_string(::getpid())),
                std::string::npos)
          << m;
    }
    EXPECT_EQ(create(first, json{{"preset", "snapshot"}}), "s2");  // the first goes on
  }
  ServerGuard again(with_data_dir(dir.path()));
  EXPECT_EQ(get(again, "/api/sessions").body["sessions"].size(), 2u);
  // A successor started while its predecessor still saves (a restart
  // script after SIGTERM) waits for the lock instead of failing.
  auto first = std::make_unique<ServerGuard>(with_data_dir(dir.path() / "next"));
  std::thread release([&first] {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    first.reset();
  });
  ServerGuard successor(with_data_dir(dir.path() / "next"));  // waits up to 30 s
  release.join();
  EXPECT_EQ(get(successor, "/api/sessions").body["sessions"].size(), 1u);
}

// Durable before confirmed: while the data dir takes no writes (here its
// sessions/ and sweeps/ are files, which stops root too), a create, a
// delete and a sweep answer 503 naming the dir, /api/health says
// "degraded", and after a restart nothing refused comes back or is lost.
TEST(SessionPersistence, NothingIsConfirmedThatIsNotOnDisk) {
  TempDir dir("durable");
  const fs::path sessions = dir.path() / "sessions", aside = dir.path() / "sessions.aside";
  {
    ServerGuard g(with_data_dir(dir.path()));  // s1, the default session, on disk
    EXPECT_EQ(get(g, "/api/health").body["status"], "ok");
    fs::rename(sessions, aside);
    std::ofstream(sessions) << "not a directory\n";
    std::ofstream(dir.path() / "sweeps") << "not a directory\n";
    Reply r = post(g, "/api/sessions", json{{"preset", "snapshot"}});
    expect_error(r, 503);
    EXPECT_NE(r.text.find("--data-dir"), std::string::npos) << r.text;
    expect_error(del(g, "/api/sessions/s1"), 503);
    r = post(g, "/api/sweeps",
             json{{"preset", "snapshot"}, {"axes", {"drive.frequency=40,50"}}, {"cycles", 1}});
    expect_error(r, 503);
    const json health = get(g, "/api/health").body;
    EXPECT_EQ(health["status"], "degraded") << health;
    EXPECT_GE(health["problems"].size(), 1u) << health;
    const json list = get(g, "/api/sessions").body["sessions"];
    ASSERT_EQ(list.size(), 1u);  // the refused one is not there, the undeleted one is
    EXPECT_EQ(list[0]["id"], "s1");
    EXPECT_EQ(get(g, "/api/sweeps").body["sweeps"].size(), 0u);
    // The dir takes writes again: the next create is confirmed, health is ok.
    fs::remove(sessions);
    fs::remove(dir.path() / "sweeps");
    fs::rename(aside, sessions);
    EXPECT_EQ(create(g, json{{"preset", "snapshot"}}), "s2");
    EXPECT_EQ(get(g, "/api/health").body["status"], "ok");
  }
  ServerGuard g(with_data_dir(dir.path()));
  const json list = get(g, "/api/sessions").body["sessions"];
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0]["id"], "s1");
  EXPECT_EQ(list[1]["id"], "s2");
  EXPECT_EQ(create(g, json{{"preset", "snapshot"}}), "s3");
}

TEST(SessionPersistence, NoDataDirSavesNothing) {
  ServerGuard g;
  g.stop();
  EXPECT_EQ(g.server().save_sessions().saved, 0);
}

json read_file_json(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return json::parse(text.str(), nullptr, false);
}

// Creation and deletion reach the disk at once, not at the next clean stop:
// a crash right after them neither loses the session nor revives it.
TEST(SessionPersistence, CreationAndDeletionArePersistedAtOnce) {
  TempDir dir("at-once");
  ServerGuard g(with_data_dir(dir.path()));
  EXPECT_TRUE(fs::exists(dir.path() / "sessions" / "s1.json"));  // the default session
  EXPECT_EQ(create(g, json{{"preset", "snapshot"}}), "s2");
  EXPECT_TRUE(fs::exists(dir.path() / "sessions" / "s2.json"));
  EXPECT_EQ(read_file_json(dir.path() / "next-session-number"), 3);
  EXPECT_EQ(del(g, "/api/sessions/s2").status, 204);
  EXPECT_FALSE(fs::exists(dir.path() / "sessions" / "s2.json"));
  EXPECT_EQ(read_file_json(dir.path() / "next-session-number"), 3);
  // A pause is a save point.
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json::object()).status, 200);
  wait_for(g, "s1", [](const json& st) { return st.value("cycle", 0.0) > 20.0; });
  ASSERT_EQ(post(g, "/api/sessions/s1/pause", std::string()).status, 200);
  const double cycle = get(g, "/api/sessions/s1").body["cycle"];
  EXPECT_EQ(read_file_json(dir.path() / "sessions" / "s1.json")["cycle"], cycle);
}

// A running session is saved every --save-interval seconds: a server that
// dies without its clean stop (the guard is destroyed without
// save_sessions(), as SIGKILL would) loses at most that interval.
TEST(SessionPersistence, RunningSessionsAreAutosaved) {
  TempDir dir("autosave");
  gran::ServerOptions o = with_data_dir(dir.path());
  o.save_interval = 1;
  double saved_cycle = 0.0;
  {
    ServerGuard g(o);
    ASSERT_EQ(post(g, "/api/sessions/s1/run", json::object()).status, 200);
    // Two intervals: at least one autosave happened while running.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      saved_cycle = read_file_json(dir.path() / "sessions" / "s1.json").value("cycle", 0.0);
      if (saved_cycle > 0.0) break;
    }
    EXPECT_GT(saved_cycle, 0.0);
  }  // no save_sessions(): the crash
  ServerGuard g(with_data_dir(dir.path()));
  const json s1 = get(g, "/api/sessions/s1").body;
  EXPECT_GE(s1["cycle"].get<double>(), saved_cycle);
  EXPECT_EQ(s1["state"], "paused");
}

// A save that fails keeps the last good copy and is counted (granserve then
// exits non-zero). The failure is forced by a directory where the temporary
// file should go (open fails even for root, unlike permissions).
TEST(SessionPersistence, AFailedSaveKeepsTheLastGoodCopy) {
  TempDir dir("failed-save");
  ServerGuard g(with_data_dir(dir.path()));
  const fs::path file = dir.path() / "sessions" / "s1.json";
  const json before = read_file_json(file);
  ASSERT_TRUE(before.is_object());
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 3}}).status, 200);
  wait_until_stopped(g, "s1");
  fs::create_directories(dir.path() / "sessions" / "s1.json.tmp");
  g.stop();
  const gran::SessionManager::SaveCount count = g.server().save_sessions();
  EXPECT_EQ(count.failed, 1);
  EXPECT_EQ(count.saved, 0);
  EXPECT_EQ(read_file_json(file), before);  // the old copy, whole
}

// A save turned the whole series into JSON under the session's lock (4.7 s
// of blocked status for 2e6 samples, 1.67 GB peak). The document is small
// now and the series an append-only file beside it: a save appends only the
// rows since the last, the earlier bytes untouched; a reset starts it over.
TEST(SessionPersistence, TheSeriesIsAppendedBesideASmallDocument) {
  TempDir dir("series-file");
  const fs::path doc_file = dir.path() / "sessions" / "s1.json";
  const fs::path rows_file = dir.path() / "sessions" / "s1.series";
  auto file_bytes = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  json series;
  std::size_t width = 0;
  {
    ServerGuard g(with_data_dir(dir.path()));
    ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 300}, {"wait", true}}).status, 200);
    ASSERT_EQ(post(g, "/api/sessions/s1/pause", json::object()).status, 409);  // finished
    g.server().save_sessions();
    const json doc = read_file_json(doc_file);
    EXPECT_FALSE(doc.contains("series"));
    ASSERT_TRUE(doc.contains("series_file")) << doc.dump().substr(0, 300);
    EXPECT_EQ(doc["series_file"]["rows"], 300);
    width = doc["series_file"]["width"].get<std::size_t>();
    EXPECT_EQ(fs::file_size(rows_file), 300 * width * sizeof(double));
    const std::string first = file_bytes(rows_file);
    ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 200}, {"wait", true}}).status, 200);
    g.server().save_sessions();
    EXPECT_EQ(read_file_json(doc_file)["series_file"]["rows"], 500);
    const std::string second = file_bytes(rows_file);
    ASSERT_EQ(second.size(), 500 * width * sizeof(double));
    EXPECT_EQ(second.compare(0, first.size(), first), 0) << "the first 300 rows were rewritten";
    series = get(g, "/api/sessions/s1/occupation").body["samples"];
  }
  {
    // Restored whole from the two files; a reset then starts the file over.
    ServerGuard g(with_data_dir(dir.path()));
    EXPECT_EQ(get(g, "/api/sessions/s1/occupation").body["samples"], series);
    ASSERT_EQ(post(g, "/api/sessions/s1/reset", json::object()).status, 200);
    ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 40}, {"wait", true}}).status, 200);
    g.server().save_sessions();
    EXPECT_EQ(fs::file_size(rows_file), 40 * width * sizeof(double));
    series = get(g, "/api/sessions/s1/occupation").body["samples"];
  }
  {
    ServerGuard g(with_data_dir(dir.path()));
    EXPECT_EQ(get(g, "/api/sessions/s1/occupation").body["samples"], series);
  }
  // A file shorter than its document counts is refused, and both are kept aside.
  fs::resize_file(rows_file, 8 * width * sizeof(double));
  ServerGuard again(with_data_dir(dir.path()));
  EXPECT_TRUE(fs::exists(dir.path() / "sessions" / "s1.json.unreadable"));
  EXPECT_TRUE(fs::exists(dir.path() / "sessions" / "s1.series.unreadable"));
}

// A running session's document was not one state: the engine's state was
// saved between two chunks, the samples and clocks copied later, so the
// series could run past the state it would continue from (and a restore
// repeated those samples). Every document of a running session now has
// exactly the samples up to its own cycle.
TEST(SessionPersistence, ARunningSessionsDocumentIsOneState) {
  ServerGuard g;
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json::object()).status, 200);  // until paused
  for (int k = 0; k < 20; ++k) {
    const json doc = get(g, "/api/sessions/s1/state").body;
    const std::size_t width = doc["series"]["width"].get<std::size_t>();
    const std::size_t rows = doc["series"]["rows"].size() / width;
    // The engine restored from it is at the cycle of its last sample
    // (sample_every is 1 cycle: a sample at every whole cycle from 1 on).
    const Reply copy = post(g, "/api/sessions", json{{"state", doc}});
    ASSERT_EQ(copy.status, 201) << copy.text.substr(0, 300);
    const json restored = get(g, "/api/sessions/" + copy.body["id"].get<std::string>()).body;
    EXPECT_EQ(restored["samples"], rows) << "document " << k;
    EXPECT_EQ(static_cast<std::size_t>(std::floor(restored["cycle"].get<double>() + 1e-9)), rows)
        << "document " << k;
    ASSERT_EQ(del(g, "/api/sessions/" + copy.body["id"].get<std::string>()).status, 204);
  }
  ASSERT_EQ(post(g, "/api/sessions/s1/pause", json::object()).status, 200);
}

}  // namespace
