// Residence times of the hardened signal, the exponential ML fit and its
// exact interval, against constructed signals with known answers.
#include "core/analysis/residence.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/analysis/chi_square.h"
#include "core/analysis/spectrum.h"

namespace gran {
namespace {

TEST(ChiSquare, QuantilesMatchTables) {
  // Reference values from standard tables (Abramowitz & Stegun 26.4), 4-5 digits.
  EXPECT_NEAR(chi_square_quantile(0.975, 10), 20.4832, 1e-4);
  EXPECT_NEAR(chi_square_quantile(0.025, 10), 3.24697, 1e-5);
  EXPECT_NEAR(chi_square_quantile(0.95, 1), 3.84146, 1e-5);
  EXPECT_NEAR(chi_square_quantile(0.975, 4), 11.1433, 1e-4);
  EXPECT_NEAR(chi_square_quantile(0.025, 4), 0.484419, 1e-6);
  // chi2(2) is exponential with mean 2: the median is 2 ln 2 exactly.
  EXPECT_NEAR(chi_square_quantile(0.5, 2), 2.0 * std::log(2.0), 1e-12);
  EXPECT_NEAR(chi_square_cdf(chi_square_quantile(0.3, 200), 200), 0.3, 1e-12);
  EXPECT_THROW(chi_square_quantile(1.0, 3), std::invalid_argument);
}

TEST(Harden, ThresholdWithHysteresis) {
  const std::vector<double> t = {0, 1, 2, 3, 4, 5, 6, 7};
  // undecided, left (24/30 is exactly 0.8), dips (held left), right, right...
  const std::vector<double> f = {0.5, 24.0 / 30.0, 0.7, 0.5, 0.3, 0.2, 0.1, 0.85};
  const HardenedSignal h = harden(t, f, 0.8);
  EXPECT_EQ(h.first_decided, 1u);
  const std::vector<Side> instant = {Side::kUndecided, Side::kLeft,      Side::kUndecided,
                                     Side::kUndecided, Side::kUndecided, Side::kRight,
                                     Side::kRight,     Side::kLeft};
  const std::vector<Side> state = {Side::kUndecided, Side::kLeft,  Side::kLeft,  Side::kLeft,
                                   Side::kLeft,      Side::kRight, Side::kRight, Side::kLeft};
  EXPECT_EQ(h.instant, instant);
  EXPECT_EQ(h.state, state);
  EXPECT_THROW(harden(t, f, 0.5), std::invalid_argument);
  EXPECT_THROW(harden(t, {0.5, 1.2, 0, 0, 0, 0, 0, 0}, 0.8), std::invalid_argument);
}

TEST(Residence, IntervalsAreCensoredAtBothEnds) {
  const std::vector<double> t = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  const std::vector<double> f = {0.9, 0.9, 0.1, 0.1, 0.1, 0.5, 0.9, 0.9, 0.9, 0.9};
  const auto iv = residence_intervals(harden(t, f, 0.8));
  ASSERT_EQ(iv.size(), 3u);
  EXPECT_TRUE(iv[0].censored_start);
  EXPECT_DOUBLE_EQ(iv[0].duration(), 2.0);
  EXPECT_EQ(iv[1].side, Side::kRight);
  EXPECT_FALSE(iv[1].censored_start || iv[1].censored_end);
  EXPECT_DOUBLE_EQ(iv[1].duration(), 4.0);  // the undecided sample at t = 5 stays right
  EXPECT_TRUE(iv[2].censored_end);
  EXPECT_DOUBLE_EQ(iv[2].duration(), 3.0);
  EXPECT_EQ(complete_times(iv), std::vector<double>{4.0});
}

TEST(Residence, FitMatchesHandComputedValues) {
  // first (censored) 3, complete 2 and 5, last (censored) 2.
  std::vector<ResidenceInterval> iv = {{0, 3, Side::kLeft, true, false},
                                       {3, 5, Side::kRight, false, false},
                                       {5, 10, Side::kLeft, false, false},
                                       {10, 12, Side::kRight, false, true}};
  const ExponentialFit c = fit_exponential(iv, 0.95, Censoring::kLastRightCensored);
  EXPECT_EQ(c.complete, 2);
  EXPECT_DOUBLE_EQ(c.exposure, 9.0);
  EXPECT_DOUBLE_EQ(c.mean, 4.5);
  EXPECT_NEAR(c.ci_lo, 18.0 / chi_square_quantile(0.975, 6), 1e-12);
  EXPECT_NEAR(c.ci_hi, 18.0 / 0.484419, 1e-4);
  EXPECT_DOUBLE_EQ(c.sample_mean, 3.5);
  const ExponentialFit d = fit_exponential(iv, 0.95, Censoring::kDropCensored);
  EXPECT_DOUBLE_EQ(d.mean, 3.5);
  EXPECT_NEAR(d.ci_lo, 14.0 / 11.1433, 1e-4);
  EXPECT_NEAR(d.ci_hi, 14.0 / 0.484419, 1e-4);
  // No switch at all: no estimate, the interval is unbounded.
  const ExponentialFit none = fit_exponential({{0, 7, Side::kLeft, true, true}});
  EXPECT_EQ(none.complete, 0);
  EXPECT_TRUE(std::isnan(none.mean));
  EXPECT_TRUE(std::isinf(none.ci_hi));
}

TEST(Residence, MeanRecoveredFromSyntheticDichotomicSignal) {
  // Known mean theta = 200 samples, 4e5 samples: about 2000 residence times,
  // standard error theta/sqrt(2000) = 2.2 %. Sampling loses intervals shorter
  // than one step (probability 1/200) and merges their neighbours, biasing
  // the mean up by about 1 %: well inside the tolerance of 4 standard errors.
  const double theta = 200.0;
  const std::vector<double> x = synthetic_dichotomic(400000, 1.0, theta, 0.1, 0.9, 7);
  std::vector<double> t(x.size());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = static_cast<double>(i);
  const auto iv = residence_intervals(harden(t, x, 0.8));
  const ExponentialFit fit = fit_exponential(iv);
  ASSERT_GT(fit.complete, 1500);
  EXPECT_NEAR(fit.mean, theta, 4.0 * fit.std_error);
  EXPECT_NEAR(fit.sample_mean, theta, 4.0 * fit.std_error);
  EXPECT_LT(fit.ci_lo, theta);
  EXPECT_GT(fit.ci_hi, theta);
  // An exponential has cv = 1; its estimate has a standard error near 1/sqrt(d).
  EXPECT_NEAR(fit.cv, 1.0, 4.0 / std::sqrt(fit.complete));
  // The histogram of the times against the fitted exponential: each of the
  // first bins within 4 Poisson standard deviations (+ the sampling bias).
  const std::vector<double> times = complete_times(iv);
  const Histogram h = residence_histogram(times, 10, 1000.0);
  const auto e = exponential_expected_counts(h, static_cast<double>(times.size()), fit.mean);
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(h.counts[k], e[k], 4.0 * std::sqrt(e[k]) + 0.02 * e[k]);
}

TEST(Residence, ExactIntervalCoversAtItsConfidence) {
  // 1000 fits of 5 exponential times each: the exact chi2(2d) interval covers
  // the true mean with probability 0.95, so the count of covers is binomial
  // (1000, 0.95): mean 950, standard deviation 6.9; accepted within 4 sd.
  std::mt19937_64 rng(11);
  std::exponential_distribution<double> exp_dist(1.0 / 3.0);
  int covers = 0;
  for (int rep = 0; rep < 1000; ++rep) {
    std::vector<ResidenceInterval> iv = {{0, 1, Side::kLeft, true, false}};
    double t = 1.0;
    for (int i = 0; i < 5; ++i) {
      const double d = exp_dist(rng);
      iv.push_back({t, t + d, i % 2 ? Side::kLeft : Side::kRight, false, false});
      t += d;
    }
    const ExponentialFit f = fit_exponential(iv, 0.95, Censoring::kDropCensored);
    covers += f.ci_lo <= 3.0 && 3.0 <= f.ci_hi;
  }
  EXPECT_NEAR(covers, 950, 4 * 6.9);
}

TEST(Residence, CensoredIntervalIsConservative) {
  // A Poisson switching process watched for 30 time units (mean 3: about 10
  // switches): the Garwood interval covers at least 95 % (it is conservative).
  std::mt19937_64 rng(5);
  std::exponential_distribution<double> exp_dist(1.0 / 3.0);
  int covers = 0;
  for (int rep = 0; rep < 1000; ++rep) {
    std::vector<ResidenceInterval> iv;
    const double s1 = exp_dist(rng);  // the first switch
    const double t_end = s1 + 30.0;
    iv.push_back({0, s1, Side::kLeft, true, false});
    double t = s1;
    for (int i = 0;; ++i) {
      const double d = exp_dist(rng);
      const Side side = i % 2 ? Side::kLeft : Side::kRight;
      if (t + d >= t_end) {
        iv.push_back({t, t_end, side, false, true});
        break;
      }
      iv.push_back({t, t + d, side, false, false});
      t += d;
    }
    const ExponentialFit f = fit_exponential(iv, 0.95, Censoring::kLastRightCensored);
    covers += f.ci_lo <= 3.0 && 3.0 <= f.ci_hi;
  }
  EXPECT_GE(covers, 950 - 4 * 7);
}

TEST(Residence, HistogramOfNearlyEqualTimesShowsTheirSpread) {
  // A limit cycle's stays (the mean field's): 18 times of 300 +- 1. On
  // [0, 301] they would all share the last of 20 bars; fitted around them
  // they spread over the inner bins, every time counted once.
  std::vector<double> times;
  for (int i = 0; i < 18; ++i) times.push_back(299.0 + 2.0 * i / 17.0);
  const Histogram h = residence_histogram(times, 20);
  EXPECT_GT(h.lo, 250.0);
  EXPECT_LT(h.lo, 299.0);
  EXPECT_GT(h.hi, 301.0);
  double total = 0.0;
  int filled = 0;
  for (double c : h.counts) {
    total += c;
    filled += c > 0.0;
  }
  EXPECT_EQ(total, 18.0);
  EXPECT_GE(filled, 14);  // 18 evenly spread times over 17 bin widths
  EXPECT_EQ(h.counts.front(), 0.0);
  EXPECT_EQ(h.counts.back(), 0.0);
  // Times spread like an exponential's keep the axis from 0.
  const Histogram wide = residence_histogram({10.0, 250.0, 40.0, 700.0}, 20);
  EXPECT_EQ(wide.lo, 0.0);
  EXPECT_EQ(wide.hi, 700.0);
  // All equal: one bar, inside the range.
  const Histogram same = residence_histogram({5.0, 5.0, 5.0}, 10);
  EXPECT_LT(same.lo, 5.0);
  EXPECT_GT(same.hi, 5.0);
  double n = 0.0;
  for (double c : same.counts) n += c;
  EXPECT_EQ(n, 3.0);
}

}  // namespace
}  // namespace gran
