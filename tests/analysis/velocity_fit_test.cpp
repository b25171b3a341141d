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

}  // namespace
}  // namespace gran
