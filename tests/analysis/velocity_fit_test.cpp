// The rescaled v_x histogram and the fit of A/(exp(b|u|^l) + exp(-b|u|^l)):
// moments against closed forms, and known parameters recovered from samples
// drawn from the law.
#include "core/analysis/velocity_fit.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

namespace gran {
namespace {

TEST(VelocityLaw, MomentsMatchClosedFormsAtLambdaOne) {
  // int dx/cosh(x) over R = pi and int x^2/cosh(x) over R = pi^3/4, so with
  // 1/(2 cosh(beta u)): norm = pi/(2 beta), second = pi^3/(8 beta^3).
  const double beta = 1.7;
  const LawMoments m = velocity_law_moments(beta, 1.0);
  EXPECT_NEAR(m.norm, std::numbers::pi / (2 * beta), 1e-8);
  EXPECT_NEAR(m.second, std::pow(std::numbers::pi, 3) / (8 * std::pow(beta, 3)), 1e-8);
  // lambda = 2: int du / (2 cosh(u^2)) over R = 2 * int_0^inf ... ; check the
  // scaling law norm(beta) = beta^(-1/lambda) norm(1) instead of a table.
  const LawMoments a = velocity_law_moments(1.0, 2.0), b = velocity_law_moments(4.0, 2.0);
  EXPECT_NEAR(b.norm, a.norm / 2.0, 1e-9);
  EXPECT_NEAR(b.second, a.second / 8.0, 1e-9);
}

// The unit-variance, normalised law for a given lambda: second/norm scales as
// beta^(-2/lambda), so beta = (second(1)/norm(1))^(lambda/2), A = 1/norm(beta).
VelocityLaw unit_law(double lambda) {
  const LawMoments one = velocity_law_moments(1.0, lambda);
  VelocityLaw law;
  law.lambda = lambda;
  law.beta = std::pow(one.second / one.norm, lambda / 2);
  law.A = 1.0 / velocity_law_moments(law.beta, lambda).norm;
  return law;
}

std::vector<double> draw(const VelocityLaw& law, std::size_t n, std::uint64_t seed) {
  // Rejection from the uniform density on [-12, 12] under the bound A/2 =
  // f(0); the mass beyond |u| = 12 is below e^-(beta 12^lambda) ~ 1e-12.
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-12.0, 12.0), y(0.0, law.A / 2);
  std::vector<double> out;
  out.reserve(n);
  while (out.size() < n) {
    const double x = u(rng);
    if (y(rng) < law(x)) out.push_back(x);
  }
  return out;
}

TEST(VelocityFit, RecoversKnownParametersFromSamples) {
  // lambda = 1.14 (the paper's "full" value) with A, beta fixed by unit
  // norm and variance. 2e5 samples scaled by 33 (a velocity unit), rescaled
  // by their own rms, 80 bins on [-6, 6]. Each fitted parameter must lie
  // within 4 of its standard errors (from the covariance), plus 0.5 % for
  // the rms estimated from the same samples (its relative error is
  // sqrt(var(u^2))/(2 sqrt(n)) ~ 0.2 %, and it shifts beta by ~ lambda times that).
  const VelocityLaw truth = unit_law(1.14);
  ASSERT_NEAR(truth.A, 0.89, 0.05);  // sanity of unit_law, near the paper's A_f = 0.9
  std::vector<double> v = draw(truth, 200000, 42);
  for (double& x : v) x *= 33.0;
  const RescaledDistribution d = rescale_samples(v, 80, 6.0);
  EXPECT_NEAR(d.v_rms, 33.0, 0.01 * 33.0);
  const VelocityFit fit = fit_velocity_law(d, VelocityLaw{1.0, 1.0, 1.0});
  EXPECT_TRUE(fit.converged) << fit.status;
  EXPECT_NEAR(fit.law.A, truth.A, 4 * fit.A_err + 0.005 * truth.A);
  EXPECT_NEAR(fit.law.beta, truth.beta, 4 * fit.beta_err + 0.005 * truth.beta);
  EXPECT_NEAR(fit.law.lambda, truth.lambda, 4 * fit.lambda_err + 0.005 * truth.lambda);
  // The errors are those of a real measurement (not zero, not huge).
  EXPECT_GT(fit.lambda_err, 1e-4);
  EXPECT_LT(fit.lambda_err, 0.05);
  // Poisson weights: chi2 per degree of freedom near 1 (sd sqrt(2/dof) ~ 0.17).
  EXPECT_NEAR(fit.chi2 / fit.dof, 1.0, 0.6);
}

TEST(VelocityFit, DistinguishesAGaussianFromTheLaw) {
  // A Gaussian is not of this family; the fit of a Gaussian sample gives
  // lambda well above 1.5 (the law tends to a Gaussian shape as lambda -> 2).
  std::mt19937_64 rng(8);
  std::normal_distribution<double> g(0.0, 10.0);
  std::vector<double> v(100000);
  for (double& x : v) x = g(rng);
  const VelocityFit fit = fit_velocity_law(rescale_samples(v, 60, 5.0));
  EXPECT_GT(fit.law.lambda, 1.5);
}

TEST(VelocityFit, HistogramInputRescalesLikeSamples) {
  // The same data as raw samples and as a raw histogram of v on [-60, 60):
  // the rms from bin centres differs by the bin-width effect w^2/12 only.
  std::vector<double> v = draw(unit_law(1.3), 50000, 3);
  for (double& x : v) x *= 10.0;
  Histogram h;
  h.lo = -60.0;
  h.hi = 60.0;
  h.counts.assign(120, 0.0);
  for (double x : v)
    if (x >= -60.0 && x < 60.0) h.counts[static_cast<int>(x + 60.0)] += 1.0;
  const RescaledDistribution a = rescale_samples(v), b = rescale_histogram(h);
  EXPECT_NEAR(b.v_rms, a.v_rms, 0.01 * a.v_rms);
  double norm = 0.0;
  for (double y : b.density) norm += y * b.du;
  EXPECT_NEAR(norm, 1.0, 1e-3);  // only samples beyond |v| = 60 are missing
}

TEST(VelocityFit, RejectsBadInput) {
  EXPECT_THROW(rescale_samples({1.0}), std::invalid_argument);
  EXPECT_THROW(rescale_samples({0.0, 0.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(rescale_samples({1.0, NAN}), std::invalid_argument);
  EXPECT_THROW(fit_velocity_law(rescale_samples({1.0, -1.0, 2.0})), std::invalid_argument);
}

// --- Blocked errors -------------------------------------------------------

/// A histogram on [-6, 6) with 60 bins of `n` samples of the law.
Histogram block_of(const VelocityLaw& law, std::size_t n, std::uint64_t seed) {
  Histogram h;
  h.lo = -6.0;
  h.hi = 6.0;
  h.counts.assign(60, 0.0);
  for (double x : draw(law, n, seed)) {
    if (x < -6.0) {
      h.underflow += 1.0;
    } else if (x >= 6.0) {
      h.overflow += 1.0;
    } else {
      h.counts[static_cast<int>((x + 6.0) * 5.0)] += 1.0;
    }
  }
  return h;
}

Histogram total_of(const std::vector<Histogram>& blocks) {
  Histogram t = blocks.front();
  for (std::size_t k = 1; k < blocks.size(); ++k) {
    for (std::size_t b = 0; b < t.counts.size(); ++b) t.counts[b] += blocks[k].counts[b];
    t.underflow += blocks[k].underflow;
    t.overflow += blocks[k].overflow;
  }
  return t;
}

VelocityFit fit_of(const Histogram& h) {
  return fit_velocity_law(rescale_histogram(h, h.underflow + h.overflow));
}

TEST(BlockedErrors, MatchThePoissonErrorsWhenBlocksAreIndependent) {
  // 16 blocks of independent samples: no correlation, so the jackknife
  // estimates the same error as the covariance of the Poisson fit. An error
  // from K = 16 blocks has a relative uncertainty of 1/sqrt(2 (K - 1)) =
  // 0.18, and the merged level (8 blocks) 0.27: a ratio within [0.5, 1.8]
  // is about three of those standard deviations.
  const VelocityLaw law = unit_law(1.14);
  std::vector<Histogram> blocks;
  for (std::uint64_t k = 0; k < 16; ++k) blocks.push_back(block_of(law, 20000, 100 + k));
  const VelocityFit poisson = fit_of(total_of(blocks));
  const BlockedErrors b = blocked_fit_errors(blocks, 64.0);
  ASSERT_EQ(b.levels.size(), 2u);  // 16 blocks, then 8 of twice the length
  EXPECT_EQ(b.levels[0].blocks, 16);
  EXPECT_EQ(b.levels[1].blocks, 8);
  EXPECT_EQ(b.levels[1].looks_per_block, 128.0);
  EXPECT_GT(b.lambda_err / poisson.lambda_err, 0.5);
  EXPECT_LT(b.lambda_err / poisson.lambda_err, 1.8);
  EXPECT_GT(b.beta_err / poisson.beta_err, 0.5);
  EXPECT_LT(b.beta_err / poisson.beta_err, 1.8);
  EXPECT_TRUE(b.plateau);
}

TEST(BlockedErrors, SeeTheScatterOfSlowlyChangingStatesThatPoissonErrorsMiss) {
  // A compartment that is full for a while, then empty: the law's lambda
  // switches between 1.0 and 1.3 every 4 blocks (a persistence of 4 block
  // lengths). Each block holds 50000 samples, so the Poisson error of the
  // total is tiny, while the fitted lambda of the whole depends on how many
  // blocks of each state the run saw. The merged level (blocks of 8, two
  // per state period) sees more of it than the finest (blocks of 1, which
  // are correlated 4 by 4): the error grows with the block length, as
  // blocking predicts, and stands far above the Poisson error.
  std::vector<Histogram> blocks;
  for (std::uint64_t k = 0; k < 32; ++k) {
    const double lambda = ((k / 4) % 2 == 0 && k != 28) ? 1.0 : 1.3;  // 15 vs 17 blocks
    blocks.push_back(block_of(unit_law(lambda), 50000, 300 + k));
  }
  const VelocityFit poisson = fit_of(total_of(blocks));
  const BlockedErrors b = blocked_fit_errors(blocks, 1.0);
  ASSERT_EQ(b.levels.size(), 3u);  // 32, 16, 8 blocks
  EXPECT_GT(b.lambda_err, 5.0 * poisson.lambda_err);
  EXPECT_GT(b.levels.back().lambda_err, b.levels.front().lambda_err);
}

TEST(BlockedErrors, NeedEnoughBlocks) {
  const VelocityLaw law = unit_law(1.14);
  std::vector<Histogram> blocks;
  for (std::uint64_t k = 0; k < 7; ++k) blocks.push_back(block_of(law, 2000, k));
  EXPECT_THROW(blocked_fit_errors(blocks, 1.0), std::invalid_argument);
  // Blocks of different binning are refused, not summed.
  blocks.push_back(block_of(law, 2000, 7));
  blocks.back().counts.pop_back();
  EXPECT_THROW(blocked_fit_errors(blocks, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace gran
