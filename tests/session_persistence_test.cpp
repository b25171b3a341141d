// --data-dir: every session is saved when the server stops and comes back,
// with its id, series and state, at the next start.
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "tests/api_test_support.h"

namespace {

using namespace gran_test;
namespace fs = std::filesystem;

class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(fs::temp_directory_path() /
              ("granserve-" + name + "-" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

gran::ServerOptions with_data_dir(const fs::path& dir) {
  gran::ServerOptions o = test_options();
  o.data_dir = dir.string();
  return o;
}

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
    EXPECT_EQ(g.server().save_sessions(), 2);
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
    EXPECT_EQ(g.server().save_sessions(), 2);
  }
  EXPECT_FALSE(fs::exists(dir.path() / "sessions" / "s1.json"));
  ServerGuard g(with_data_dir(dir.path()));
  const json list = get(g, "/api/sessions").body["sessions"];
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0]["id"], "s2");
  EXPECT_EQ(list[1]["id"], "s3");
  // The newest session deleted before a restart: its id is not given again.
  EXPECT_EQ(del(g, "/api/sessions/s3").status, 204);
  g.stop();
  EXPECT_EQ(g.server().save_sessions(), 1);
  ServerGuard again(with_data_dir(dir.path()));
  EXPECT_EQ(create(again, json{{"preset", "snapshot"}}), "s4");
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

TEST(SessionPersistence, NoDataDirSavesNothing) {
  ServerGuard g;
  g.stop();
  EXPECT_EQ(g.server().save_sessions(), 0);
}

}  // namespace
