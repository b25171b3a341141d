// A session's engine is built on its worker thread: while it builds the
// session answers (state "building", its config as given) and refuses what
// needs the engine with a 409; a failed build leaves it failed with the
// reason, never a crash.
#include "server/sessions/session.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>

#include "core/edmd/config.h"
#include "server/io/errors.h"

namespace gran {
namespace {

using namespace std::chrono_literals;

/// A latch the test opens: the builder waits on it.
struct Gate {
  std::mutex mu;
  std::condition_variable cv;
  bool open = false;
  void wait() {
    std::unique_lock lock(mu);
    cv.wait(lock, [&] { return open; });
  }
  void release() {
    {
      std::lock_guard lock(mu);
      open = true;
    }
    cv.notify_all();
  }
};

EngineSpec small_spec() {
  EngineSpec spec;
  spec.model = SessionModel::kEdmd;
  spec.config = nlohmann::json::object();  // the defaults
  spec.sample_every = 1.0;
  return spec;
}

int conflict_status(const std::function<void()>& call) {
  try {
    call();
  } catch (const DomainError& e) {
    return e.kind() == ErrorKind::kConflict ? 409 : 400;
  }
  return 0;
}

TEST(SessionBuild, AnswersWhileBuildingThenRunsWhenBuilt) {
  Gate gate;
  const EngineSpec spec = small_spec();
  Session s("s1", "test", spec, [&] {
    gate.wait();
    return make_engine(spec);
  });
  EXPECT_EQ(s.state(), SessionState::kBuilding);
  EXPECT_FALSE(s.wait_built(20ms));
  const nlohmann::json d = s.describe();
  EXPECT_EQ(d["state"], "building");
  EXPECT_TRUE(d["config"].is_object());
  EXPECT_FALSE(s.has_engine());
  // What needs the engine waits for no one: a 409 that says why.
  EXPECT_EQ(conflict_status([&] { s.run(1.0); }), 409);
  EXPECT_EQ(conflict_status([&] { s.reset(); }), 409);
  EXPECT_EQ(conflict_status([&] { s.patch_config({{"seed", 2}}); }), 409);
  gate.release();
  ASSERT_TRUE(s.wait_built(10s));
  EXPECT_EQ(s.state(), SessionState::kIdle);
  EXPECT_TRUE(s.has_engine());
  EXPECT_EQ(s.build_error(), nullptr);
  // The built engine fills in the defaults: the full config.
  EXPECT_TRUE(s.describe()["config"].contains("drive"));
  s.run(2.0);
  for (int i = 0; i < 1000 && s.state() == SessionState::kRunning; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(s.state(), SessionState::kFinished);
  EXPECT_GE(s.sample_count(), 2u);
}

TEST(SessionBuild, AFailedBuildLeavesAFailedSessionWithItsReason) {
  Session s("s2", "test", small_spec(), []() -> std::unique_ptr<SessionEngine> {
    throw ConfigError({{"species[0].count", "1000000", "disks that fit the box"}});
  });
  ASSERT_TRUE(s.wait_built(10s));
  EXPECT_EQ(s.state(), SessionState::kFailed);
  ASSERT_NE(s.build_error(), nullptr);
  EXPECT_THROW(std::rethrow_exception(s.build_error()), ConfigError);
  const std::string error = s.status()["error"];
  EXPECT_NE(error.find("building the engine failed"), std::string::npos) << error;
  EXPECT_NE(error.find("species[0].count"), std::string::npos) << error;
  // Nothing to work on: every call that needs the engine is a 409, not a crash.
  EXPECT_EQ(conflict_status([&] { s.snapshot(); }), 409);
  EXPECT_EQ(conflict_status([&] { s.observables(); }), 409);
  EXPECT_EQ(conflict_status([&] { s.run(1.0); }), 409);
  EXPECT_EQ(conflict_status([&] { s.reset(); }), 409);
  EXPECT_FALSE(s.has_engine());
}

TEST(SessionBuild, DeletingWhileBuildingWaitsForTheBuildAndEnds) {
  Gate gate;
  const EngineSpec spec = small_spec();
  std::atomic<bool> built{false};
  auto s = std::make_unique<Session>("s3", "test", spec, [&] {
    gate.wait();
    auto engine = make_engine(spec);
    built = true;
    return engine;
  });
  std::thread opener([&] {
    std::this_thread::sleep_for(50ms);
    gate.release();
  });
  s.reset();  // joins the worker once its build is done
  // The session ended only after its build did (not by abandoning it).
  EXPECT_TRUE(built.load());
  opener.join();
}

}  // namespace
}  // namespace gran
