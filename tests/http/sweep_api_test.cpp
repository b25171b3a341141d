// In-process tests of the server's sweeps (server/sessions/sweep_jobs.h,
// docs/api.md "Sweeps"): a 4-point sweep of the snapshot preset run as a
// job on two threads gives, point by point, the record gransim sweep keeps
// (the same run_point of server/sweep/sweep_plan.h), as JSON and as
// points.csv; the
// bounds are a 400 naming the points bound and a 429; a bad axis is a 400
// naming it; DELETE cancels a running sweep promptly; with --data-dir a
// sweep stopped by a restart comes back and runs only its points not done.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>


#include "core/util/parallel.h"
#include "server/io/presets.h"
#include "server/sweep/sweep_plan.h"
#include "tests/support/api_test_support.h"

namespace {

using namespace gran_test;

/// snapshot (90 disks) at 2 frequencies x 2 seeds, 20 cycles: well under a
/// second a point.
json small_sweep() {
  return {{"preset", "snapshot"},
          {"axes", {"drive.frequency=40,50"}},
          {"seeds", {1, 2}},
          {"cycles", 20}};
}

/// Polls the sweep until it is neither queued nor running (at most 60 s: the
/// sanitizer build is slow); returns the last status.
json wait_for_sweep(const ServerGuard& g, const std::string& id) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  json status;
  while (std::chrono::steady_clock::now() < deadline) {
    status = get(g, "/api/sweeps/" + id).body;
    const std::string state = status.value("state", "");
    if (state != "queued" && state != "running") return status;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ADD_FAILURE() << "sweep " << id << " not done after 60 s: " << status.dump();
  return status;
}

TEST(SweepApi, ASweepGivesTheRecordsOfGransimSweep) {
  ServerGuard g;
  json body = small_sweep();
  // Two threads take the points (one on a one-core machine, where 2 is refused).
  const int jobs = std::min(2, gran::thread_count(0));
  body["jobs"] = jobs;
  const Reply r = post(g, "/api/sweeps", body);
  ASSERT_EQ(r.status, 202) << r.text;
  EXPECT_EQ(r.body["jobs"], jobs);
  EXPECT_EQ(r.body["id"], "w1");
  EXPECT_EQ(r.headers.find("Location")->second, "/api/sweeps/w1");
  EXPECT_EQ(r.body["progress"]["points"], 4);
  EXPECT_FALSE(r.body.contains("points"));

  const json done = wait_for_sweep(g, "w1");
  ASSERT_EQ(done["state"], "done") << done.dump();
  EXPECT_EQ(done["progress"]["done"], 4);
  EXPECT_EQ(done["progress"]["fraction"], 1.0);
  const json& points = done["points"];
  ASSERT_EQ(points.size(), 4u);

  // What gransim sweep --preset snapshot --axis drive.frequency=40,50
  // --seeds 1:2 --cycles 20 runs for each point: the same plan, the same
  // run_point, so the same record to the bit.
  const gran::PresetStore store(std::string(GRAN_SOURCE_DIR) + "/assets/presets");
  gran::SweepSpec spec;
  spec.base = store.load("snapshot");
  spec.axes.push_back(gran::parse_axis("drive.frequency=40,50"));
  spec.seeds = {1, 2};
  spec.length.cycles = 20;
  const std::vector<gran::SweepPoint> plan = gran::plan_sweep(spec);
  ASSERT_EQ(plan.size(), 4u);
  for (std::size_t k = 0; k < plan.size(); ++k) {
    const gran::PointOutcome o = gran::run_point(spec, plan[k], nullptr);
    gran::SweepEntry e;
    e.status = o.ok ? "done" : "failed";
    e.message = o.message;
    e.has_record = o.has_record;
    e.record = o.record;
    const json want = json::parse(gran::sweep_point_json(spec, plan[k], e).dump());
    for (const char* key : {"id", "values", "seed", "status", "message", "record"})
      EXPECT_EQ(points[k][key], want[key]) << "point " << k << " " << key;
  }
  EXPECT_EQ(points[0]["values"]["drive.frequency"], 40);
  EXPECT_EQ(points[3]["values"]["drive.frequency"], 50);
  EXPECT_EQ(points[1]["seed"], 2);

  const Reply csv = get(g, "/api/sweeps/w1?format=csv");
  ASSERT_EQ(csv.status, 200);
  EXPECT_NE(csv.headers.find("Content-Type")->second.find("text/csv"), std::string::npos);
  EXPECT_EQ(csv.text.rfind("id,drive.frequency,seed,status,heavy_left_mean", 0), 0u) << csv.text;
  EXPECT_EQ(std::count(csv.text.begin(), csv.text.end(), '\n'), 5);
  expect_error(get(g, "/api/sweeps/w1?format=xml"), 400, "format");

  const Reply list = get(g, "/api/sweeps");
  ASSERT_EQ(list.status, 200);
  ASSERT_EQ(list.body["sweeps"].size(), 1u);
  EXPECT_FALSE(list.body["sweeps"][0].contains("points"));
  EXPECT_EQ(list.body["max_sweeps"], 8);
  EXPECT_EQ(list.body["max_points"], 256);
}

TEST(SweepApi, BadRequestsAre400NamingTheField) {
  ServerGuard g;
  json big = small_sweep();
  big["axes"] = {"drive.frequency=10:100:20", "drive.amplitude=0.1:0.2:20"};
  Reply r = post(g, "/api/sweeps", big);
  expect_error(r, 400, "axes[1]");  // 20 x 20 > 256: the second axis has room for 12
  EXPECT_NE(r.body["error"]["message"].get<std::string>().find("at most 256 points"),
            std::string::npos) << r.text;
  // A range is bounded before it is expanded: 20 axes of 1e6 values each
  // (20 bytes apiece) are refused at the first, never built (the message is
  // the pre-expansion check's), and so are 150 of them.
  for (int axes : {20, 150}) {
    big["axes"] = json::array();
    for (int k = 0; k < axes; ++k) big["axes"].push_back(std::to_string(k) + ".k=0:1:1000000");
    r = post(g, "/api/sweeps", big);
    expect_error(r, 400, "axes[0]");
    EXPECT_NE(r.body["error"]["message"].get<std::string>().find(
                  "n = 1000000 values, more than the 256 points the sweep may still have"),
              std::string::npos)
        << r.text;
  }
  big["axes"] = {"drive.frequency=40,50",
                 json{{"key", "seed"}, {"values", json(std::vector<int>(200, 1))}}};
  expect_error(post(g, "/api/sweeps", big), 400, "axes[1]");  // 2 x 200 > 256

  json bad = small_sweep();
  bad["axes"] = {"drive.frequncy=40,50"};
  r = post(g, "/api/sweeps", bad);
  expect_error(r, 400, "axes");
  EXPECT_NE(r.body["error"]["message"].get<std::string>().find("drive.frequncy"),
            std::string::npos) << r.text;
  bad["axes"] = {"drive.frequency=50:10"};
  r = post(g, "/api/sweeps", bad);
  expect_error(r, 400, "axes[0]");
  EXPECT_NE(r.body["error"]["message"].get<std::string>().find("allowed"), std::string::npos);
  bad["axes"] = {"drive.frequency=40,-1"};
  expect_error(post(g, "/api/sweeps", bad), 400, "axes");
  bad["axes"] = json::array();
  expect_error(post(g, "/api/sweeps", bad), 400, "axes");

  bad = small_sweep();
  bad.erase("cycles");
  expect_error(post(g, "/api/sweeps", bad), 400, "cycles");
  bad["time"] = 1.0;
  bad["events"] = 10;
  expect_error(post(g, "/api/sweeps", bad), 400, "cycles");
  bad.erase("time");
  bad["events"] = 0;  // a point that runs no event: refused, as cycles 0 is
  expect_error(post(g, "/api/sweeps", bad), 400, "events");
  bad.erase("events");
  bad["cycles"] = 1e300;  // as POST .../run: a point must end
  expect_error(post(g, "/api/sweeps", bad), 400, "cycles");
  bad = small_sweep();
  bad["seeds"] = {1, -2};
  expect_error(post(g, "/api/sweeps", bad), 400, "seeds");
  bad = small_sweep();
  bad["preset"] = "no-such";
  expect_error(post(g, "/api/sweeps", bad), 400, "preset");
  bad["preset"] = "phase1";  // a mean-field preset
  expect_error(post(g, "/api/sweeps", bad), 400, "preset");
  bad = small_sweep();
  for (const json& jobs : {json(0), json(gran::thread_count(0) + 1), json(1.5), json("2")}) {
    bad["jobs"] = jobs;
    r = post(g, "/api/sweeps", bad);
    expect_error(r, 400, "jobs");
    EXPECT_NE(r.body["error"]["message"].get<std::string>().find("allowed an integer from 1 to"),
              std::string::npos) << r.text;
  }
  expect_error(post(g, "/api/sweeps", std::string("[1]")), 400);
  expect_error(get(g, "/api/sweeps?x=1"), 400, "x");
  expect_error(get(g, "/api/sweeps/zz"), 404, "id");
  EXPECT_EQ(get(g, "/api/sweeps").body["sweeps"].size(), 0u);
}

TEST(SweepApi, SweepsAreBoundedAndDeleteCancelsPromptly) {
  ServerGuard g;
  // Eight points of 100000 cycles each: minutes, still running when deleted.
  const json slow = {{"preset", "snapshot"},
                     {"axes", {"drive.frequency=40:50:8"}},
                     {"cycles", 100000}};
  const json tiny = {{"preset", "snapshot"}, {"axes", {"drive.frequency=40"}}, {"events", 100}};
  ASSERT_EQ(post(g, "/api/sweeps", slow).status, 202);
  for (int k = 1; k < 8; ++k) ASSERT_EQ(post(g, "/api/sweeps", tiny).status, 202);
  const Reply over = post(g, "/api/sweeps", tiny);
  expect_error(over, 429);
  EXPECT_NE(over.text.find("max_sweeps"), std::string::npos) << over.text;

  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (get(g, "/api/sweeps/w1").body["state"] != "running" &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // inside its first point
  const auto deleted = std::chrono::steady_clock::now();
  ASSERT_EQ(del(g, "/api/sweeps/w1").status, 204);
  expect_error(get(g, "/api/sweeps/w1"), 404, "id");
  expect_error(del(g, "/api/sweeps/w1"), 404, "id");
  // The worker leaves s1 within a chunk of events and runs the tiny ones.
  const json next = wait_for_sweep(g, "w8");
  EXPECT_EQ(next["state"], "done") << next.dump();
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - deleted).count();
  EXPECT_LT(waited, 10.0);
  const Reply again = post(g, "/api/sweeps", tiny);
  ASSERT_EQ(again.status, 202) << again.text;
  EXPECT_EQ(again.body["id"], "w9");  // ids are never reused
}

TEST(SweepApi, OpenApiDocumentNamesTheSweepRoutes) {
  ServerGuard g;
  const json paths = get(g, "/api/openapi.json").body["paths"];
  for (const auto& [path, method] :
       std::vector<std::pair<std::string, std::string>>{{"/api/sweeps", "get"},
                                                        {"/api/sweeps", "post"},
                                                        {"/api/sweeps/{id}", "get"},
                                                        {"/api/sweeps/{id}", "delete"}}) {
    ASSERT_TRUE(paths.contains(path)) << path;
    EXPECT_TRUE(paths[path].contains(method)) << method << " " << path;
  }
}

// --data-dir: granserve stopped while a sweep runs keeps it in
// DATA/sweeps/w1.json; the next granserve on the same dir lists it again and
// runs only the points not done (their wall times are the ones of before),
// to the records a run without a restart gives; ids are not reused; DELETE
// removes the file; a damaged file is set aside, not loaded, not deleted.
TEST(SweepApi, SweepsSurviveARestartAndResume) {
  namespace fs = std::filesystem;
  const TempDir temp("sweeps");
  const fs::path& dir = temp.path();
  const gran::ServerOptions options = with_data_dir(dir);
  // 4 points of 600 cycles of snapshot: ~0.1-1 s each, so the stop lands
  // with at least one point done and one not.
  json body = small_sweep();
  body["cycles"] = 600;
  json before;
  {
    ServerGuard g(options);
    ASSERT_EQ(post(g, "/api/sweeps", body).status, 202);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (std::chrono::steady_clock::now() < deadline) {
      before = get(g, "/api/sweeps/w1").body;
      if (before["progress"]["done"].get<int>() >= 1) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ASSERT_GE(before["progress"]["done"].get<int>(), 1) << before.dump();
    g.stop();
  }
  const json saved = json::parse(std::ifstream(dir / "sweeps/w1.json"));
  EXPECT_EQ(saved["state"], "queued");
  int done_before = 0;
  for (const json& p : saved["points"]) done_before += p["status"] == "done";
  ASSERT_GE(done_before, 1);
  ASSERT_LT(done_before, 4) << "every point finished before the stop; the test needs longer points";
  std::ofstream(dir / "sweeps/w7.json") << "{\"version\": 1, \"id\": ";  // cut short
  {
    ServerGuard g(options);
    const json after = wait_for_sweep(g, "w1");
    ASSERT_EQ(after["state"], "done") << after.dump();
    EXPECT_EQ(after["progress"]["done"], 4);
    for (std::size_t k = 0; k < 4; ++k) {
      if (saved["points"][k]["status"] != "done") continue;
      // Not run again: the record and the wall time are the saved ones.
      EXPECT_EQ(after["points"][k]["wall_seconds"], saved["points"][k]["wall_seconds"]) << k;
      EXPECT_EQ(after["points"][k]["record"], saved["points"][k]["record"]) << k;
    }
    // The records are those of the same sweep run without a restart.
    const Reply fresh = post(g, "/api/sweeps", body);
    ASSERT_EQ(fresh.status, 202) << fresh.text;
    EXPECT_EQ(fresh.body["id"], "w2");
    const json whole = wait_for_sweep(g, "w2");
    for (std::size_t k = 0; k < 4; ++k)
      EXPECT_EQ(after["points"][k]["record"], whole["points"][k]["record"]) << k;
    EXPECT_TRUE(fs::exists(dir / "sweeps/w7.json.unreadable"));
    EXPECT_EQ(get(g, "/api/sweeps").body["sweeps"].size(), 2u);
    ASSERT_EQ(del(g, "/api/sweeps/w2").status, 204);
    EXPECT_FALSE(fs::exists(dir / "sweeps/w2.json"));
  }
  {
    ServerGuard g(options);
    const json list = get(g, "/api/sweeps").body["sweeps"];
    ASSERT_EQ(list.size(), 1u);
    EXPECT_EQ(list[0]["id"], "w1");
    EXPECT_EQ(list[0]["state"], "done");
    EXPECT_EQ(post(g, "/api/sweeps", small_sweep()).body["id"], "w3");  // w2 is not reused
  }
  // A sweep saved by a granserve whose sweep ids were s1, s2, ... (they
  // looked like session ids) comes back as w5, its file renamed.
  {
    json legacy = json::parse(std::ifstream(dir / "sweeps/w1.json"));
    legacy["id"] = "s5";
    std::ofstream(dir / "sweeps/s5.json") << legacy.dump();
    ServerGuard g(options);
    const Reply r = get(g, "/api/sweeps/w5");
    ASSERT_EQ(r.status, 200) << r.text;
    EXPECT_EQ(r.body["state"], "done");
    EXPECT_FALSE(fs::exists(dir / "sweeps/s5.json"));
    EXPECT_EQ(json::parse(std::ifstream(dir / "sweeps/w5.json"))["id"], "w5");
    EXPECT_EQ(post(g, "/api/sweeps", small_sweep()).body["id"], "w6");
  }
}

}  // namespace
