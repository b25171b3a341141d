// In-process tests of the phase-diagram jobs (server/sessions/phase_jobs.h,
// docs/api.md "Phase diagrams"): a small phase1 grid run as a job gives the
// document `gransim phase` computes, the bounds are 400s naming the field,
// the number of jobs is bounded (429), and DELETE cancels a running job.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

// Eigen (core/) before httplib (tests/support/api_test_support.h): see phase_jobs.cpp.
#include "core/meanfield/phase_diagram.h"
#include "server/io/mean_field_json.h"
#include "server/io/presets.h"
#include "tests/support/api_test_support.h"

namespace {

using namespace gran_test;

/// phase1 on a 2 x 3 grid with 2 bisection steps: about ten runs, well under
/// a second.
json small_job() {
  return {{"preset", "phase1"},
          {"config", {{"sweep", {{"nx", 2}, {"ny", 3}, {"bisection_steps", 2}}}}}};
}

/// Polls the job until its state is neither queued nor running (at most 60 s:
/// the sanitizer build is slow); returns the last status.
json wait_for_job(const ServerGuard& g, const std::string& id) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  json status;
  while (std::chrono::steady_clock::now() < deadline) {
    status = get(g, "/api/phase-diagrams/" + id).body;
    const std::string state = status.value("state", "");
    if (state != "queued" && state != "running") return status;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ADD_FAILURE() << "phase diagram " << id << " not done after 60 s: " << status.dump();
  return status;
}

TEST(PhaseApi, AJobGivesTheDocumentOfGransimPhase) {
  ServerGuard g;
  const Reply r = post(g, "/api/phase-diagrams", small_job());
  ASSERT_EQ(r.status, 202) << r.text;
  const std::string id = r.body["id"];
  EXPECT_EQ(id, "p1");
  EXPECT_EQ(r.headers.find("Location")->second, "/api/phase-diagrams/p1");
  EXPECT_TRUE(r.body["state"] == "queued" || r.body["state"] == "running") << r.text;
  EXPECT_EQ(r.body["grid"], json({{"nx", 2}, {"ny", 3}}));
  EXPECT_EQ(r.body["threads"], 1);  // the server's default: sessions share the cores
  EXPECT_EQ(r.body["progress"]["grid_runs"], 6);
  EXPECT_FALSE(r.body.contains("result"));

  const json done = wait_for_job(g, id);
  ASSERT_EQ(done["state"], "done") << done.dump();
  const json& result = done["result"];
  EXPECT_EQ(result["preset"], "phase1");
  EXPECT_EQ(result["figure"], "phase1");
  // Every run was counted, the grid first.
  EXPECT_EQ(done["progress"]["runs"], result["runs"]);
  EXPECT_EQ(done["progress"]["grid_fraction"], 1.0);

  // The same computation as `gransim phase --preset phase1 --grid 2,3
  // --set sweep.bisection_steps=2`: the mean-field model is deterministic,
  // so every point, transition and stability point is the same to the bit.
  const gran::PresetStore store(std::string(GRAN_SOURCE_DIR) + "/assets/presets");
  json doc = store.load("phase1");
  doc.merge_patch(small_job()["config"]);
  gran::PhaseSweep sweep = gran::phase_sweep_from_json(doc);
  sweep.threads = 1;
  const json want = gran::phase_document_json(gran::compute_phase_diagram(sweep), "phase1", doc);
  for (const char* key : {"axis", "x", "R_MF", "params", "grid", "transitions", "hopf", "pitchfork",
                          "runs", "threads"}) {
    EXPECT_EQ(result[key], want[key]) << key;
  }
  EXPECT_EQ(result["grid"].size(), 6u);

  const Reply list = get(g, "/api/phase-diagrams");
  ASSERT_EQ(list.status, 200);
  ASSERT_EQ(list.body["phase_diagrams"].size(), 1u);
  EXPECT_FALSE(list.body["phase_diagrams"][0].contains("result"));  // listed without results
  EXPECT_EQ(list.body["max_jobs"], 8);
}

TEST(PhaseApi, BadRequestsAre400NamingTheField) {
  ServerGuard g;
  json big = small_job();
  big["config"]["sweep"]["nx"] = 65;
  Reply r = post(g, "/api/phase-diagrams", big);
  expect_error(r, 400, "config.sweep.nx");
  EXPECT_NE(r.body["error"]["message"].get<std::string>().find("at most 64"), std::string::npos);
  big["config"]["sweep"]["nx"] = 2;
  big["config"]["sweep"]["ny"] = 100;
  expect_error(post(g, "/api/phase-diagrams", big), 400, "config.sweep.ny");
  // Below the range the message gives the server's bound too.
  big["config"]["sweep"]["ny"] = 0;
  r = post(g, "/api/phase-diagrams", big);
  expect_error(r, 400, "config.sweep.ny");
  EXPECT_NE(r.body["error"]["message"].get<std::string>().find("on the server at most 64"),
            std::string::npos) << r.text;

  expect_error(post(g, "/api/phase-diagrams", json{{"preset", "panels4-A"}}), 400, "preset");
  expect_error(post(g, "/api/phase-diagrams", json{{"preset", "no-such"}}), 400, "preset");
  expect_error(post(g, "/api/phase-diagrams", json{{"preset", "phase1"}, {"grid", 3}}), 400,
               "grid");
  // A mean-field preset without a sweep, and a sweep value the core refuses.
  expect_error(post(g, "/api/phase-diagrams", json{{"preset", "mft_solut-A"}}), 400,
               "config.sweep");
  json bad = small_job();
  bad["config"]["sweep"]["R_min"] = -1.0;
  expect_error(post(g, "/api/phase-diagrams", bad), 400);
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bad = small_job();
  bad["config"]["sweep"]["threads"] = cores + 1;
  expect_error(post(g, "/api/phase-diagrams", bad), 400, "config.sweep.threads");
  expect_error(post(g, "/api/phase-diagrams", std::string("[1]")), 400);
  expect_error(get(g, "/api/phase-diagrams?x=1"), 400, "x");
  // Nothing was queued by the refused calls.
  EXPECT_EQ(get(g, "/api/phase-diagrams").body["phase_diagrams"].size(), 0u);
}

TEST(PhaseApi, JobsAreBoundedAndDeleteFreesOne) {
  ServerGuard g;
  // One run each (1 x 2 grid, no bisection).
  const json tiny = {{"preset", "phase1"},
                     {"config", {{"sweep", {{"nx", 1}, {"ny", 2}, {"bisection_steps", 0}}}}}};
  for (int k = 0; k < 8; ++k) ASSERT_EQ(post(g, "/api/phase-diagrams", tiny).status, 202);
  expect_error(post(g, "/api/phase-diagrams", tiny), 429);
  ASSERT_EQ(del(g, "/api/phase-diagrams/p3").status, 204);
  expect_error(get(g, "/api/phase-diagrams/p3"), 404, "id");
  expect_error(del(g, "/api/phase-diagrams/p3"), 404, "id");
  expect_error(get(g, "/api/phase-diagrams/zz"), 404, "id");
  const Reply again = post(g, "/api/phase-diagrams", tiny);
  ASSERT_EQ(again.status, 202) << again.text;
  EXPECT_EQ(again.body["id"], "p9");  // ids are never reused
  EXPECT_EQ(wait_for_job(g, "p9")["state"], "done");
}

TEST(PhaseApi, DeleteCancelsARunningJob) {
  ServerGuard g;
  // The full phase1 preset (64 x 64, ten bisection steps) on one thread takes
  // 15 s or more: it is still running when deleted.
  const Reply big = post(g, "/api/phase-diagrams", json{{"preset", "phase1"}});
  ASSERT_EQ(big.status, 202) << big.text;
  ASSERT_EQ(post(g, "/api/phase-diagrams", small_job()).status, 202);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (get(g, "/api/phase-diagrams/p1").body["state"] != "running" &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const auto deleted = std::chrono::steady_clock::now();
  ASSERT_EQ(del(g, "/api/phase-diagrams/p1").status, 204);
  expect_error(get(g, "/api/phase-diagrams/p1"), 404, "id");
  // The worker leaves the cancelled job after its current run and takes the
  // next one. Had p1 gone on, p2 would wait for its 5186 runs (15.6 s on one
  // core of the release build, longer under the sanitizers); p2's own ten
  // runs and one last run of p1 take milliseconds (1.5 ms a run), so 10 s
  // leaves room for a loaded machine and still tells the two apart.
  const json next = wait_for_job(g, "p2");
  EXPECT_EQ(next["state"], "done") << next.dump();
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - deleted).count();
  EXPECT_LT(waited, 10.0);
}

// --data-dir: a finished phase diagram is listed again after a restart with
// its result; one running when granserve stopped is queued again (it runs
// from the start); ids are not reused; DELETE removes the file; a damaged
// file is set aside, not loaded, not deleted.
TEST(PhaseApi, PhaseDiagramsSurviveARestart) {
  namespace fs = std::filesystem;
  const TempDir temp("phases");
  const fs::path& dir = temp.path();
  const gran::ServerOptions options = with_data_dir(dir);
  json first;
  {
    ServerGuard g(options);
    ASSERT_EQ(post(g, "/api/phase-diagrams", small_job()).status, 202);
    first = wait_for_job(g, "p1");
    ASSERT_EQ(first["state"], "done") << first.dump();
    // The whole phase1 preset runs for 15 s or more: it is running (or
    // queued) when granserve stops.
    ASSERT_EQ(post(g, "/api/phase-diagrams", json{{"preset", "phase1"}}).status, 202);
    g.stop();
  }
  EXPECT_EQ(json::parse(std::ifstream(dir / "phase-diagrams/p1.json"))["state"], "done");
  EXPECT_EQ(json::parse(std::ifstream(dir / "phase-diagrams/p2.json"))["state"], "queued");
  std::ofstream(dir / "phase-diagrams/p7.json") << "{\"version\": 1, \"id\": ";  // cut short
  {
    ServerGuard g(options);
    const json p1 = get(g, "/api/phase-diagrams/p1").body;
    ASSERT_EQ(p1["state"], "done") << p1.dump();
    EXPECT_EQ(p1["result"], first["result"]);  // the same document, every number
    EXPECT_EQ(p1["progress"], first["progress"]);
    const std::string p2 = get(g, "/api/phase-diagrams/p2").body["state"];
    EXPECT_TRUE(p2 == "queued" || p2 == "running") << p2;
    EXPECT_TRUE(fs::exists(dir / "phase-diagrams/p7.json.unreadable"));
    EXPECT_EQ(get(g, "/api/phase-diagrams").body["phase_diagrams"].size(), 2u);
    ASSERT_EQ(del(g, "/api/phase-diagrams/p2").status, 204);  // cancels it
    EXPECT_FALSE(fs::exists(dir / "phase-diagrams/p2.json"));
    const Reply third = post(g, "/api/phase-diagrams", small_job());
    EXPECT_EQ(third.body["id"], "p3");  // p2 is not reused
    EXPECT_EQ(wait_for_job(g, "p3")["state"], "done");
  }
  {
    ServerGuard g(options);
    const json list = get(g, "/api/phase-diagrams").body["phase_diagrams"];
    ASSERT_EQ(list.size(), 2u);
    EXPECT_EQ(list[0]["id"], "p1");
    EXPECT_EQ(list[1]["id"], "p3");
    // A fresh computation of the same job: the same document but its wall time.
    json again = get(g, "/api/phase-diagrams/p3").body["result"], want = first["result"];
    again.erase("seconds");
    want.erase("seconds");
    EXPECT_EQ(again, want);
  }
}

TEST(PhaseApi, OpenApiDocumentNamesThePhaseRoutes) {
  ServerGuard g;
  const json paths = get(g, "/api/openapi.json").body["paths"];
  for (const auto& [path, method] :
       std::vector<std::pair<std::string, std::string>>{{"/api/phase-diagrams", "get"},
                                                        {"/api/phase-diagrams", "post"},
                                                        {"/api/phase-diagrams/{id}", "get"},
                                                        {"/api/phase-diagrams/{id}", "delete"}}) {
    ASSERT_TRUE(paths.contains(path)) << path;
    EXPECT_TRUE(paths[path].contains(method)) << method << " " << path;
  }
  EXPECT_TRUE(paths["/api/phase-diagrams"]["post"]["responses"].contains("202"));
  EXPECT_TRUE(paths["/api/phase-diagrams"]["post"]["responses"].contains("429"));
}

}  // namespace
