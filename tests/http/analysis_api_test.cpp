// In-process tests of the analysis routes (server/http/analysis_routes.cpp,
// docs/api.md): every analysis on a short real session of the `snapshot`
// preset (90 disks, clustered), and the errors: 404 unknown session, 400 bad
// parameter naming it, 409 too few samples or data that cannot be analysed.
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "core/analysis/krouskop_talbot.h"
#include "core/analysis/occupation_series.h"
#include "server/io/analysis_json.h"
#include "server/io/analysis_table.h"
#include "tests/support/api_test_support.h"

namespace {

using namespace gran_test;

/// Every analysis of the table (server/io/analysis_table.h).
std::vector<std::string> analyses() {
  std::vector<std::string> out;
  for (const gran::AnalysisEntry& a : gran::analysis_table()) out.emplace_back(a.name);
  return out;
}

/// A session of `body` (by default the snapshot preset, sampled 4 times a
/// cycle) run for `cycles` cycles to the end.
std::string run_session(const ServerGuard& g, double cycles,
                        const json& body = {{"preset", "snapshot"}, {"sample_every", 0.25}}) {
  const std::string id = create(g, body);
  if (cycles > 0) {
    EXPECT_EQ(post(g, "/api/sessions/" + id + "/run", json{{"cycles", cycles}}).status, 200);
    EXPECT_EQ(wait_until_stopped(g, id)["state"], "finished");
  }
  return id;
}

std::string path(const std::string& id, const std::string& analysis, const std::string& q = "") {
  return "/api/sessions/" + id + "/analysis/" + analysis + (q.empty() ? "" : "?" + q);
}

TEST(AnalysisApi, EveryAnalysisAnswersOnAShortRun) {
  ServerGuard g;
  const std::string id = run_session(g, 40);  // 160 samples

  Reply r = get(g, path(id, "residence", "threshold=0.55"));
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(r.body["analysis"], "residence");
  EXPECT_EQ(r.body["samples"], 160);
  EXPECT_EQ(r.body["species"], 2);  // the heavy one by default
  EXPECT_EQ(r.body["clock"], "cycle");
  EXPECT_TRUE(r.body["times"].is_array());
  EXPECT_EQ(r.body["histogram"]["counts"].size(), 20u);
  EXPECT_EQ(r.body["fit"]["complete"].get<int>(), static_cast<int>(r.body["times"].size()));
  // The stays themselves: switches + 1 of them, in order, alternating sides,
  // and the uncensored ones last exactly the complete times.
  const json& stays = r.body["intervals"];
  ASSERT_EQ(stays.size(), r.body["switches"].get<std::size_t>() + (stays.empty() ? 0 : 1));
  std::vector<double> complete;
  for (std::size_t k = 0; k < stays.size(); ++k) {
    EXPECT_LT(stays[k]["start"].get<double>(), stays[k]["end"].get<double>());
    if (k > 0) {
      EXPECT_EQ(stays[k]["start"], stays[k - 1]["end"]);
      EXPECT_NE(stays[k]["side"], stays[k - 1]["side"]);
    }
    if (!stays[k]["censored"].get<bool>()) {
      complete.push_back(stays[k]["end"].get<double>() - stays[k]["start"].get<double>());
    }
  }
  EXPECT_EQ(json(complete), r.body["times"]);

  r = get(g, path(id, "spectrum", "threshold=0.55"));
  ASSERT_EQ(r.status, 200) << r.text;
  ASSERT_EQ(r.body["f"].size(), r.body["psd"].size());
  ASSERT_GT(r.body["f"].size(), 4u);
  // Parseval as the core states it: sum(psd) df is total_power (same sums;
  // 1e-9 relative allows a different summation order).
  double sum = 0.0;
  for (const json& p : r.body["psd"]) sum += p.get<double>();
  EXPECT_NEAR(sum * r.body["df"].get<double>(), r.body["total_power"].get<double>(),
              1e-9 * r.body["total_power"].get<double>() + 1e-300);
  // Sampled every quarter cycle on the cycle clock.
  EXPECT_NEAR(r.body["dt"].get<double>(), 0.25, 1e-9);
  // The synthetic signal and the Lorentzian exist exactly when there is a
  // mean residence time to build them from; then they have the spectrum's bins.
  const bool has_mean = r.body["mean_residence"].is_number();
  EXPECT_EQ(r.body["lorentzian"].is_null(), !has_mean);
  EXPECT_EQ(r.body["synthetic"].is_null(), !has_mean);
  if (has_mean) {
    EXPECT_EQ(r.body["lorentzian"]["psd"].size(), r.body["f"].size());
    EXPECT_EQ(r.body["synthetic"]["psd"].size(), r.body["f"].size());
  }

  r = get(g, path(id, "regime"));
  ASSERT_EQ(r.status, 200) << r.text;
  const std::set<std::string> labels = {"symmetric", "bistable", "asymmetric", "oscillating"};
  EXPECT_TRUE(labels.count(r.body["regime"].get<std::string>())) << r.text;
  EXPECT_GE(r.body["confidence"].get<double>(), 0.0);
  EXPECT_LE(r.body["confidence"].get<double>(), 1.0);
  EXPECT_EQ(r.body["model"], "edmd");

  r = get(g, path(id, "velocity"));
  ASSERT_EQ(r.status, 200) << r.text;
  ASSERT_EQ(r.body["fits"].size(), 4u);  // 2 compartments x 2 species
  const int full = r.body["full_compartment"].get<int>();
  EXPECT_TRUE(full == 1 || full == 2);
  int fitted = 0;
  for (const json& f : r.body["fits"]) {
    EXPECT_EQ(f["role"], f["compartment"] == full ? "full" : "empty");
    if (f.contains("fit")) {
      ++fitted;
      EXPECT_EQ(f["histogram"]["u"].size(), f["histogram"]["model"].size());
      EXPECT_GT(f["v_rms"].get<double>(), 0.0);
    }
  }
  // The full compartment holds grains of both species in the clustered state.
  EXPECT_GE(fitted, 2) << r.text;

  r = get(g, path(id, "profiles"));
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(r.body["full_compartment"].get<int>(), full);
  EXPECT_EQ(r.body["above"].get<double>(), 6.0);  // the preset's barrier height
  ASSERT_EQ(r.body["full"]["density"].size(), 2u);
  EXPECT_EQ(r.body["full"]["density"][0].size(), r.body["full"]["z"].size());
  EXPECT_EQ(r.body["full"]["temperature"][1].size(), r.body["full"]["z"].size());
  EXPECT_TRUE(r.body["reference"].is_null());
  EXPECT_TRUE(r.body["claims"].is_object()) << r.text;

  // 40 cycles make 2 energy windows of 20 cycles: too few, and the answer says
  // how many are needed.
  r = get(g, path(id, "energy"));
  expect_error(r, 409);
  EXPECT_NE(r.body["error"]["message"].get<std::string>().find("at least 8 windows of 20 cycles"),
            std::string::npos)
      << r.text;
}

TEST(AnalysisApi, ResidenceIsTheSameAnalysisAsTheCli) {
  ServerGuard g;
  const std::string id = run_session(g, 30);
  const Reply occ = get(g, "/api/sessions/" + id + "/occupation");
  ASSERT_EQ(occ.status, 200) << occ.text;
  gran::OccupationSeries s;
  for (const json& row : occ.body["samples"]) {
    std::vector<double> counts;
    for (const json& c : row["compartments"])
      for (const json& n : c["counts"]) counts.push_back(n.get<double>());
    s.append(row["t"].get<double>(), counts, row["cycle"].get<double>());
  }
  gran::SeriesPick pick;
  pick.species = 1;
  pick.cycles = true;
  pick.threshold = 0.6;
  const json expected = gran::residence_json(s, pick, 0.9, gran::Censoring::kDropCensored, 7);
  Reply r = get(g, path(id, "residence", "threshold=0.6&confidence=0.9&censoring=drop&bins=7"));
  ASSERT_EQ(r.status, 200) << r.text;
  r.body.erase("id");     // the route's: the session
  r.body.erase("model");  // and its model
  EXPECT_EQ(r.body, json::parse(expected.dump())) << r.text;
}

TEST(AnalysisApi, UnknownSessionIs404) {
  ServerGuard g;
  for (const std::string& a : analyses()) {
    expect_error(get(g, path("s99", a)), 404, "id");
  }
}

TEST(AnalysisApi, BadParameterIs400NamingIt) {
  ServerGuard g;
  const std::string id = run_session(g, 10);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"residence", "threshold=0.3"},  {"residence", "threshold=abc"},
      {"residence", "clock=hours"},    {"residence", "bins=0"},
      {"residence", "species=3"},      {"residence", "confidence=1"},
      {"residence", "censoring=none"}, {"spectrum", "overlap=1"},
      {"spectrum", "window=kaiser"},   {"spectrum", "segment=4"},
      {"spectrum", "seed=-1"},         {"regime", "discard=1"},
      {"regime", "segments=0"},        {"velocity", "min_count=-1"},
      {"profiles", "above=-2"},        {"profiles", "reference=s99"},
      {"profiles", "above=100"},  // above the 41.2 cm box
  };
  for (const auto& [analysis, query] : cases) {
    SCOPED_TRACE(analysis + "?" + query);
    expect_error(get(g, path(id, analysis, query)), 400, query.substr(0, query.find('=')));
  }
  // Unknown parameters are named too.
  for (const std::string& a : analyses()) {
    expect_error(get(g, path(id, a, "colour=red")), 400, "colour");
  }
  // The reference must be a single-compartment run.
  expect_error(get(g, path(id, "profiles", "reference=" + id)), 400, "reference");
}

TEST(AnalysisApi, TooFewSamplesIs409) {
  ServerGuard g;
  const std::string idle = run_session(g, 0);
  for (const std::string& a : analyses()) {
    SCOPED_TRACE(a);
    expect_error(get(g, path(idle, a)), 409);
  }
  // Two cycles: 8 samples, too few for a spectrum (16) or a regime (36).
  const std::string short_run = run_session(g, 2);
  Reply r = get(g, path(short_run, "spectrum"));
  expect_error(r, 409);
  EXPECT_NE(r.body["error"]["message"].get<std::string>().find("at least 16 samples"),
            std::string::npos)
      << r.text;
  expect_error(get(g, path(short_run, "regime")), 409);
  EXPECT_EQ(get(g, path(short_run, "residence")).status, 200);
}

}  // namespace

namespace {

using namespace gran_test;

TEST(AnalysisApi, RunningAnalysesAreListedWithTheirLimit) {
  ServerGuard g;
  // Nothing computes between requests; the limit is --analysis-seconds.
  const Reply r = get(g, "/api/analyses");
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_TRUE(r.body["running"].empty());
  EXPECT_EQ(r.body["limit_seconds"], 120.0);
  expect_error(get(g, "/api/analyses?x=1"), 400, "x");
}

TEST(AnalysisApi, OpenApiDocumentNamesEveryAnalysis) {
  ServerGuard g;
  const Reply r = get(g, "/api/openapi.json");
  ASSERT_EQ(r.status, 200);
  EXPECT_TRUE(r.body["paths"].contains("/api/analyses"));
  for (const std::string& a : analyses()) {
    const std::string p = std::string("/api/sessions/{id}/analysis/") + a;
    ASSERT_TRUE(r.body["paths"].contains(p)) << p;
    ASSERT_TRUE(r.body["paths"][p].contains("get")) << p;
    // The document's query parameters are the table's, in its order.
    std::vector<std::string> documented;
    for (const json& q : r.body["paths"][p]["get"].value("parameters", json::array()))
      if (q.value("in", "") == "query") documented.push_back(q.value("name", ""));
    EXPECT_EQ(documented, gran::find_analysis(a)->param_names()) << p;
  }
}

TEST(AnalysisApi, TheListNamesEveryKindWithItsParameters) {
  ServerGuard g;
  const Reply r = get(g, "/api/analyses");
  ASSERT_EQ(r.status, 200) << r.text;
  ASSERT_EQ(r.body["kinds"].size(), gran::analysis_table().size()) << r.text;
  for (std::size_t k = 0; k < gran::analysis_table().size(); ++k) {
    const gran::AnalysisEntry& a = gran::analysis_table()[k];
    const json& kind = r.body["kinds"][k];
    EXPECT_EQ(kind["name"], a.name);
    std::vector<std::string> names;
    for (const json& p : kind["params"]) {
      names.push_back(p["name"].get<std::string>());
      EXPECT_FALSE(p["help"].get<std::string>().empty()) << a.name;
    }
    EXPECT_EQ(names, a.param_names()) << a.name;
  }
}

}  // namespace

namespace {

using namespace gran_test;

TEST(AnalysisApi, ProfilesBesideASingleCompartmentReference) {
  ServerGuard g;
  const std::string id = create(g, json{{"preset", "snapshot"}, {"sample_every", 0.25}});
  const std::string ref = create(
      g,
      json{{"preset", "snapshot"}, {"config", {{"compartments", 1}, {"box", {{"width", 8.5}}}}}});
  for (const std::string& s : {id, ref}) {
    ASSERT_EQ(post(g, "/api/sessions/" + s + "/run", json{{"cycles", 10}}).status, 200);
    ASSERT_EQ(wait_until_stopped(g, s)["state"], "finished");
  }
  const Reply r = get(g, "/api/sessions/" + id + "/analysis/profiles?reference=" + ref);
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(r.body["reference"]["id"], ref);
  EXPECT_EQ(r.body["reference"]["profiles"]["z"], r.body["full"]["z"]);
  // With a reference the ratios are filled, one per species.
  EXPECT_EQ(r.body["claims"]["density_ratio_above"].size(), 2u) << r.text;
  // The single-compartment run has no left/right: no residence times.
  expect_error(get(g, "/api/sessions/" + ref + "/analysis/residence"), 409);
}

/// n11, n12, n22 of a [compartment][a][b] collision tally summed over compartments.
std::vector<double> pair_totals(const json& collisions) {
  std::vector<double> t(3, 0.0);
  for (const json& c : collisions) {
    t[0] += c[0][0].get<double>();
    t[1] += c[0][1].get<double>();
    t[2] += c[1][1].get<double>();
  }
  return t;
}

TEST(AnalysisApi, EnergyBinsTheWindowsOfAnEdmdSession) {
  ServerGuard g;
  const std::string id = run_session(g, 200);  // 10 windows of 20 cycles
  const Reply r = get(g, path(id, "energy"));
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(r.body["analysis"], "energy");
  EXPECT_EQ(r.body["window_cycles"], 20.0);  // 80 samples of a quarter cycle
  const json& w = r.body["windows"];
  EXPECT_EQ(w["closed"], 10);
  EXPECT_EQ(w["full"].get<int>() + w["split"].get<int>(), 10);
  EXPECT_EQ(w["dropped"], 0);
  EXPECT_EQ(w["since_cycle"], 0.0);
  // The last window ends where the run did (a hair past cycle 200).
  EXPECT_NEAR(w["until_cycle"].get<double>(), 200.0, 1e-6);
  const double m1 = r.body["masses"][0], m2 = r.body["masses"][1], rr = r.body["r"];

  // The counts are the engine's own: over windows that tile [0, 200] both
  // compartments' counts are the session's totals since t = 0, exactly
  // (integers well below 2^53), and the full compartments' are a part of them.
  const Reply obs = get(g, "/api/sessions/" + id + "/observables");
  ASSERT_EQ(obs.status, 200);
  const std::vector<double> total = pair_totals(obs.body["collisions"]);
  const json& both = r.body["collisions"]["both"];
  const json& full = r.body["collisions"]["full"];
  const char* keys[] = {"11", "12", "22"};
  for (int p = 0; p < 3; ++p) {
    EXPECT_EQ(both[keys[p]].get<double>(), total[p]) << keys[p];
    EXPECT_LE(full[keys[p]].get<double>(), both[keys[p]].get<double>()) << keys[p];
  }
  // A clustered bed: the full compartment holds most heavy grains, and
  // heavy-heavy collisions (rate ~ n2^2) happen mostly there.
  EXPECT_GT(full["22"].get<double>(), 0.5 * both["22"].get<double>());

  // The bins re-add to the windows: counts = rate x seconds (1e-9 relative:
  // the division and product round).
  const json& bins = r.body["bins"];
  ASSERT_FALSE(bins.empty());
  double windows = 0.0, seconds = 0.0;
  std::vector<double> counted(3, 0.0);
  std::set<int> seen;
  for (const json& b : bins) {
    EXPECT_TRUE(seen.insert(b["N_light_full"].get<int>()).second);  // one bin per N~
    windows += b["windows"].get<double>();
    seconds += b["seconds"].get<double>();
    counted[0] += b["M11"].get<double>() * b["seconds"].get<double>();
    counted[1] += b["M12"].get<double>() * b["seconds"].get<double>();
    counted[2] += b["M22"].get<double>() * b["seconds"].get<double>();
  }
  EXPECT_EQ(windows, w["full"].get<double>());
  // Each window lasts 20 periods of the 47 Hz drive (the hair of 1e-9 cycles
  // aside).
  EXPECT_NEAR(seconds, w["full"].get<double>() * 20.0 / 47.0, 1e-6);
  for (int p = 0; p < 3; ++p) {
    EXPECT_NEAR(counted[p], full[keys[p]].get<double>(), 1e-9 * full[keys[p]].get<double>() + 1e-9);
  }

  // Physics of eq. f21 at the measured temperatures: a collision between
  // grains of one species at one temperature loses (1 - r) of the bracket,
  // dE_mm = -(1 - r) T/m x prefactor < 0 (r = 0.85); dK1, dK2 are the
  // rate-weighted means of the dE_mn, recomputed here from the reported T and
  // M (1e-9 relative: the same arithmetic, other rounding of the reported
  // decimals).
  for (const json& b : bins) {
    SCOPED_TRACE(b.dump());
    if (b["N_light_full"] == 0) {
      EXPECT_TRUE(b["T1"].is_null());
      EXPECT_TRUE(b["readings"]["reduced_mass/per_participant"]["dK1"].is_null());
      continue;
    }
    const double T1 = b["T1"], T2 = b["T2"];
    ASSERT_GT(T1, 0.0);
    ASSERT_GT(T2, 0.0);
    EXPECT_LT(b["dE"]["11"].get<double>(), 0.0);
    EXPECT_LT(b["dE"]["22"].get<double>(), 0.0);
    const gran::KTBalance k =
        gran::krouskop_talbot_balance(m1, m2, T1, T2, b["M11"], b["M12"], b["M22"], rr);
    // dE12 > 0 exactly when the light grains gain from the heavy ones:
    // (1 + r)(T2 m1 + T1 m2) > 2 T1 (m1 + m2).
    const bool light_gains = (1 + rr) * (T2 * m1 + T1 * m2) > 2 * T1 * (m1 + m2);
    EXPECT_EQ(b["dE"]["12"].get<double>() > 0.0, light_gains);
    // null only where the species had no collision there (NaN in the core).
    EXPECT_EQ(b["dK1"].is_null(), std::isnan(k.dK1));
    EXPECT_EQ(b["dK2"].is_null(), std::isnan(k.dK2));
    if (!std::isnan(k.dK1)) {
      EXPECT_NEAR(b["dK1"].get<double>(), k.dK1, 1e-9 * std::fabs(k.dK1));
    }
    if (!std::isnan(k.dK2)) {
      EXPECT_NEAR(b["dK2"].get<double>(), k.dK2, 1e-9 * std::fabs(k.dK2));
    }
    // Every reading of eq. f21 and of the weights, reported beside it.
    for (const gran::KTReading& reading : gran::kKTReadings) {
      const gran::KTBalance kr = gran::krouskop_talbot_balance(m1, m2, T1, T2, b["M11"], b["M12"],
                                                               b["M22"], rr, reading);
      const json& got = b["readings"][gran::to_string(reading)];
      if (!std::isnan(kr.dK1)) {
        EXPECT_NEAR(got["dK1"].get<double>(), kr.dK1, 1e-9 * std::fabs(kr.dK1));
      }
    }
  }
  EXPECT_EQ(r.body["mu"], "reduced_mass");
  EXPECT_EQ(r.body["count"], "per_participant");

  // ?mu= and ?count= pick the reading of dE and dK; another value is a 400
  // naming the parameter.
  const Reply literal = get(g, path(id, "energy", "mu=mass_fraction&count=per_collision"));
  ASSERT_EQ(literal.status, 200) << literal.text;
  EXPECT_EQ(literal.body["mu"], "mass_fraction");
  for (const json& b : literal.body["bins"]) {
    if (b["dK1"].is_null()) continue;
    EXPECT_EQ(b["dK1"], b["readings"]["mass_fraction/per_collision"]["dK1"]);
  }
  expect_error(get(g, path(id, "energy", "mu=printed")), 400, "mu");
  expect_error(get(g, path(id, "energy", "count=twice")), 400, "count");

  // The formula depends on r: a change of restitution.r starts the record
  // again, and the answer says how many windows there are under it.
  ASSERT_EQ(patch(g, "/api/sessions/" + id + "/config", json{{"restitution", {{"r", 0.9}}}}).status,
            200);
  const Reply after = get(g, path(id, "energy"));
  expect_error(after, 409);
  EXPECT_NE(after.body["error"]["message"].get<std::string>().find("has 0 (of 0 windows"),
            std::string::npos)
      << after.text;
}

TEST(AnalysisApi, EnergyNeedsTwoCompartmentsOfTwoSpecies) {
  ServerGuard g;
  const std::string one =
      create(g, json{{"preset", "snapshot"}, {"config", {{"compartments", 1}}}});
  const Reply r = get(g, path(one, "energy"));
  expect_error(r, 409);
  EXPECT_NE(r.body["error"]["message"].get<std::string>().find("two compartments and two species"),
            std::string::npos)
      << r.text;
}

}  // namespace

namespace {

using namespace gran_test;

TEST(AnalysisApi, MeanFieldSessionsGetTheSeriesAnalysesOnly) {
  ServerGuard g;
  const std::string id = run_session(g, 40, {{"preset", "mft_solut-B"}, {"sample_every", 0.5}});
  ASSERT_FALSE(HasFailure());
  Reply r = get(g, path(id, "regime"));
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(r.body["model"], "meanfield");
  EXPECT_EQ(r.body["samples"], 80);
  // The mean-field clock is t in tau_s, sampled every 0.5.
  r = get(g, path(id, "residence", "threshold=0.51"));
  EXPECT_EQ(r.status, 200) << r.text;
  for (const char* a : {"velocity", "profiles", "energy"}) {
    r = get(g, path(id, a));
    expect_error(r, 409);
    EXPECT_NE(r.body["error"]["message"].get<std::string>().find("mean-field"), std::string::npos)
        << r.text;
  }
}

// The page issue: the mean-field spectrum used 256-sample segments, shorter
// than the limit cycle's period (~290 tau_s at R_MF 12), and showed no peak
// where the regime analysis found one. The automatic segment of a
// deterministic model is the whole series: the peak is at the period.
TEST(AnalysisApi, MeanFieldSpectrumSeesItsLimitCycle) {
  ServerGuard g;
  const std::string id = run_session(g, 6000, {{"preset", "mft_solut-B"}, {"sample_every", 1}});
  ASSERT_FALSE(HasFailure());
  const Reply reg = get(g, path(id, "regime", "threshold=0.51"));
  ASSERT_EQ(reg.status, 200) << reg.text;
  Reply r = get(g, path(id, "spectrum", "threshold=0.51"));
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(r.body["segment_rule"], "the whole series (a deterministic model)");
  const std::vector<double> f = r.body["f"].get<std::vector<double>>();
  const std::vector<double> psd = r.body["psd"].get<std::vector<double>>();
  std::size_t peak = 1;
  for (std::size_t k = 1; k < psd.size(); ++k)
    if (psd[k] > psd[peak]) peak = k;
  // The hardened signal of a limit cycle of period P switches twice per
  // period: its fundamental is at 1/P (P ~ 290 tau_s here; a frequency
  // bin is 1/6000: within a factor 1.5 of 1/290 is unambiguous).
  EXPECT_GT(f[peak], 1.0 / (1.5 * 290.0)) << f[peak];
  EXPECT_LT(f[peak], 1.5 / 290.0) << f[peak];
  // Resolved, not the lowest bins: a peak with bins below it, standing far
  // above them (a 512-sample segment put 1/P in its first bins, where the
  // plateau is: no peak to see).
  ASSERT_GE(peak, 8u);
  double below = 0.0;
  for (std::size_t k = 1; k <= peak / 2; ++k) below += psd[k];
  below /= static_cast<double>(peak / 2);
  EXPECT_GT(psd[peak], 20.0 * below);
  // The same request with the old fixed segment sees no resolved peak.
  const Reply old = get(g, path(id, "spectrum", "threshold=0.51&segment=256"));
  ASSERT_EQ(old.status, 200) << old.text;
  const std::vector<double> po = old.body["psd"].get<std::vector<double>>();
  std::size_t pk = 1;
  for (std::size_t k = 1; k < po.size(); ++k)
    if (po[k] > po[pk]) pk = k;
  EXPECT_LT(pk, 3u);
}

}  // namespace
