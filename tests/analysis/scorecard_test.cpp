// The scorecard's rules (core/analysis/scorecard.h) and the distribu measures
// (core/analysis/distribu_analysis.h) on synthetic series whose answer is known, so
// that no rule passes by construction: each is shown to pass on the
// behaviour the paper describes and to fail on its opposite.
#include "core/analysis/scorecard.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/analysis/distribu_analysis.h"
#include "core/analysis/profiles.h"
#include "core/analysis/sweep_record.h"
#include "core/util/task.h"

namespace gran {
namespace {

constexpr int kLight = 60, kHeavy = 30;

// A two-compartment series, one sample per cycle, from the heavy and light
// left counts at each cycle.
OccupationSeries series_of(const std::vector<int>& light_left, const std::vector<int>& heavy_left) {
  OccupationSeries s;
  for (std::size_t i = 0; i < heavy_left.size(); ++i) {
    s.append(static_cast<double>(i + 1) / 47.0,
             {double(light_left[i]), double(heavy_left[i]), double(kLight - light_left[i]),
              double(kHeavy - heavy_left[i])},
             static_cast<double>(i + 1));
  }
  return s;
}

// Independent grains: each on either side with probability 1/2 each cycle.
OccupationSeries independent(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::binomial_distribution<int> light(kLight, 0.5), heavy(kHeavy, 0.5);
  std::vector<int> l(n), h(n);
  for (std::size_t i = 0; i < n; ++i) l[i] = light(rng), h[i] = heavy(rng);
  return series_of(l, h);
}

// A cluster switching sides at exponential times of mean `tau` cycles (or
// every `tau` cycles when periodic); the light grains move `lead` cycles
// before the heavy ones (negative: after). 90 % of each species in the cluster.
OccupationSeries telegraph(std::size_t n, double tau, int lead, bool periodic, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::exponential_distribution<double> wait(1.0 / tau);
  std::vector<int> side(n);  // heavy side: 1 left, 0 right
  int s = 1;
  double next = periodic ? tau : wait(rng);
  for (std::size_t i = 0; i < n; ++i) {
    if (static_cast<double>(i) >= next) {
      s = 1 - s;
      next += periodic ? tau : wait(rng);
    }
    side[i] = s;
  }
  std::vector<int> l(n), h(n);
  for (std::size_t i = 0; i < n; ++i) {
    const long j = std::clamp<long>(static_cast<long>(i) + lead, 0, static_cast<long>(n) - 1);
    h[i] = side[i] ? 27 : 3;
    l[i] = side[j] ? 54 : 6;
  }
  return series_of(l, h);
}

// Localized on the left after a transient of `transient` cycles (symmetric
// before it), then maybe one switch to the right at `switch_at`.
OccupationSeries locked(std::size_t n, std::size_t transient, std::size_t switch_at) {
  std::vector<int> l(n), h(n);
  for (std::size_t i = 0; i < n; ++i) {
    const bool left = i < switch_at;
    h[i] = i < transient ? 15 + static_cast<int>(i % 3) - 1 : (left ? 28 : 2);
    l[i] = i < transient ? 30 : (left ? 50 : 10);
  }
  return series_of(l, h);
}

TEST(Scorecard, IndependentGrainsAreEquidistributedAndNothingElse) {
  const PanelFeatures f = panel_features(independent(20000, 1));
  EXPECT_TRUE(equidistributed(f));
  EXPECT_FALSE(switching(f));
  EXPECT_FALSE(localized(f));
  EXPECT_FALSE(broken(f));
  EXPECT_FALSE(clustered(f));
  EXPECT_TRUE(no_clean_oscillation(f));
  // Binomial noise of 30 grains: P(f >= 0.8) ~ 5e-4 per side.
  EXPECT_LT(f.decided, 0.01);
}

TEST(Scorecard, StochasticSwitchingWithTheLightGrainsAhead) {
  const PanelFeatures f = panel_features(telegraph(20000, 2000, 300, false, 2));
  EXPECT_TRUE(switching(f));
  EXPECT_FALSE(equidistributed(f));
  EXPECT_FALSE(localized(f));
  EXPECT_TRUE(broken(f));
  EXPECT_TRUE(no_clean_oscillation(f)) << to_string(f.regime);
  ASSERT_GT(f.lead.switches, 0);
  EXPECT_EQ(f.lead.light_first, f.lead.switches);
  EXPECT_NEAR(f.lead.median_lead, 300.0, 1.0);
  // The same with the heavy grains ahead: no switch counts as light first.
  const PanelFeatures g = panel_features(telegraph(20000, 2000, -300, false, 2));
  EXPECT_EQ(g.lead.light_first, 0);
}

TEST(Scorecard, RegularSwitchingIsACleanOscillation) {
  const PanelFeatures f = panel_features(telegraph(20000, 500, 0, true, 3));
  EXPECT_TRUE(switching(f));
  EXPECT_FALSE(no_clean_oscillation(f));
}

TEST(Scorecard, LocalizedOnlyWithoutASwitchAfterTheTransient) {
  // Transient 3000 of 20000 cycles: inside the discarded quarter.
  const PanelFeatures f = panel_features(locked(20000, 3000, 20000));
  EXPECT_TRUE(localized(f));
  EXPECT_TRUE(clustered(f));
  EXPECT_FALSE(switching(f));
  const PanelFeatures g = panel_features(locked(20000, 3000, 15000));
  EXPECT_FALSE(localized(g));
  // A transient longer than the discard leaves too few decided samples.
  const PanelFeatures h = panel_features(locked(20000, 12000, 20000));
  EXPECT_FALSE(localized(h));
}

TEST(Scorecard, PanelFeaturesRefuseTooShortASeries) {
  EXPECT_THROW(panel_features(independent(40, 1)), std::invalid_argument);
  EXPECT_THROW(panel_features(independent(1000, 1), 1.0), std::invalid_argument);
}

// Exponential residence times pass the chi-square test; regular ones fail
// it, though their mean is the same.
TEST(DistribuAnalysis, ExponentialResidenceTimesPassRegularOnesFail) {
  std::mt19937_64 rng(4);
  std::exponential_distribution<double> expo(1.0 / 6000.0);
  std::normal_distribution<double> regular(6000.0, 600.0);
  auto intervals = [](const std::vector<double>& d) {
    std::vector<ResidenceInterval> iv;
    double t = 0.0;
    for (std::size_t k = 0; k < d.size(); ++k) {
      iv.push_back({t, t + d[k], k % 2 ? Side::kLeft : Side::kRight, k == 0, k + 1 == d.size()});
      t += d[k];
    }
    return iv;
  };
  std::vector<std::vector<ResidenceInterval>> e_runs, r_runs;
  for (int run = 0; run < 4; ++run) {
    std::vector<double> de(22), dr(22);
    for (double& x : de) x = expo(rng);
    for (double& x : dr) x = regular(rng);
    e_runs.push_back(intervals(de));
    r_runs.push_back(intervals(dr));
  }
  const ResidenceStats e = pooled_residence(e_runs), r = pooled_residence(r_runs);
  EXPECT_EQ(e.fit.complete, 80);  // 20 complete of 22 per run
  EXPECT_GE(e.gof_bins, 3);
  EXPECT_GT(e.gof_p, 0.01);
  EXPECT_LT(r.gof_p, 1e-6);
  // The mean within its own 95 % interval's reach of the truth.
  EXPECT_GT(e.fit.ci_hi, 6000.0);
  EXPECT_LT(e.fit.ci_lo, 6000.0);
  EXPECT_NEAR(r.fit.mean, 6000.0, 600.0);
  EXPECT_NEAR(e.fit.cv, 1.0, 0.3);
  EXPECT_LT(r.fit.cv, 0.2);
}

TEST(DistribuAnalysis, CentreOfMassShape) {
  Histogram two, one;
  two.lo = one.lo = 0.0;
  two.hi = one.hi = 34.0;
  for (int i = 0; i < 200; ++i) {
    const double x = (i + 0.5) / 200.0;
    two.counts.push_back(std::exp(-std::pow((x - 0.3) / 0.05, 2)) +
                         std::exp(-std::pow((x - 0.7) / 0.05, 2)));
    one.counts.push_back(std::exp(-std::pow((x - 0.5) / 0.1, 2)));
  }
  EXPECT_TRUE(centre_of_mass_shape(two).double_peaked);
  EXPECT_FALSE(centre_of_mass_shape(one).double_peaked);
  Histogram few;
  few.counts.assign(10, 1.0);
  EXPECT_THROW(centre_of_mass_shape(few), std::invalid_argument);
}

// Profiles with the paper's shape pass every statement of item 11 (the
// predicates of core/analysis/profiles.h); swapping the species fails each of them.
TEST(Scorecard, ProfileStatements) {
  Profiles full, ref;
  const double h = 6.0;
  for (int b = 0; b < 40; ++b) full.z.push_back(0.25 + 0.5 * b);
  full.density.assign(2, std::vector<double>(40, 0.0));
  full.temperature = full.density;
  for (int b = 0; b < 40; ++b) {
    const double z = full.z[b];
    full.density[0][b] = std::exp(-std::pow((z - 2.0) / 2.0, 2)) + 0.05 * std::exp(-z / 8.0);
    full.density[1][b] = std::exp(-std::pow((z - 0.7) / 1.0, 2)) + 0.01 * std::exp(-z / 4.0);
    full.temperature[0][b] = 200.0 * std::exp(-z / 20.0);  // slow decay
    full.temperature[1][b] = 400.0 * std::exp(-z / 3.0);   // hot at the base, fast decay
  }
  ref = full;
  for (int mu = 0; mu < 2; ++mu) {
    for (int b = 0; b < 40; ++b) {
      if (full.z[b] > h) ref.density[mu][b] *= 0.5, ref.temperature[mu][b] *= 0.7;
    }
  }
  const ProfileClaims c = profile_claims(full, &ref, h);
  EXPECT_TRUE(c.heavy_hotter_near_base());
  EXPECT_TRUE(c.light_hotter_high_up());
  EXPECT_TRUE(c.light_peak_above_heavy());
  EXPECT_TRUE(c.mostly_light_above());
  EXPECT_TRUE(c.reference_lower_high_up());
  EXPECT_NEAR(c.density_ratio_above[0], 2.0, 1e-12);
  Profiles swapped = full;
  std::swap(swapped.density[0], swapped.density[1]);
  std::swap(swapped.temperature[0], swapped.temperature[1]);
  const ProfileClaims s = profile_claims(swapped, nullptr, h);
  EXPECT_FALSE(s.heavy_hotter_near_base());
  EXPECT_FALSE(s.light_hotter_high_up());
  EXPECT_FALSE(s.light_peak_above_heavy());
  EXPECT_FALSE(s.reference_lower_high_up());  // no reference: not shown
  const ProfileClaims hotter_ref = profile_claims(ref, &full, h);
  EXPECT_FALSE(hotter_ref.reference_lower_high_up());
  // T rises with height for neither species here: ln T's slopes are -1/20
  // and -1/3 per cm (exact exponentials, so to round-off).
  EXPECT_NEAR(c.log_slope[0], -1.0 / 20.0, 1e-9);
  EXPECT_NEAR(c.log_slope[1], -1.0 / 3.0, 1e-9);
  EXPECT_NEAR(c.log_slope_error[0], 0.0, 1e-9);
  // A dropped (NaN) bin is left out of everything, on both sides of a
  // ratio: a wild value there changes nothing.
  Profiles holed = full, holed_ref = ref;
  holed.density[1][30] = holed.temperature[1][30] = std::nan("");
  holed_ref.temperature[1][30] = 1e9;
  const ProfileClaims d = profile_claims(holed, &holed_ref, h);
  EXPECT_TRUE(d.light_hotter_high_up());
  EXPECT_TRUE(d.reference_lower_high_up());
  EXPECT_TRUE(std::isfinite(d.temperature_above[1]));
  EXPECT_TRUE(std::isfinite(d.temperature_ratio_above[1]));
}

TEST(DistribuAnalysis, SpearmanCorrelation) {
  EXPECT_NEAR(spearman_correlation({1, 2, 3, 4}, {10, 20, 30, 40}), 1.0, 1e-12);
  EXPECT_NEAR(spearman_correlation({1, 2, 3, 4}, {9, 4, 1, 0}), -1.0, 1e-12);
  EXPECT_TRUE(std::isnan(spearman_correlation({1, 2}, {1, 2})));
  EXPECT_TRUE(std::isnan(spearman_correlation({1, 1, 1}, {1, 2, 3})));
}

// figdeltaE on windows built so that eq. f21 gives a known sign: a hot heavy
// species heats the light one (dK1 > 0) the more, the fewer light grains
// there are (light-heavy collisions dominate).
TEST(DistribuAnalysis, EnergyClaims) {
  const double m1 = 6.545e-2, m2 = 5.236e-1, r = 0.85;
  std::vector<FullCompartmentSample> w;
  for (int n = 5; n <= 50; n += 5) {
    for (int k = 0; k < 12; ++k) {
      FullCompartmentSample s;
      s.light = n;
      s.T1 = 100.0;
      s.T2 = 600.0;
      s.M11 = n * n * 0.01;  // light-light grows as N~^2
      s.M12 = n * 3.0;       // light-heavy as N~
      s.M22 = 100.0;
      s.duration = 0.4;
      w.push_back(s);
    }
  }
  const EnergyClaims c = energy_claims(w, m1, m2, r);
  EXPECT_EQ(c.qualifying, 10);
  EXPECT_TRUE(c.light_gains());
  EXPECT_TRUE(c.gain_grows_as_light_count_falls()) << c.spearman();
  // Equal temperatures: the light grains lose on average (dE_11 < 0, dE_12 < 0).
  for (FullCompartmentSample& s : w) s.T2 = s.T1;
  const EnergyClaims cold = energy_claims(w, m1, m2, r);
  EXPECT_FALSE(cold.light_gains());
  // Too few windows per bin: no claim at all.
  const EnergyClaims thin = energy_claims(w, m1, m2, r, {}, 100);
  EXPECT_EQ(thin.qualifying, 0);
  EXPECT_FALSE(thin.light_gains());
}

// The whole card: nothing run fails every item; the paper's behaviour on
// every panel passes the panel items.
TEST(Scorecard, ItemsFailWhenNotRunAndPassOnThePapersBehaviour) {
  const std::vector<ScoreItem> none = score({});
  ASSERT_EQ(none.size(), 12u);
  EXPECT_EQ(score_total(none), 0);
  for (const ScoreItem& i : none) EXPECT_NE(i.measured.find("not run"), std::string::npos);
  // Item 9, the calibration's target, is reported, not scored.
  EXPECT_EQ(scored_items(none), 11);
  EXPECT_FALSE(none[8].scored);

  ScorecardInput in;
  for (unsigned seed = 1; seed <= 4; ++seed) {
    in.panels["panels4-A"].push_back(panel_features(independent(20000, seed)));
    in.panels["panels4-B"].push_back(panel_features(independent(20000, seed + 10)));
    in.panels["panels4-C"].push_back(panel_features(telegraph(20000, 3000, 200, false, seed)));
    in.panels["panels4-D"].push_back(panel_features(locked(20000, 2000, 20000)));
    for (const char* p : {"panels4-freq-A", "panels4-freq-B", "panels4-freq-D", "snapshot"})
      in.panels[p].push_back(panel_features(locked(20000, 2000, 20000)));
    in.panels["panels4-freq-C"].push_back(
        panel_features(telegraph(20000, 3000, 200, false, seed + 20)));
    for (const char* p : {"panels4dp-A", "panels4dp-B", "panels4dp-C", "panels4dp-D"})
      in.panels[p].push_back(panel_features(independent(20000, seed + 30)));
  }
  const std::vector<ScoreItem> items = score(in);
  for (int k = 0; k < 6; ++k) EXPECT_TRUE(items[k].pass) << items[k].number << ": " << items[k].measured;
  for (int k = 6; k < 12; ++k) EXPECT_FALSE(items[k].pass);  // no distribu
  EXPECT_EQ(score_total(items), 6);
  // Item 2 judges "light first" on panels4-freq-C, where the paper tells it:
  // heavy grains leading there fail it, whatever panels4-C shows.
  {
    ScorecardInput heavy_first = in;
    for (unsigned seed = 1; seed <= 4; ++seed)
      heavy_first.panels["panels4-freq-C"][seed - 1] =
          panel_features(telegraph(20000, 3000, -200, false, seed + 20));
    const std::vector<ScoreItem> h = score(heavy_first);
    EXPECT_FALSE(h[1].pass) << h[1].measured;
    EXPECT_TRUE(h[3].pass) << h[3].measured;  // still broken and switching
    EXPECT_NE(h[1].measured.find("on panels4-C, not judged"), std::string::npos);
  }
  // Swap the symmetric and the locked behaviour: items 1, 3 and 6 fail.
  std::swap(in.panels["panels4-A"], in.panels["panels4-D"]);
  std::swap(in.panels["snapshot"], in.panels["panels4-B"]);
  const std::vector<ScoreItem> wrong = score(in);
  EXPECT_FALSE(wrong[0].pass);
  EXPECT_FALSE(wrong[2].pass);
  EXPECT_FALSE(wrong[5].pass);
  // One seed of four may differ (the quorum is 3 of 4), two may not.
  ScorecardInput q;
  for (unsigned seed = 1; seed <= 4; ++seed) {
    q.panels["panels4-D"].push_back(
        panel_features(seed <= 1 ? locked(20000, 2000, 15000) : locked(20000, 2000, 20000)));
  }
  EXPECT_TRUE(score(q)[2].pass);
  q.panels["panels4-D"][1] = panel_features(locked(20000, 2000, 15000));
  EXPECT_FALSE(score(q)[2].pass);
}

// The figpdv items on measures set by hand: within 25 % passes, beyond fails.
TEST(Scorecard, VelocityItemsUseTheirTolerance) {
  ScorecardInput in;
  in.has_distribu = true;
  in.distribu_seeds = 4;
  const PaperVelocities paper;
  for (int s = 0; s < 2; ++s)
    for (int mu = 0; mu < 2; ++mu) in.velocities.side[s][mu].v_rms = 1.2 * paper.rms[s][mu];
  auto set = [](VelocityStats& v, const VelocityLaw& law, double f) {
    v.fitted = true;
    v.fit.law = {law.A * f, law.beta * f, law.lambda * f};
  };
  set(in.velocities.full_both, paper.full_both, 0.8);
  set(in.velocities.side[kEmpty][0], paper.empty[0], 1.2);
  set(in.velocities.side[kEmpty][1], paper.empty[1], 1.0);
  std::vector<ScoreItem> items = score(in);
  EXPECT_TRUE(items[8].pass) << items[8].measured;
  EXPECT_TRUE(items[9].pass) << items[9].measured;
  in.velocities.side[kEmpty][1].v_rms = 1.3 * paper.rms[kEmpty][1];
  set(in.velocities.side[kEmpty][0], paper.empty[0], 1.3);
  items = score(in);
  EXPECT_FALSE(items[8].pass);
  EXPECT_FALSE(items[9].pass);
}

// A cancelled task (granserve stopping) stops the regime's analysis: it is
// not recorded as a regime that failed. A sweep point whose record said
// "cancelled" was once saved as done and not run again after a restart
// (SweepApi.SweepsSurviveARestartAndResume).
TEST(Scorecard, ACancelledTaskStopsTheAnalysesInsteadOfFailingThem) {
  const OccupationSeries s = telegraph(20000, 3000, 200, false, 3);
  TaskControl control;
  control.cancelled = true;
  TaskScope scope(control);
  EXPECT_THROW(panel_features(s), TaskStopped);
  SimConfig c;
  std::vector<OccupationSample> samples;
  for (std::size_t i = 0; i < s.size(); ++i) {
    OccupationSample o;
    o.t = s.t[i];
    o.cycle = s.cycle[i];
    o.counts = {{static_cast<int>(s.count(i, 0, 0)), static_cast<int>(s.count(i, 0, 1))},
                {static_cast<int>(s.count(i, 1, 0)), static_cast<int>(s.count(i, 1, 1))}};
    o.kinetic = {{0.0, 0.0}, {0.0, 0.0}};
    samples.push_back(o);
  }
  EXPECT_THROW(sweep_record(c, samples, Observables{}), TaskStopped);
}

}  // namespace
}  // namespace gran
