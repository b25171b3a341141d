// Regime labels on constructed series of each kind, event-driven-like
// (binomial counts of 30 heavy grains) and mean-field-like (deterministic).
#include "core/analysis/regime.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "core/analysis/residence.h"
#include "core/analysis/spectrum.h"

namespace gran {
namespace {

std::vector<double> clock(std::size_t n) {
  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i) t[i] = static_cast<double>(i);
  return t;
}

// Two species (60 light, 30 heavy) in two compartments; the heavy left count
// is Binomial(30, p[i]), the light one Binomial(60, p[i]).
OccupationSeries binomial_series(const std::vector<double>& p, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  OccupationSeries s;
  for (std::size_t i = 0; i < p.size(); ++i) {
    std::binomial_distribution<int> light(60, p[i]), heavy(30, p[i]);
    const double l = light(rng), h = heavy(rng);
    s.append(static_cast<double>(i), {l, h, 60 - l, 30 - h}, static_cast<double>(i));
  }
  return s;
}

TEST(Regime, BinomialFluctuationsAboutHalfAreSymmetric) {
  const OccupationSeries s = binomial_series(std::vector<double>(20000, 0.5), 1);
  const SeriesRegime r = classify_regime(s);
  EXPECT_EQ(r.regime, RegimeLabel::kSymmetric) << r.reason;
  EXPECT_GT(r.confidence, 0.8);
  EXPECT_LE(r.confidence, 1.0);
  EXPECT_LT(r.peak_ratio, 6.0);  // white noise: flat spectrum, rho from noise only
  // The reason is for a reader: numbers in words, no option names.
  EXPECT_EQ(r.reason.find("_min"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("twice the std"), std::string::npos) << r.reason;
}

TEST(Regime, TelegraphSwitchingIsBistable) {
  // Exponential residence times of mean 500 samples between the plateaus
  // p = 0.9 and p = 0.1, with binomial noise: about 70 switches.
  const std::vector<double> p = synthetic_dichotomic(40000, 1.0, 500.0, 0.1, 0.9, 3);
  const SeriesRegime r = classify_regime(binomial_series(p, 2));
  EXPECT_EQ(r.regime, RegimeLabel::kBistable) << r.reason;
  EXPECT_GT(r.switches, 30);
  EXPECT_GT(r.confidence, 0.6);
  EXPECT_LT(r.peak_ratio, 10.0);  // no periodicity: the spectrum falls off
}

// The page shows the regime's switches beside the residence analysis'
// mean: with the same discard the two count the same stays, and the
// regime's residence_mean is the residence analysis' ML mean (the last stay
// right-censored) on the same stretch. Without the discard the counts may
// differ (the first 10 % of this series holds ~8 switches).
TEST(Regime, ItsSwitchesAndMeanStayAreTheResidenceAnalysisOfTheSameStretch) {
  const std::vector<double> p = synthetic_dichotomic(40000, 1.0, 500.0, 0.1, 0.9, 3);
  const OccupationSeries s = binomial_series(p, 2);
  const SeriesRegime r = classify_regime(s, -1, {}, true);
  const std::vector<ResidenceInterval> iv = residence_intervals(harden(s, 1, 0.8, true, 0.1));
  ASSERT_GE(iv.size(), 2U);
  EXPECT_EQ(r.switches, static_cast<int>(iv.size()) - 1);
  EXPECT_DOUBLE_EQ(r.residence_mean, fit_exponential(iv).mean);
  // The stretch is the last 90 %: its first stay starts at or after sample 4000.
  EXPECT_GE(iv.front().start, 4000.0);
  const std::vector<ResidenceInterval> whole = residence_intervals(harden(s, 1, 0.8, true));
  EXPECT_GT(whole.size(), iv.size());
  EXPECT_THROW(harden(s, 1, 0.8, true, 1.0), std::invalid_argument);
  EXPECT_THROW(harden(s, 1, 0.8, true, -0.1), std::invalid_argument);
}

TEST(Regime, LockedOnOneSideIsAsymmetric) {
  const OccupationSeries s = binomial_series(std::vector<double>(20000, 0.92), 4);
  const SeriesRegime r = classify_regime(s);
  EXPECT_EQ(r.regime, RegimeLabel::kAsymmetric) << r.reason;
  EXPECT_EQ(r.switches, 0);
  EXPECT_GT(r.confidence, 0.8);
}

TEST(Regime, MeanFieldSteadyStatesAreSymmetricOrAsymmetric) {
  // Deterministic: a relaxation onto 0.5 (symmetric fixed point) or onto
  // 0.65 (a broken-symmetry fixed point that never reaches the threshold).
  const std::size_t n = 4000;
  std::vector<double> sym(n), asym(n);
  for (std::size_t i = 0; i < n; ++i) {
    sym[i] = 0.5 + 0.1 * std::exp(-static_cast<double>(i) / 50.0);
    asym[i] = 0.65 - 0.1 * std::exp(-static_cast<double>(i) / 50.0);
  }
  const SeriesRegime a = classify_regime(clock(n), sym);
  EXPECT_EQ(a.regime, RegimeLabel::kSymmetric) << a.reason;
  EXPECT_GT(a.confidence, 0.9);
  const SeriesRegime b = classify_regime(clock(n), asym);
  EXPECT_EQ(b.regime, RegimeLabel::kAsymmetric) << b.reason;
  EXPECT_GT(b.confidence, 0.9);
}

TEST(Regime, LimitCycleIsOscillating) {
  // A mean-field-like limit cycle: 40 periods of 200 samples.
  const std::size_t n = 8000;
  std::vector<double> f(n);
  for (std::size_t i = 0; i < n; ++i) f[i] = 0.5 + 0.4 * std::sin(2 * std::numbers::pi * i / 200.0);
  const SeriesRegime r = classify_regime(clock(n), f);
  EXPECT_EQ(r.regime, RegimeLabel::kOscillating) << r.reason;
  EXPECT_NEAR(r.peak_frequency, 1.0 / 200.0, 1.0 / 1800.0);  // within a bin (L = 1800)
  EXPECT_GT(r.confidence, 0.95);
}

TEST(Regime, FewPeriodsOfALimitCycleAreFoundInTheWholePeriodogram) {
  // 8 periods of 500 samples (mean-field-like, between strongly asymmetric
  // states): 4 Welch segments hold under 2 periods each, too few; the
  // periodogram of the whole stretch (7.2 periods) shows the line.
  const std::size_t n = 4000;
  std::vector<double> f(n);
  for (std::size_t i = 0; i < n; ++i)
    f[i] = 0.5 + 0.45 * std::sin(2 * std::numbers::pi * i / 500.0);
  const SeriesRegime r = classify_regime(clock(n), f);
  EXPECT_EQ(r.regime, RegimeLabel::kOscillating) << r.reason;
  EXPECT_LT(r.peak_ratio, 10.0);
  EXPECT_GT(r.peak_ratio_whole, 1000.0);
  EXPECT_NEAR(r.peak_frequency, 1.0 / 500.0, 1.0 / 3600.0);
}

TEST(Regime, LongLimitCycleIsOscillatingByItsRegularSwitching) {
  // 4.5 periods of 888 (the mean-field mft_solut-C case): too few for either
  // spectral bar, but the residence times are all equal (cv ~ 0), unlike
  // exponential ones (cv = 1).
  const std::size_t n = 4000;
  std::vector<double> f(n);
  for (std::size_t i = 0; i < n; ++i)
    f[i] = 0.5 + 0.49 * std::sin(2 * std::numbers::pi * i / 888.0);
  const SeriesRegime r = classify_regime(clock(n), f);
  EXPECT_EQ(r.regime, RegimeLabel::kOscillating) << r.reason;
  EXPECT_LT(r.residence_cv, 0.05);
  EXPECT_GT(r.confidence, 0.5);
}

TEST(Regime, NoisyRelaxationOscillationIsOscillatingNotBistable) {
  // Populations jump from side to side every 300 samples, regularly (the
  // paper's panels4-freq C picture), with binomial noise on top: the
  // hardened signal switches as in the bistable case, but periodically.
  const std::size_t n = 30000;
  std::vector<double> p(n);
  for (std::size_t i = 0; i < n; ++i) p[i] = (i / 300) % 2 ? 0.1 : 0.9;
  const SeriesRegime r = classify_regime(binomial_series(p, 6));
  EXPECT_EQ(r.regime, RegimeLabel::kOscillating) << r.reason;
  EXPECT_NEAR(r.peak_frequency, 1.0 / 600.0, 1.0 / 6750.0);
}

TEST(Regime, RejectsBadOptionsAndShortSeries) {
  SeriesRegimeOptions o;
  o.discard = 1.0;
  EXPECT_THROW(classify_regime(clock(100), std::vector<double>(100, 0.5), o),
               std::invalid_argument);
  EXPECT_THROW(classify_regime(clock(20), std::vector<double>(20, 0.5)), std::invalid_argument);
}

}  // namespace
}  // namespace gran
