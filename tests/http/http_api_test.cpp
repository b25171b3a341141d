// In-process tests of the REST API (docs/api.md): every route and every error
// code, on a free loopback port. Sessions use the `snapshot` preset (90
// disks: a cycle costs a few hundred events) with fixed seeds.
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/analysis/control_parameter.h"
#include "server/io/config_json.h"
#include "server/io/json_path.h"
#include "server/io/presets.h"
#include "server/sessions/sample_series.h"
#include "tests/support/api_test_support.h"

namespace {

using namespace gran_test;

TEST(HttpApi, PresetsListEveryPresetWithItsDerivedR) {
  ServerGuard g;
  const Reply r = get(g, "/api/presets");
  ASSERT_EQ(r.status, 200);
  const gran::PresetStore store(std::string(GRAN_SOURCE_DIR) + "/assets/presets");
  std::set<std::string> names;
  for (const json& p : r.body["presets"]) {
    names.insert(p["name"]);
    EXPECT_TRUE(p.contains("figure"));
    EXPECT_TRUE(p.contains("description"));
    EXPECT_TRUE(p["parameters"].is_object());
  }
  EXPECT_EQ(names.size(), store.names().size());
  int captioned = 0;
  for (const json& p : r.body["presets"]) {
    if (p["name"] == "panels4-A") {
      // The caption prints R = 5.8 rounded to one decimal.
      EXPECT_NEAR(p["derived"]["R"].get<double>(), 5.8, 0.05);
    }
    // Every entry carries its figure caption's numbers as the file has them.
    const json doc = store.load(p["name"]);
    ASSERT_TRUE(p.contains("caption")) << p["name"];
    EXPECT_EQ(p["caption"], doc.contains("caption") ? doc["caption"] : json::object()) << p["name"];
    if (!p["caption"].empty()) ++captioned;
    if (p["model"] == "edmd" && p["caption"].contains("R")) {
      // The caption rounds R to one decimal: the derived R is within half a unit of it.
      EXPECT_NEAR(p["derived"]["R"].get<double>(), p["caption"]["R"].get<double>(), 0.05 + 1e-9)
          << p["name"];
    }
  }
  EXPECT_EQ(captioned, 13);  // panels4 A-D, panels4dp A-D, mft_solut A-D, distribu's printed A
  const Reply d = get(g, "/api/presets/panels4-D");
  ASSERT_EQ(d.status, 200);
  EXPECT_EQ(d.body["caption"], json({{"R", 39.0}}));
  EXPECT_EQ(get(g, "/api/presets/snapshot").body["caption"], json::object());
  const Reply one = get(g, "/api/presets/panels4-C");
  ASSERT_EQ(one.status, 200);
  // What the preset reproduces, claim by claim, as the file has it; not a
  // parameter.
  EXPECT_EQ(one.body["reproduces"], store.load("panels4-C")["reproduces"]);
  EXPECT_FALSE(one.body["parameters"].contains("reproduces"));
  EXPECT_EQ(one.body["model"], "edmd");
  expect_error(get(g, "/api/presets/no-such"), 404, "name");
}

// The page builds its form from GET /api/schema instead of a copy of the
// engine's defaults and names: the defaults are the engine's (they read back
// as a default SimConfig) and every listed choice is accepted by a create.
TEST(HttpApi, SchemaServesTheEnginesDefaultsAndAllowedNames) {
  ServerGuard g;
  const Reply r = get(g, "/api/schema");
  ASSERT_EQ(r.status, 200) << r.text;
  const json& defaults = r.body["edmd"]["defaults"];
  EXPECT_EQ(gran::to_json(gran::sim_config_from_json(defaults)), defaults);
  EXPECT_EQ(defaults, gran::to_json(gran::SimConfig{}));
  const json& choices = r.body["edmd"]["choices"];
  ASSERT_EQ(choices["drive.waveform"].size(), std::size(gran::kWaveformNames));
  ASSERT_EQ(choices["restitution.base_law"].size(), std::size(gran::kBaseLawNames));
  ASSERT_EQ(choices["restitution.law"].size(), std::size(gran::kRestitutionLawNames));
  for (const auto& [key, names] : choices.items()) {
    for (const json& name : names) {
      SCOPED_TRACE(key + " = " + name.get<std::string>());
      json config = json::object();
      gran::set_at_path(config, key, name);
      if (key == "restitution.base_law" && name == "constant") config["restitution"]["base"] = 0.9;
      const Reply c = post(g, "/api/sessions", json{{"preset", "snapshot"}, {"config", config}});
      EXPECT_EQ(c.status, 201) << c.text;
      if (c.status == 201) {
        EXPECT_EQ(del(g, "/api/sessions/" + c.body["id"].get<std::string>()).status, 204);
      }
    }
  }
  std::vector<std::string> meta = r.body["metadata_keys"];
  EXPECT_EQ(meta, gran::preset_metadata_keys());
  EXPECT_TRUE(r.body["meanfield"]["defaults"].contains("R_MF")) << r.text;
  expect_error(get(g, "/api/schema?x=1"), 400, "x");
}

TEST(HttpApi, StartsWithAReadyDefaultSession) {
  ServerGuard g;
  const Reply r = get(g, "/api/sessions");
  ASSERT_EQ(r.status, 200);
  ASSERT_EQ(r.body["sessions"].size(), 1u);
  EXPECT_EQ(r.body["sessions"][0]["preset"], "snapshot");
  EXPECT_EQ(r.body["sessions"][0]["state"], "idle");

  gran::ServerOptions none = test_options();
  none.default_session = "none";
  ServerGuard empty(none);
  EXPECT_EQ(get(empty, "/api/sessions").body["sessions"].size(), 0u);
}

TEST(HttpApi, CreateResolvesPresetOverridesAndSeed) {
  ServerGuard g;
  const Reply r = post(g, "/api/sessions",
                       json{{"preset", "snapshot"},
                            {"config", {{"drive", {{"frequency", 40.0}}}}},
                            {"seed", 7}});
  ASSERT_EQ(r.status, 201) << r.text;
  EXPECT_EQ(r.headers.find("Location")->second, "/api/sessions/" + r.body["id"].get<std::string>());
  EXPECT_EQ(r.body["model"], "edmd");
  EXPECT_EQ(r.body["config"]["drive"]["frequency"], 40.0);
  EXPECT_EQ(r.body["config"]["drive"]["amplitude"], 0.2);
  EXPECT_EQ(r.body["config"]["seed"], 7);
  EXPECT_EQ(r.body["config"]["box"]["width"], 17.0);  // from the preset
  const gran::SimConfig config = gran::sim_config_from_json(r.body["config"]);
  EXPECT_DOUBLE_EQ(r.body["derived"]["R"].get<double>(), gran::control_parameter_R(config));

  // Without a preset the defaults of core/edmd/config.h apply.
  const Reply plain = post(g, "/api/sessions", json{{"model", "edmd"}});
  ASSERT_EQ(plain.status, 201) << plain.text;
  EXPECT_EQ(plain.body["config"]["box"]["width"], gran::SimConfig{}.box.width);
}

TEST(HttpApi, CreateRejectsBadRequestsNamingTheKey) {
  ServerGuard g;
  Reply r = post(g, "/api/sessions", std::string("{\"preset\": "));
  expect_error(r, 400);
  EXPECT_NE(r.body["error"]["message"].get<std::string>().find("JSON"), std::string::npos);
  expect_error(post(g, "/api/sessions", std::string("[1, 2]")), 400);
  expect_error(post(g, "/api/sessions", json{{"preset", "snapshot"}, {"colour", 1}}), 400,
               "colour");
  expect_error(post(g, "/api/sessions", json{{"preset", "snapshot"}, {"config", {{"foo", 1}}}}),
               400, "config.foo");
  expect_error(post(g, "/api/sessions",
                    json{{"preset", "snapshot"}, {"config", {{"drive", {{"frequency", "x"}}}}}}),
               400, "config.drive.frequency");
  r = post(g, "/api/sessions",
           json{{"preset", "snapshot"}, {"config", {{"restitution", {{"r", 1.5}}}}}});
  expect_error(r, 400, "config.restitution.r");
  EXPECT_NE(r.body["error"]["message"].get<std::string>().find("(0, 1]"), std::string::npos)
      << r.text;
  expect_error(post(g, "/api/sessions", json{{"preset", "nope"}}), 400, "preset");
  expect_error(post(g, "/api/sessions", json{{"model", "meanfield"}, {"preset", "snapshot"}}), 400,
               "model");
  expect_error(post(g, "/api/sessions", json{{"model", "lattice-boltzmann"}}), 400, "model");
  expect_error(post(g, "/api/sessions", json{{"preset", "snapshot"}, {"seed", -1}}), 400, "seed");
  expect_error(post(g, "/api/sessions", json{{"preset", "snapshot"}, {"sample_every", 0}}), 400,
               "sample_every");
}

TEST(HttpApi, MaxSessionsGives429) {
  gran::ServerOptions o = test_options();
  o.max_sessions = 2;  // the default session takes one
  ServerGuard g(o);
  create(g, json{{"preset", "snapshot"}});
  expect_error(post(g, "/api/sessions", json{{"preset", "snapshot"}}), 429);
  EXPECT_EQ(del(g, "/api/sessions/s1").status, 204);
  EXPECT_EQ(post(g, "/api/sessions", json{{"preset", "snapshot"}}).status, 201);
}

TEST(HttpApi, OversizedBodyGives413) {
  gran::ServerOptions o = test_options();
  o.max_body_mib = 1;
  ServerGuard g(o);
  const std::string big = "{\"preset\": \"" + std::string((1 << 20) + 16, 'x') + "\"}";
  const Reply r = post(g, "/api/sessions", big);
  expect_error(r, 413);
  EXPECT_NE(r.text.find("1 MiB (granserve --max-body-mib)"), std::string::npos) << r.text;
  // Just under the bound the body is read and judged on its content.
  const std::string fits = "{\"preset\": \"" + std::string((1 << 20) - 64, 'x') + "\"}";
  expect_error(post(g, "/api/sessions", fits), 400, "preset");
}

TEST(HttpApi, AStateOfSeveralMiBRestoresUnderTheDefaultBound) {
  // A mean-field session sampled 100 times per unit of time: 20000 samples,
  // a state document of a few MiB, as a paper-length event-driven run gives.
  ServerGuard g;
  const std::string id = create(g, json{{"preset", "mft_solut-B"}, {"sample_every", 0.01}});
  ASSERT_EQ(post(g, "/api/sessions/" + id + "/run", json{{"cycles", 200}}).status, 200);
  wait_until_stopped(g, id);
  const Reply state = get(g, "/api/sessions/" + id + "/state");
  ASSERT_EQ(state.status, 200);
  const std::string body = json{{"state", state.body}}.dump();
  ASSERT_GT(body.size(), 2u << 20) << "the document must exceed the old 1 MiB bound";
  ASSERT_LT(body.size(), static_cast<std::size_t>(test_options().max_body_mib) << 20);
  const Reply restored = post(g, "/api/sessions", body);
  ASSERT_EQ(restored.status, 201) << restored.text.substr(0, 300);
  const std::string copy = restored.body["id"];
  EXPECT_EQ(restored.body["samples"], state.body["series"]["rows"].size() /
                                          state.body["series"]["width"].get<std::size_t>());
  EXPECT_EQ(get(g, "/api/sessions/" + copy + "/occupation").body["samples"],
            get(g, "/api/sessions/" + id + "/occupation").body["samples"]);
}

// "averages": "looks" takes a session's time averages from 16 looks per
// cycle (the checked alternative of the exact integrals, the default): 10
// cycles are 160 looks exactly, the state document keeps the mode across a
// restore, and a bad value or a mean-field session is a 400 naming the field.
TEST(HttpApi, ASessionTakesTheAveragesMode) {
  ServerGuard g;
  EXPECT_EQ(get(g, "/api/sessions/s1").body["averages"], "exact");
  const std::string id = create(g, json{{"preset", "snapshot"}, {"averages", "looks"}});
  EXPECT_EQ(get(g, "/api/sessions/" + id).body["averages"], "looks");
  ASSERT_EQ(post(g, "/api/sessions/" + id + "/run", json{{"cycles", 10}}).status, 200);
  wait_until_stopped(g, id);
  EXPECT_EQ(get(g, "/api/sessions/" + id + "/observables").body["samples"].get<double>(), 160.0);
  const Reply state = get(g, "/api/sessions/" + id + "/state");
  ASSERT_EQ(state.status, 200);
  EXPECT_EQ(state.body["averages"], "looks");
  const Reply restored = post(g, "/api/sessions", json{{"state", state.body}});
  ASSERT_EQ(restored.status, 201) << restored.text.substr(0, 300);
  EXPECT_EQ(get(g, "/api/sessions/" + restored.body["id"].get<std::string>()).body["averages"],
            "looks");
  expect_error(post(g, "/api/sessions", json{{"preset", "snapshot"}, {"averages", "fast"}}), 400,
               "averages");
  expect_error(post(g, "/api/sessions", json{{"preset", "mft_solut-B"}, {"averages", "looks"}}),
               400, "averages");
}

// No Brotli (httplib 0.11 compresses at quality 11: 24 s for a 6.8 MB
// series): a browser's Accept-Encoding gets gzip, "br" alone the plain body,
// the same document either way.
TEST(HttpApi, ResponsesAreGzippedNotBrotliCompressed) {
  ServerGuard g;
  httplib::Client c = g.client();
  c.set_decompress(false);  // the bytes as sent
  const auto browser = c.Get("/api/presets", {{"Accept-Encoding", "gzip, deflate, br"}});
  ASSERT_TRUE(browser);
  EXPECT_EQ(browser->get_header_value("Content-Encoding"), "gzip");
  const auto br = c.Get("/api/presets", {{"Accept-Encoding", "br;q=1.0"}});
  ASSERT_TRUE(br);
  EXPECT_FALSE(br->has_header("Content-Encoding"));
  EXPECT_EQ(json::parse(br->body), get(g, "/api/presets").body);
}

TEST(HttpApi, ASecondServerOnAPortInUseDoesNotStart) {
  ServerGuard g;
  gran::ServerOptions o = test_options();
  o.port = g.port();
  gran::HttpServer second(o);
  // Two listeners on one port would split the connections between them.
  EXPECT_THROW(second.bind(), std::runtime_error);
  EXPECT_EQ(get(g, "/api/health").status, 200);
}

TEST(HttpApi, EveryRouteRejectsUnknownQueryParameters) {
  ServerGuard g;
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 2}}).status, 200);
  wait_until_stopped(g, "s1");
  expect_error(post(g, "/api/sessions?x=1", json{{"preset", "snapshot"}}), 400, "x");
  expect_error(post(g, "/api/sessions/s1/run?foo=1", json{{"cycles", 1}}), 400, "foo");
  expect_error(post(g, "/api/sessions/s1/pause?foo=1", json::object()), 400, "foo");
  expect_error(post(g, "/api/sessions/s1/reset?foo=1", json::object()), 400, "foo");
  expect_error(patch(g, "/api/sessions/s1/config?x=1", json{{"drive", {{"frequency", 50}}}}),
               400, "x");
  expect_error(get(g, "/api/openapi.json?x=1"), 400, "x");
  expect_error(post(g, "/api/phase-diagrams?x=1", json{{"preset", "phase1"}}), 400, "x");
  // A percent-encoded key is named decoded; "_" stays a cache-buster.
  expect_error(get(g, "/api/sessions?a%20b=1"), 400, "a b");
  EXPECT_EQ(get(g, "/api/sessions?_=17").status, 200);
  // None of the rejected calls changed the session: two cycles, two samples.
  const json st = get(g, "/api/sessions/s1").body;
  EXPECT_EQ(st["samples"], 2);
  EXPECT_EQ(st["state"], "finished");
}

// A body must say it is JSON: curl -d without -H 'Content-Type:
// application/json' labels it a form, which is what a cross-site HTML form
// sends; refused with 415 naming the header (access_policy.h). A JSON type
// with parameters passes.
TEST(HttpApi, ABodyMustBeLabelledJson) {
  ServerGuard g;
  for (const char* type :
       {"application/x-www-form-urlencoded", "text/plain", "multipart/form-data"}) {
    const Reply s = to_reply(g.client().Post("/api/sessions", R"({"preset": "snapshot"})", type));
    expect_error(s, 415, "Content-Type");
  }
  const Reply r =
      to_reply(g.client().Post("/api/sessions/s1/run", R"({"cycles": 1})", "text/plain"));
  expect_error(r, 415, "Content-Type");
  const Reply ok = to_reply(g.client().Post("/api/sessions", R"({"preset": "snapshot"})",
                                            "Application/JSON; charset=utf-8"));
  EXPECT_EQ(ok.status, 201) << ok.text;
  EXPECT_EQ(get(g, "/api/sessions").body["sessions"].size(), 2u) << "only the JSON one was created";
}

// A PATCH that sets a live key to the value it has changes nothing: no live
// change, no checkpoint (a client re-sending its sliders grew the log and
// every status answer without end); a real change is recorded once.
TEST(HttpApi, APatchToTheSameValueIsNoChange) {
  ServerGuard g;
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 2}}).status, 200);
  wait_until_stopped(g, "s1");
  const double nu = get(g, "/api/sessions/s1").body["config"]["drive"]["frequency"];
  const std::size_t checkpoints = get(g, "/api/sessions/s1").body["checkpoints"]["count"];
  for (int k = 0; k < 5; ++k) {
    ASSERT_EQ(patch(g, "/api/sessions/s1/config", json{{"drive", {{"frequency", nu}}}}).status, 200);
  }
  json d = get(g, "/api/sessions/s1").body;
  EXPECT_EQ(d["changes_total"], 0);
  EXPECT_EQ(d["checkpoints"]["count"], checkpoints);
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ(patch(g, "/api/sessions/s1/config", json{{"drive", {{"frequency", 45}}}}).status, 200);
  }
  d = get(g, "/api/sessions/s1").body;
  EXPECT_EQ(d["changes_total"], 1);
  EXPECT_EQ(d["changes"].size(), 1u);
  EXPECT_EQ(d["config"]["drive"]["frequency"], 45.0);
}

TEST(HttpApi, CallsRacingADeleteAllAnswer) {
  // A snapshot or a PATCH queues a task on the session's worker; a DELETE at
  // the same moment used to let the worker quit with the task still queued,
  // and the call then waited for ever (and so did granserve's shutdown).
  // Every call must answer, 200 or 404; the client's 10 s timeout stands
  // for "never" (a call takes milliseconds).
  ServerGuard g;
  int answered = 0, no_answer = 0;
  for (int round = 0; round < 40; ++round) {
    const std::string id = create(g, json{{"preset", "snapshot"}});
    std::atomic<bool> gone{false};
    std::vector<std::thread> callers;
    std::mutex m;
    for (int k = 0; k < 4; ++k) {
      callers.emplace_back([&, k] {
        httplib::Client c("127.0.0.1", g.port());
        c.set_read_timeout(10, 0);
        while (true) {
          const auto res =
              k % 2 == 0 ? c.Get(("/api/sessions/" + id + "/snapshot.png?width=8&height=8").c_str())
                         : c.Patch(("/api/sessions/" + id + "/config").c_str(),
                                   R"({"seed": 3})", "application/json");
          std::lock_guard lock(m);
          if (!res) {
            ++no_answer;
            return;
          }
          ++answered;
          if (res->status == 404 || gone) return;
        }
      });
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(round % 5));
    EXPECT_EQ(del(g, "/api/sessions/" + id).status, 204);
    gone = true;
    for (auto& t : callers) t.join();
  }
  EXPECT_EQ(no_answer, 0);
  EXPECT_GT(answered, 0);
}

TEST(HttpApi, UnknownSessionsAndRoutesGive404) {
  ServerGuard g;
  for (const char* path : {"/api/sessions/s99", "/api/sessions/s99/occupation",
                           "/api/sessions/s99/stream", "/api/sessions/s99/observables",
                           "/api/sessions/s99/snapshot.png", "/api/sessions/s99/state",
                           "/api/sessions/s99/config", "/api/sessions/zz"}) {
    expect_error(get(g, path), 404);
  }
  expect_error(post(g, "/api/sessions/s99/run", json{{"cycles", 1}}), 404, "id");
  expect_error(post(g, "/api/sessions/s99/pause", json::object()), 404);
  expect_error(post(g, "/api/sessions/s99/reset", json::object()), 404);
  expect_error(patch(g, "/api/sessions/s99/config", json::object()), 404);
  expect_error(del(g, "/api/sessions/s99"), 404);
  expect_error(get(g, "/api/no-such-thing"), 404);
  expect_error(get(g, "/api/sessions/s1/no-such-thing"), 404);
}

TEST(HttpApi, WrongMethodOnAKnownRouteGives405WithAllow) {
  ServerGuard g;
  Reply r = to_reply(g.client().Put("/api/sessions", "{}", "application/json"));
  expect_error(r, 405);
  EXPECT_NE(r.headers.find("Allow")->second.find("POST"), std::string::npos);
  expect_error(del(g, "/api/health"), 405);
  expect_error(post(g, "/api/sessions/s1", json::object()), 405);
  expect_error(get(g, "/api/sessions/s1/run"), 405);
  expect_error(to_reply(g.client().Post("/api/sessions/s1/stream")), 405);
  r = to_reply(g.client().Options("/api/sessions/s1"));
  EXPECT_EQ(r.status, 204);
  EXPECT_NE(r.headers.find("Allow")->second.find("DELETE"), std::string::npos);
}

TEST(HttpApi, PostWithoutContentLengthIsRouted) {
  // `curl -X POST URL` sends no Content-Length; httplib alone would say 400.
  ServerGuard g;
  httplib::Client c = g.client();
  Reply r = to_reply(c.Post("/api/sessions/s1/pause"));
  expect_error(r, 409);  // routed: the session is idle
  r = to_reply(c.Post("/api/sessions/s1/run"));
  EXPECT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(to_reply(c.Post("/api/sessions/s1/pause")).status, 200);
}

TEST(HttpApi, RunsTheRequestedCyclesThenFinishes) {
  ServerGuard g;
  Reply r = post(g, "/api/sessions/s1/run", json{{"cycles", 5}});
  ASSERT_EQ(r.status, 200) << r.text;
  // Five cycles take a millisecond: the run may be over already.
  EXPECT_TRUE(r.body["state"] == "running" || r.body["state"] == "finished") << r.text;
  const json s = wait_until_stopped(g, "s1");
  EXPECT_EQ(s["state"], "finished");
  // One sample per driving period: cycles 1..5.
  EXPECT_EQ(s["samples"], 5);
  // A run stops a hair (1e-9 relative) past its target so that the sample
  // due there is always taken.
  EXPECT_NEAR(s["cycle"].get<double>(), 5.0, 1e-8);
  EXPECT_GT(s["events"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(s["progress"]["fraction"], 1.0);
  EXPECT_EQ(s["progress"]["requested_cycles"], 5.0);
  // Runs continue from where they stopped.
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 2}}).status, 200);
  EXPECT_NEAR(wait_until_stopped(g, "s1")["cycle"].get<double>(), 7.0, 1e-8);
}

TEST(HttpApi, RunBodyIsValidated) {
  ServerGuard g;
  expect_error(post(g, "/api/sessions/s1/run", json{{"cycles", -3}}), 400, "cycles");
  expect_error(post(g, "/api/sessions/s1/run", json{{"cycles", "ten"}}), 400, "cycles");
  expect_error(post(g, "/api/sessions/s1/run", json{{"cycle", 3}}), 400, "cycle");
  expect_error(post(g, "/api/sessions/s1/pause", json{{"now", true}}), 400, "now");
}

TEST(HttpApi, RunUntilPausedThenResume) {
  ServerGuard g;
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json::object()).status, 200);
  expect_error(post(g, "/api/sessions/s1/run", json{{"cycles", 1}}), 409);
  wait_for(g, "s1", [](const json& s) { return s["samples"].get<int>() >= 3; });
  Reply r = post(g, "/api/sessions/s1/pause", json::object());
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.body["state"], "paused");
  expect_error(post(g, "/api/sessions/s1/pause", json::object()), 409);
  // The answer comes once the worker's chunk is stored: it is where the
  // session stopped, and nothing moves afterwards.
  const json paused = r.body;
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const json later = get(g, "/api/sessions/s1").body;
  EXPECT_EQ(later["cycle"], paused["cycle"]);
  EXPECT_EQ(later["samples"], paused["samples"]);
  EXPECT_EQ(later["events"], paused["events"]);
  EXPECT_EQ(get(g, "/api/sessions/s1/occupation").body["samples"].size(),
            paused["samples"].get<std::size_t>());
  // A paused run of N cycles resumes towards its target.
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 1000000}}).status, 200);
  ASSERT_EQ(post(g, "/api/sessions/s1/pause", json::object()).status, 200);
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json::object()).status, 200);
  r = get(g, "/api/sessions/s1");
  EXPECT_EQ(r.body["progress"]["requested_cycles"], 1000000.0);
  ASSERT_EQ(post(g, "/api/sessions/s1/pause", json::object()).status, 200);
}

TEST(HttpApi, LiveDriveChangeIsRecordedInTheSeries) {
  ServerGuard g;
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json::object()).status, 200);
  wait_for(g, "s1", [](const json& s) { return s["samples"].get<int>() >= 5; });
  Reply r = patch(g, "/api/sessions/s1/config",
                  json{{"drive", {{"frequency", 40.0}}}, {"restitution", {{"r", 0.9}}}});
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(r.body["state"], "running");
  ASSERT_EQ(r.body["changes"].size(), 1u);
  const json change = r.body["changes"][0];
  EXPECT_EQ(change["set"]["drive"]["frequency"], 40.0);
  EXPECT_EQ(r.body["config"]["drive"]["frequency"], 40.0);
  EXPECT_EQ(r.body["config"]["restitution"]["r"], 0.9);
  const int seq = change["seq"];
  wait_for(g, "s1", [&](const json& s) { return s["samples"].get<int>() >= seq + 5; });
  ASSERT_EQ(post(g, "/api/sessions/s1/pause", json::object()).status, 200);
  const json occ = get(g, "/api/sessions/s1/occupation").body;
  ASSERT_EQ(occ["changes"].size(), 1u);
  const json& samples = occ["samples"];
  ASSERT_GE(samples.size(), static_cast<std::size_t>(seq + 5));
  for (int i = 0; i < seq; ++i) {
    EXPECT_EQ(samples[i]["drive"]["frequency"], 47.0);
    EXPECT_EQ(samples[i]["r"], 0.85);
  }
  // r applies at once; the frequency when the base next passes its mean
  // height, within half a period: one sample later at the latest.
  EXPECT_EQ(samples[seq]["r"], 0.9);
  EXPECT_EQ(samples[seq + 1]["drive"]["frequency"], 40.0);
  EXPECT_EQ(samples.back()["drive"]["frequency"], 40.0);
}

TEST(HttpApi, PatchConfigBeforeTheFirstRunRebuildsAfterwardsOnlyLiveKeys) {
  ServerGuard g;
  Reply r = patch(g, "/api/sessions/s1/config", json{{"compartments", 1}, {"seed", 3}});
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(r.body["config"]["compartments"], 1);
  EXPECT_TRUE(r.body["changes"].empty());
  expect_error(patch(g, "/api/sessions/s1/config", json{{"compartments", 0}}), 400,
               "compartments");
  expect_error(patch(g, "/api/sessions/s1/config", json{{"model", "meanfield"}}), 400, "model");
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 2}}).status, 200);
  wait_until_stopped(g, "s1");
  const json occ = get(g, "/api/sessions/s1/occupation").body;
  EXPECT_EQ(occ["samples"][0]["compartments"].size(), 1u);
  r = patch(g, "/api/sessions/s1/config", json{{"gravity", 500.0}});
  expect_error(r, 409, "gravity");
  expect_error(patch(g, "/api/sessions/s1/config", json{{"drive", {{"frequency", -1.0}}}}), 400,
               "drive.frequency");
  EXPECT_EQ(get(g, "/api/sessions/s1/config").body["config"]["drive"]["frequency"], 47.0);
  // What is wrong with the patch itself stays a 400 after the first run; an
  // empty patch changes nothing.
  expect_error(patch(g, "/api/sessions/s1/config", json{{"nokey", 1}}), 400, "nokey");
  expect_error(patch(g, "/api/sessions/s1/config", json{{"gravity", "x"}}), 400, "gravity");
  expect_error(patch(g, "/api/sessions/s1/config", json{{"drive", {{"phase", 1}}}}), 400,
               "drive.phase");
  r = patch(g, "/api/sessions/s1/config", json::object());
  EXPECT_EQ(r.status, 200) << r.text;
  EXPECT_TRUE(r.body["changes"].empty());
  // A live key set to null goes back to its default, as in a merge patch
  // before the first run.
  ASSERT_EQ(patch(g, "/api/sessions/s1/config", json{{"drive", {{"frequency", 50.0}}}}).status,
            200);
  r = patch(g, "/api/sessions/s1/config", json{{"drive", {{"frequency", nullptr}}}});
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(r.body["config"]["drive"]["frequency"], gran::SimConfig{}.drive.frequency);
  EXPECT_EQ(r.body["changes"].size(), 2u);
  // After a reset any key may change again.
  ASSERT_EQ(post(g, "/api/sessions/s1/reset", json::object()).status, 200);
  EXPECT_EQ(patch(g, "/api/sessions/s1/config", json{{"gravity", 500.0}}).status, 200);
}

TEST(HttpApi, ResetGoesBackToTimeZeroAndClearsTheSeries) {
  ServerGuard g;
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 3}}).status, 200);
  wait_until_stopped(g, "s1");
  const json first = get(g, "/api/sessions/s1/occupation").body["samples"];
  Reply r = post(g, "/api/sessions/s1/reset", json::object());
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(r.body["state"], "idle");
  EXPECT_EQ(r.body["samples"], 0);
  EXPECT_EQ(r.body["cycle"], 0.0);
  EXPECT_EQ(r.body["events"], 0);
  // Same config and seed: the same run again.
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 3}}).status, 200);
  wait_until_stopped(g, "s1");
  EXPECT_EQ(get(g, "/api/sessions/s1/occupation").body["samples"], first);
  // Reset while running stops the run.
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json::object()).status, 200);
  EXPECT_EQ(post(g, "/api/sessions/s1/reset", json::object()).body["state"], "idle");
}

TEST(HttpApi, OccupationPagesWithSinceAndNext) {
  ServerGuard g;
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 6}}).status, 200);
  wait_until_stopped(g, "s1");
  Reply r = get(g, "/api/sessions/s1/occupation?since=2&limit=3");
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(r.body["next"], 5);
  EXPECT_EQ(r.body["total"], 6);
  ASSERT_EQ(r.body["samples"].size(), 3u);
  const json& s = r.body["samples"][0];
  EXPECT_EQ(s["seq"], 2);
  EXPECT_NEAR(s["cycle"].get<double>(), 3.0, 1e-8);
  ASSERT_EQ(s["compartments"].size(), 2u);
  int total = 0;
  for (const json& c : s["compartments"]) {
    ASSERT_EQ(c["counts"].size(), 2u);
    for (const json& n : c["counts"]) total += n.get<int>();
  }
  EXPECT_EQ(total, 90);  // every disk is in one compartment
  r = get(g, "/api/sessions/s1/occupation?since=6");
  EXPECT_TRUE(r.body["samples"].empty());
  EXPECT_EQ(r.body["next"], 6);
  r = get(g, "/api/sessions/s1/occupation?since=4&format=csv");
  ASSERT_EQ(r.status, 200);
  EXPECT_NE(r.headers.find("Content-Type")->second.find("text/csv"), std::string::npos);
  EXPECT_EQ(r.text.rfind("seq,t,cycle,events,amplitude,frequency,r,left_light,left_heavy,"
                         "right_light,right_heavy,left_light_kinetic",
                         0),
            0u)
      << r.text;
  EXPECT_EQ(std::count(r.text.begin(), r.text.end(), '\n'), 3);  // header + 2 rows
  EXPECT_EQ(r.text.substr(r.text.find('\n') + 1, 2), "4,");
  EXPECT_EQ(r.text.back(), '\n');
  // A page of CSV says so in its body (its last line, a comment).
  r = get(g, "/api/sessions/s1/occupation?since=4&limit=1&format=csv");
  EXPECT_NE(r.text.find("\n# page: samples 4 to 5 (exclusive) of 6; the next page is since=5\n"),
            std::string::npos)
      << r.text;
  expect_error(get(g, "/api/sessions/s1/occupation?format=xml"), 400, "format");
  expect_error(get(g, "/api/sessions/s1/occupation?since=-1"), 400, "since");
  expect_error(get(g, "/api/sessions/s1/occupation?limit=0"), 400, "limit");
  expect_error(get(g, "/api/sessions/s1/occupation?sinc=3"), 400, "sinc");
}

// The page's downloads stopped at 100,000 samples without a word (the CSV
// defaulted to limit=100000). Without `limit` the CSV and NDJSON forms are
// the whole series, streamed in blocks, spilled blocks included: 3e5
// samples of a mean-field run (its first ~40,000 spilled to disk), fetched
// with the page's link (web/js/api.js urls.csv), every row there once, in
// order, with the one column schema.
TEST(HttpApi, DownloadsWithoutALimitCarryEverySample) {
  ServerGuard g;
  const std::string id =
      create(g, {{"preset", "mft_solut-C"}, {"sample_every", 0.001}});
  ASSERT_EQ(post(g, "/api/sessions/" + id + "/run", json{{"cycles", 300}, {"wait", true},
                                                         {"timeout", 600}})
                .status,
            200);
  const json st = get(g, "/api/sessions/" + id).body;
  const std::uint64_t total = st["samples"].get<std::uint64_t>();
  ASSERT_GE(total, 300000u);
  httplib::Client c = g.client();
  std::uint64_t rows = 0, expect_seq = 0;
  bool in_order = true;
  std::string header, rest;
  const auto res = c.Get(("/api/sessions/" + id + "/occupation?format=csv").c_str(),
                         [&](const char* data, std::size_t n) {
                           rest.append(data, n);
                           std::size_t start = 0, end;
                           while ((end = rest.find('\n', start)) != std::string::npos) {
                             const std::string line = rest.substr(start, end - start);
                             start = end + 1;
                             if (header.empty()) {
                               header = line;
                               continue;
                             }
                             in_order = in_order && std::stoull(line) == expect_seq;
                             ++expect_seq;
                             ++rows;
                           }
                           rest.erase(0, start);
                           return true;
                         });
  ASSERT_TRUE(res) << httplib::to_string(res.error());
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(rows, total);
  EXPECT_TRUE(in_order);
  EXPECT_TRUE(rest.empty()) << "the last line ends with a newline";
  EXPECT_EQ(header.rfind("seq,t,R_MF,r,left_light,left_heavy,right_light,right_heavy", 0), 0u)
      << header;
  // NDJSON: the same columns as keys, one object a line; from `since` on.
  const Reply nd = get(g, "/api/sessions/" + id + "/occupation?format=ndjson&since=" +
                              std::to_string(total - 3));
  ASSERT_EQ(nd.status, 200);
  EXPECT_NE(nd.headers.find("Content-Type")->second.find("application/x-ndjson"),
            std::string::npos);
  std::istringstream lines(nd.text);
  std::string line;
  std::vector<json> objects;
  while (std::getline(lines, line)) objects.push_back(json::parse(line));
  ASSERT_EQ(objects.size(), 3u);
  EXPECT_EQ(objects[0]["seq"], total - 3);
  for (const char* key : {"t", "R_MF", "r", "left_light", "right_heavy", "left_light_T"}) {
    EXPECT_TRUE(objects[0].contains(key)) << key << " in " << objects[0].dump();
  }
}

// Cycles and counts are integers in every format (the CSV had 1e+05).
TEST(HttpApi, CyclesAndCountsAreIntegersInEveryFormat) {
  ServerGuard g;
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 3}, {"wait", true}}).status, 200);
  const Reply nd = get(g, "/api/sessions/s1/occupation?format=ndjson");
  const json first = json::parse(nd.text.substr(0, nd.text.find('\n')));
  EXPECT_TRUE(first["cycle"].is_number_integer()) << first.dump();
  EXPECT_TRUE(first["left_heavy"].is_number_integer()) << first.dump();
  EXPECT_TRUE(first["events"].is_number_integer()) << first.dump();
  const json page = get(g, "/api/sessions/s1/occupation").body;
  EXPECT_TRUE(page["samples"][0]["cycle"].is_number_integer()) << page["samples"][0].dump();
  EXPECT_EQ(page["complete"], true);
  EXPECT_EQ(page["columns"][6], "left_light");
  std::string out;
  gran::append_plain(out, 100000.0);
  out += ' ';
  gran::append_plain(out, 0.25);
  EXPECT_EQ(out, "100000 0.25");
}

// A run that waits: the answer comes when the run ends (no polling loop),
// or with the progress when its timeout runs out (202), and POST .../wait
// waits on.
TEST(HttpApi, ARunThatWaitsAnswersWhenItEnds) {
  ServerGuard g;
  Reply r = post(g, "/api/sessions/s1/run", json{{"cycles", 50}, {"wait", true}});
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(r.body["state"], "finished");
  EXPECT_EQ(r.body["samples"], 50);
  // A run longer than its timeout answers 202, still running.
  r = post(g, "/api/sessions/s1/run", json{{"wait", true}, {"timeout", 0.3}});
  ASSERT_EQ(r.status, 202) << r.text;
  EXPECT_EQ(r.body["state"], "running");
  r = post(g, "/api/sessions/s1/wait", json{{"timeout", 0.2}});
  EXPECT_EQ(r.status, 202) << r.text;
  ASSERT_EQ(post(g, "/api/sessions/s1/pause", json::object()).status, 200);
  r = post(g, "/api/sessions/s1/wait", json::object());
  EXPECT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(r.body["state"], "paused");
  expect_error(post(g, "/api/sessions/s1/run", json{{"wait", "yes"}}), 400, "wait");
  expect_error(post(g, "/api/sessions/s1/run", json{{"wait", true}, {"timeout", 0}}), 400,
               "timeout");
  expect_error(post(g, "/api/sessions/s1/run", json{{"wait", true}, {"timeout", 1e9}}), 400,
               "timeout");
  expect_error(post(g, "/api/sessions/s1/run", json{{"timeout", 5}}), 400, "timeout");
  expect_error(post(g, "/api/sessions/s1/wait", json{{"timeuot", 5}}), 400, "timeuot");
}

// Watch mode: the default run is over in 0.6 s of wall time, faster than
// any picture. With a pace (simulated seconds per wall second) the run keeps
// to the wall clock, live: slow motion, then as fast as possible again.
TEST(HttpApi, APacedRunKeepsToTheWallClock) {
  ServerGuard g;
  const std::string id = create(g, {{"preset", "panels4-C"}});
  // 20 cycles at 47 Hz are 0.43 s of simulated time: at pace 1, at least
  // that long on the wall (a lower bound the pacing sleeps for; no upper one).
  const auto t0 = std::chrono::steady_clock::now();
  Reply r = post(g, "/api/sessions/" + id + "/run",
                 json{{"cycles", 20}, {"pace", 1}, {"wait", true}});
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(r.body["pace"], 1.0);
  EXPECT_GE(wall, 20.0 / 47.0 - 1.0 / 30.0) << "one chunk of 1/30 s may run before the pace holds";
  // Slow motion, live: at 0.05 the run covers about 0.05 x 47 = 2.35 cycles
  // per wall second; then null lets it run as fast as it can.
  ASSERT_EQ(post(g, "/api/sessions/" + id + "/run", json{{"pace", 0.05}}).status, 200);
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  const double slow = get(g, "/api/sessions/" + id).body["cycle"].get<double>() - 20.0;
  EXPECT_LT(slow, 0.05 * 47.0 * 0.6 * 4.0 + 1.0) << "cycles run in 0.6 s at pace 0.05";
  r = post(g, "/api/sessions/" + id + "/pace", json{{"pace", nullptr}});
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_TRUE(r.body["pace"].is_null());
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  const double fast = get(g, "/api/sessions/" + id).body["cycle"].get<double>() - 20.0;
  EXPECT_GT(fast, slow + 50.0) << "as fast as possible: thousands of cycles a second here";
  ASSERT_EQ(post(g, "/api/sessions/" + id + "/pause", json::object()).status, 200);
  expect_error(post(g, "/api/sessions/" + id + "/pace", json{{"pace", 0}}), 400, "pace");
  expect_error(post(g, "/api/sessions/" + id + "/pace", json{{"pace", "slow"}}), 400, "pace");
  expect_error(post(g, "/api/sessions/" + id + "/pace", json::object()), 400, "pace");
  const std::string mf = create(g, {{"preset", "mft_solut-C"}});
  expect_error(post(g, "/api/sessions/" + mf + "/pace", json{{"pace", 1}}), 400, "pace");
}

// Cycles at sample points are integers by construction (the page issue:
// "cycle": 3000.0000029999997, done_cycles 2.99e-06): every sample's cycle
// is an exact multiple of sample_every, and the status reports the cycle
// the run ended at, not a hair past it.
TEST(HttpApi, CyclesAtSamplesAreExactMultiples) {
  ServerGuard g;
  const std::string id = create(g, {{"preset", "panels4-C"}, {"sample_every", 0.5}});
  ASSERT_EQ(post(g, "/api/sessions/" + id + "/run", json{{"cycles", 3000}}).status, 200);
  const json st = wait_until_stopped(g, id);
  EXPECT_EQ(st["cycle"].get<double>(), 3000.0);
  EXPECT_EQ(st["progress"]["done_cycles"].get<double>(), 3000.0);
  const json page = get(g, "/api/sessions/" + id + "/occupation?since=5990").body;
  ASSERT_EQ(page["samples"].size(), 10u);
  for (const json& sm : page["samples"]) {
    EXPECT_EQ(sm["cycle"].get<double>(), 0.5 * (sm["seq"].get<double>() + 1.0)) << sm.dump();
  }
}

TEST(HttpApi, ObservablesOfARun) {
  ServerGuard g;
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 3}}).status, 200);
  wait_until_stopped(g, "s1");
  const Reply r = get(g, "/api/sessions/s1/observables");
  ASSERT_EQ(r.status, 200) << r.text;
  for (const char* key : {"energy", "collisions", "profiles", "vx", "vz", "temperature",
                          "center_of_mass_x", "base_collisions", "events_by_kind"}) {
    EXPECT_TRUE(r.body.contains(key)) << key;
  }
  EXPECT_GT(r.body["duration"].get<double>(), 0.0);
  EXPECT_GT(r.body["base_collisions"].get<std::uint64_t>(), 0u);
}

/// Width and height from a PNG's IHDR chunk.
std::pair<int, int> png_size(const std::string& png) {
  auto be32 = [&](std::size_t at) {
    return (static_cast<unsigned char>(png[at]) << 24) |
           (static_cast<unsigned char>(png[at + 1]) << 16) |
           (static_cast<unsigned char>(png[at + 2]) << 8) | static_cast<unsigned char>(png[at + 3]);
  };
  return {static_cast<int>(be32(16)), static_cast<int>(be32(20))};
}

TEST(HttpApi, SnapshotIsAPngOfTheRequestedSize) {
  ServerGuard g;
  Reply r = get(g, "/api/sessions/s1/snapshot.png?width=320&height=240");
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(r.headers.find("Content-Type")->second, "image/png");
  ASSERT_GT(r.text.size(), 24u);
  EXPECT_EQ(r.text.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(png_size(r.text), std::make_pair(320, 240));
  r = get(g, "/api/sessions/s1/snapshot.png");
  EXPECT_EQ(png_size(r.text), std::make_pair(800, 600));
  // Caps: 4096 is allowed, beyond is a 400 naming the parameter.
  expect_error(get(g, "/api/sessions/s1/snapshot.png?width=4097"), 400, "width");
  expect_error(get(g, "/api/sessions/s1/snapshot.png?height=0"), 400, "height");
  expect_error(get(g, "/api/sessions/s1/snapshot.png?width=abc"), 400, "width");
  // "_" is a cache-buster and always allowed.
  EXPECT_EQ(get(g, "/api/sessions/s1/snapshot.png?width=16&height=16&_=123").status, 200);
  // A caption is 0 or 1 and needs room for its band.
  r = get(g, "/api/sessions/s1/snapshot.png?width=320&height=240&caption=1");
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(png_size(r.text), std::make_pair(320, 240));
  EXPECT_NE(r.text, get(g, "/api/sessions/s1/snapshot.png?width=320&height=240&caption=0").text);
  expect_error(get(g, "/api/sessions/s1/snapshot.png?caption=yes"), 400, "caption");
  expect_error(get(g, "/api/sessions/s1/snapshot.png?height=40&caption=1"), 400, "height");
}

TEST(HttpApi, StateRoundTripContinuesBitIdentically) {
  ServerGuard g;
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 3}}).status, 200);
  wait_until_stopped(g, "s1");
  ASSERT_EQ(patch(g, "/api/sessions/s1/config", json{{"drive", {{"amplitude", 0.25}}}}).status,
            200);
  const Reply state = get(g, "/api/sessions/s1/state");
  ASSERT_EQ(state.status, 200);
  EXPECT_EQ(state.body["format"], "granserve-session");
  EXPECT_EQ(state.body["series"]["rows"].size(), 3u * state.body["series"]["width"].get<int>());
  const Reply restored = post(g, "/api/sessions", json{{"state", state.body}});
  ASSERT_EQ(restored.status, 201) << restored.text;
  const std::string id = restored.body["id"];
  EXPECT_NE(id, "s1");
  EXPECT_EQ(restored.body["samples"], 3);
  EXPECT_EQ(restored.body["cycle"], state.body["cycle"]);
  EXPECT_EQ(restored.body["config"], state.body["config"]);
  EXPECT_EQ(restored.body["changes"].size(), 1u);
  // The CPU and wall time spent so far come along ("since t = 0").
  EXPECT_GT(state.body["run"]["cpu_seconds"].get<double>(), 0.0);
  EXPECT_EQ(restored.body["progress"]["cpu_seconds"], state.body["run"]["cpu_seconds"]);
  EXPECT_EQ(restored.body["progress"]["wall_seconds"], state.body["run"]["wall_seconds"]);
  for (const std::string& s : {std::string("s1"), id}) {
    ASSERT_EQ(post(g, "/api/sessions/" + s + "/run", json{{"cycles", 3}}).status, 200);
    wait_until_stopped(g, s);
  }
  const json a = get(g, "/api/sessions/s1/occupation").body["samples"];
  const json b = get(g, "/api/sessions/" + id + "/occupation").body["samples"];
  ASSERT_EQ(a.size(), 6u);
  EXPECT_EQ(a, b);
  // Without samples the document is smaller and restores with none.
  const Reply lean = get(g, "/api/sessions/s1/state?samples=false");
  EXPECT_FALSE(lean.body.contains("series"));
  EXPECT_EQ(post(g, "/api/sessions", json{{"state", lean.body}}).body["samples"], 0);
}

TEST(HttpApi, BadStateDocumentsAreRejected) {
  ServerGuard g;
  json doc = get(g, "/api/sessions/s1/state").body;
  expect_error(post(g, "/api/sessions", json{{"state", doc}, {"preset", "snapshot"}}), 400,
               "preset");
  json bad = doc;
  bad["format"] = "something-else";
  expect_error(post(g, "/api/sessions", json{{"state", bad}}), 400, "state.format");
  bad = doc;
  bad["engine"] = "!!!!";
  expect_error(post(g, "/api/sessions", json{{"state", bad}}), 400, "state.engine");
  bad = doc;
  bad["engine"] = "AAAA";  // valid base64, not an engine state
  expect_error(post(g, "/api/sessions", json{{"state", bad}}), 400, "state.engine");
  bad = doc;
  bad["series"] = {{"width", 3}, {"rows", json::array()}};
  expect_error(post(g, "/api/sessions", json{{"state", bad}}), 400, "state.series.width");
  expect_error(post(g, "/api/sessions", json{{"state", 12}}), 400);
}

TEST(HttpApi, DeleteRemovesTheSession) {
  ServerGuard g;
  const std::string id = create(g, json{{"preset", "snapshot"}});
  ASSERT_EQ(post(g, "/api/sessions/" + id + "/run", json::object()).status, 200);
  const Reply r = del(g, "/api/sessions/" + id);
  EXPECT_EQ(r.status, 204);
  EXPECT_TRUE(r.text.empty());
  expect_error(get(g, "/api/sessions/" + id), 404);
  EXPECT_EQ(get(g, "/api/sessions").body["sessions"].size(), 1u);
}

TEST(HttpApi, AMillionDisksAreBuiltOnTheSessionsWorkerNotTheRequestsThread) {
  // About 1.4 s to build here (more under a sanitizer): longer than the
  // 0.5 s create() waits, so the answer is a 202 with the session still
  // building, and meanwhile the server answers other requests at once.
  ServerGuard g;
  const json body = {{"preset", "snapshot"},
                     {"config",
                      {{"box", {{"width", 1000}, {"height", 1000}}},
                       {"species", {{{"count", 500000}}, {{"count", 500000}}}}}}};
  const auto t0 = std::chrono::steady_clock::now();
  const Reply r = post(g, "/api/sessions", body);
  const double answered = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r.status == 201 || r.status == 202) << r.text;
  const std::string id = r.body["id"];
  if (r.status == 202) {
    EXPECT_EQ(r.body["state"], "building");
    // The create answered after its 0.5 s wait, not after the build (a
    // sanitizer build may make the wait itself slower: 5 s of slack).
    EXPECT_LT(answered, 5.0);
    const Reply busy = post(g, "/api/sessions/" + id + "/run", json{{"cycles", 1}});
    if (busy.status == 409) {  // unless the build finished meanwhile
      EXPECT_NE(busy.body["error"]["message"].get<std::string>().find("being built"),
                std::string::npos)
          << busy.text;
    }
    EXPECT_EQ(get(g, "/api/health").status, 200);
  }
  std::string state;
  for (int i = 0; i < 1200; ++i) {  // up to 2 minutes
    state = get(g, "/api/sessions/" + id).body["state"];
    if (state != "building") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(state, "idle");
  EXPECT_EQ(get(g, "/api/sessions/" + id + "/config").body["config"]["species"][0]["count"], 500000);
}

TEST(HttpApi, OpenApiDocumentNamesEveryRoute) {
  ServerGuard g;
  const Reply r = get(g, "/api/openapi.json");
  ASSERT_EQ(r.status, 200);
  ASSERT_TRUE(r.body.is_object()) << r.text.substr(0, 200);
  EXPECT_EQ(r.body["openapi"].get<std::string>().substr(0, 2), "3.");
  const json& paths = r.body["paths"];
  // Both ways, against the server's own route table: every route served is
  // documented, and every documented path and method is served. A path's
  // parameters ({id}, {name}) stand for any one segment.
  auto concrete = [](std::string path) {
    return std::regex_replace(path, std::regex(R"(\{[^}/]+\})"), "s1");
  };
  auto lower = [](std::string method) {
    for (char& c : method) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return method;
  };
  const auto served = g.server().routes();
  for (const auto& [method, pattern] : served) {
    const std::regex re(pattern);
    bool documented = false;
    for (const auto& [path, ops] : paths.items()) {
      if (ops.contains(lower(method)) && std::regex_match(concrete(path), re)) documented = true;
    }
    EXPECT_TRUE(documented) << method << " " << pattern << " is served but not in docs/openapi.json";
  }
  std::size_t operations = 0;
  for (const auto& [path, ops] : paths.items()) {
    for (const auto& [op_method, op] : ops.items()) {
      if (op_method == "parameters" || op_method == "summary" || op_method == "description") continue;
      ++operations;
      bool routed = false;
      for (const auto& [method, pattern] : served) {
        if (lower(method) == op_method && std::regex_match(concrete(path), std::regex(pattern))) routed = true;
      }
      EXPECT_TRUE(routed) << op_method << " " << path << " is documented but not served";
    }
  }
  EXPECT_EQ(operations, served.size()) << "one documented operation per route";
}

TEST(HttpApi, MalformedInputNeverCrashes) {
  ServerGuard g;
  // Deeply nested JSON, binary garbage, a wrong content type, huge numbers.
  expect_error(post(g, "/api/sessions", std::string(200000, '[')), 400);
  expect_error(post(g, "/api/sessions", std::string("\xff\xfe\x00\x01garbage", 11)), 400);
  expect_error(post(g, "/api/sessions", json{{"preset", "snapshot"}, {"seed", 1e300}}), 400,
               "seed");
  expect_error(
      post(g, "/api/sessions", json{{"preset", "snapshot"}, {"config", {{"species", 5}}}}), 400,
      "config.species");
  expect_error(post(g, "/api/sessions", json{{"preset", "../../CMakeLists"}}), 400, "preset");
  expect_error(get(g, "/api/sessions/s1/stream?since=abc"), 400, "since");
  EXPECT_EQ(get(g, "/api/health").status, 200);
}

}  // namespace

namespace {

using namespace gran_test;

TEST(HttpApiMeanField, RunsSamplesAndTakesLiveChanges) {
  ServerGuard g;
  Reply r = post(g, "/api/sessions", json{{"preset", "mft_solut-B"}, {"sample_every", 0.5}});
  ASSERT_EQ(r.status, 201) << r.text;
  const std::string id = r.body["id"];
  EXPECT_EQ(r.body["model"], "meanfield");
  EXPECT_DOUBLE_EQ(r.body["derived"]["R_MF"].get<double>(), 12.0);
  EXPECT_EQ(r.body["live_keys"], json({"R_MF", "eta", "r"}));
  ASSERT_EQ(post(g, "/api/sessions/" + id + "/run", json{{"cycles", 20}}).status, 200);
  json s = wait_until_stopped(g, id);
  EXPECT_EQ(s["state"], "finished");
  EXPECT_EQ(s["samples"], 40);  // every half time unit up to t = 20
  const json occ = get(g, "/api/sessions/" + id + "/occupation?since=39").body;
  ASSERT_EQ(occ["samples"].size(), 1u);
  const json& last = occ["samples"][0];
  EXPECT_NEAR(last["t"].get<double>(), 20.0, 1e-9);
  // The mean field conserves each species' count: N1 = 70 and N2 = 20,
  // to the solver's tolerance (rtol 1e-8).
  for (int mu = 0; mu < 2; ++mu) {
    double n = 0.0;
    for (const json& c : last["compartments"]) n += c["counts"][mu].get<double>();
    EXPECT_NEAR(n, mu == 0 ? 70.0 : 20.0, 1e-5);
  }
  r = patch(g, "/api/sessions/" + id + "/config", json{{"R_MF", 24.0}});
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_DOUBLE_EQ(r.body["derived"]["R_MF"].get<double>(), 24.0);
  expect_error(patch(g, "/api/sessions/" + id + "/config", json{{"r", 2.0}}), 400, "r");
  expect_error(patch(g, "/api/sessions/" + id + "/config", json{{"sigma", 2.0}}), 409, "sigma");
  ASSERT_EQ(post(g, "/api/sessions/" + id + "/run", json{{"cycles", 2}}).status, 200);
  wait_until_stopped(g, id);
  const json after = get(g, "/api/sessions/" + id + "/occupation?since=40").body;
  ASSERT_EQ(after["samples"].size(), 4u);
  EXPECT_EQ(after["samples"][0]["R_MF"], 24.0);
  EXPECT_EQ(after["changes"].size(), 1u);
  expect_error(get(g, "/api/sessions/" + id + "/snapshot.png"), 409);
  const json obs = get(g, "/api/sessions/" + id + "/observables").body;
  EXPECT_TRUE(obs.contains("n"));
  EXPECT_TRUE(obs.contains("T"));
  const Reply csv = get(g, "/api/sessions/" + id + "/occupation?format=csv&limit=1");
  EXPECT_EQ(csv.text.rfind("seq,t,R_MF,r,left_light,left_heavy,right_light,right_heavy,"
                           "left_light_T",
                           0),
            0u)
      << csv.text;
  expect_error(post(g, "/api/sessions", json{{"preset", "mft_solut-B"}, {"seed", 3}}), 400,
               "seed");
}

TEST(HttpApiMeanField, StateRoundTripContinuesWithinTolerance) {
  ServerGuard g;
  const std::string id = create(g, json{{"preset", "mft_solut-C"}});
  ASSERT_EQ(post(g, "/api/sessions/" + id + "/run", json{{"cycles", 10}}).status, 200);
  wait_until_stopped(g, id);
  const Reply state = get(g, "/api/sessions/" + id + "/state");
  const std::string copy = create(g, json{{"state", state.body}});
  for (const std::string& s : {id, copy}) {
    ASSERT_EQ(post(g, "/api/sessions/" + s + "/run", json{{"cycles", 10}}).status, 200);
    wait_until_stopped(g, s);
  }
  const json a = get(g, "/api/sessions/" + id + "/occupation?since=10").body["samples"];
  const json b = get(g, "/api/sessions/" + copy + "/occupation?since=10").body["samples"];
  ASSERT_EQ(a.size(), 10u);
  ASSERT_EQ(b.size(), 10u);
  // CVODE restarts from the saved state (its step history is not saved):
  // the runs agree to a few times the solver tolerance, not bit for bit.
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (int c = 0; c < 2; ++c) {
      for (int mu = 0; mu < 2; ++mu) {
        const double x = a[i]["compartments"][c]["counts"][mu];
        const double y = b[i]["compartments"][c]["counts"][mu];
        EXPECT_NEAR(x, y, 1e-5 * 70.0);
      }
    }
  }
}

}  // namespace
