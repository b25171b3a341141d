// The Welch PSD against closed forms: Parseval, a sine, and the random
// telegraph signal (Lorentzian).
#include "core/analysis/spectrum.h"

#include <cmath>
#include <numbers>
#include <random>

#include <fftw3.h>
#include <gtest/gtest.h>

namespace gran {
namespace {

std::vector<double> white_noise(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> x(n);
  for (double& v : x) v = g(rng);
  return x;
}

TEST(Spectrum, ParsevalHoldsExactlyForOneRectangularSegment) {
  const std::vector<double> x = white_noise(1000, 3);  // not a power of two on purpose
  WelchOptions o;
  o.segment = x.size();
  o.window = Window::kRectangular;
  o.remove_mean = false;
  const Spectrum s = welch_psd(x, 0.01, o);
  double ms = 0.0;
  for (double v : x) ms += v * v;
  ms /= x.size();
  EXPECT_NEAR(total_power(s), ms, 1e-12 * ms);
  EXPECT_EQ(s.segments, 1);
  EXPECT_DOUBLE_EQ(s.df, 1.0 / (1000 * 0.01));
}

TEST(Spectrum, WelchHannPowerIsTheVariance) {
  // Unit white noise, 2^16 samples: the power averaged over 255 segments has
  // a relative standard error of about 1/sqrt(2^16) * sqrt(2) ~ 0.6 %; the
  // mean removal takes 1/L = 0.4 %. Tolerance 3 %.
  const std::vector<double> x = white_noise(1 << 16, 4);
  WelchOptions o;
  o.segment = 512;
  const Spectrum s = welch_psd(x, 1.0, o);
  EXPECT_EQ(s.segments, 255);
  EXPECT_NEAR(total_power(s), 1.0, 0.03);
  // White noise of unit variance: flat one-sided PSD 2 dt = 2.
  double mid = 0.0;
  for (std::size_t k = 10; k < 240; ++k) mid += s.psd[k];
  EXPECT_NEAR(mid / 230, 2.0, 0.05);
}

TEST(Spectrum, SineOnABinHasItsPowerAtItsFrequency) {
  // a sin(2 pi f0 t), f0 on bin 37 of L = 1024: the Hann main lobe holds the
  // whole power a^2/2 in bins 36..38, exactly (to rounding).
  const double a = 2.0, dt = 0.5;
  const std::size_t L = 1024;
  const double f0 = 37.0 / (L * dt);
  std::vector<double> x(8 * L);
  for (std::size_t j = 0; j < x.size(); ++j)
    x[j] = a * std::sin(2 * std::numbers::pi * f0 * j * dt);
  WelchOptions o;
  o.segment = L;
  const Spectrum s = welch_psd(x, dt, o);
  std::size_t peak = 0;
  for (std::size_t k = 0; k < s.psd.size(); ++k)
    if (s.psd[k] > s.psd[peak]) peak = k;
  EXPECT_EQ(peak, 37u);
  EXPECT_DOUBLE_EQ(s.f[peak], f0);
  EXPECT_NEAR((s.psd[36] + s.psd[37] + s.psd[38]) * s.df, a * a / 2, 1e-9);
  EXPECT_NEAR(total_power(s), a * a / 2, 1e-9);
}

TEST(Spectrum, SineOffBinKeepsItsPowerNearItsFrequency) {
  // Off-bin (37.3 bins): leakage spreads the power; within +-4 bins the Hann
  // window keeps all but ~1e-4 of it. Tolerance 0.5 %.
  const double a = 1.5, dt = 1.0;
  const std::size_t L = 1024;
  const double f0 = 37.3 / L;
  std::vector<double> x(16 * L);
  for (std::size_t j = 0; j < x.size(); ++j)
    x[j] = a * std::sin(2 * std::numbers::pi * f0 * j + 0.3);
  WelchOptions o;
  o.segment = L;
  const Spectrum s = welch_psd(x, dt, o);
  double near = 0.0;
  for (std::size_t k = 33; k <= 41; ++k) near += s.psd[k];
  EXPECT_NEAR(near * s.df, a * a / 2, 0.005 * a * a / 2);
}

TEST(Spectrum, SampledTelegraphTendsToTheLorentzian) {
  // Closed forms against each other: for f dt << 1 they agree to O((f dt)^2)
  // plus O(dt/theta).
  const double theta = 100.0, delta = 30.0, dt = 0.01;
  for (double f : {0.0, 0.001, 0.01, 0.05}) {
    const double l = telegraph_lorentzian(f, delta, theta);
    EXPECT_NEAR(telegraph_sampled_psd(f, delta, theta, dt), l, 1e-3 * l) << f;
  }
  // int_0^inf S df = Delta^2 / 4 (the variance): with u = 2 pi f tau_c the
  // integral is Delta^2 tau_c / (2 pi tau_c) * pi / 2.
  EXPECT_NEAR(telegraph_lorentzian(0.0, delta, theta), delta * delta * theta / 2, 1e-9);
}

TEST(Spectrum, DichotomicSignalMatchesTheTelegraphSpectrum) {
  // Exponential residence times of mean theta = 40 dt, jump Delta = 30.
  // 2^19 samples, segments of 1024 (1023 with 50 % overlap): each PSD bin
  // has a relative standard error ~ 1/sqrt(~ 1023 * 0.9) ~ 3.3 %, a band of
  // 16 bins (~ 8 independent) ~ 1.2 %, and the realised variance of the
  // signal fluctuates by about sqrt(2 tau_c / T) ~ 1 %. Bands must agree with
  // the exact sampled form within 6 % (4 sd); bands from bin 8 on, where the
  // Hann window's smoothing of the curvature is below 0.5 %.
  const double theta = 40.0, delta = 30.0, dt = 1.0;
  const std::vector<double> x = synthetic_dichotomic(1 << 19, dt, theta, 0.0, delta, 2024);
  WelchOptions o;
  o.segment = 1024;
  const Spectrum s = welch_psd(x, dt, o);
  // Parseval without the mean removal (which takes the variance of the
  // segment means, ~ 2 tau_c/L = 4 %): <x^2> = Delta^2/2 for levels 0 and
  // Delta, to the ~1 % fluctuation of the time spent in each level.
  WelchOptions raw = o;
  raw.remove_mean = false;
  EXPECT_NEAR(total_power(welch_psd(x, dt, raw)), delta * delta / 2, 0.03 * delta * delta / 2);
  for (std::size_t k0 = 8; k0 + 16 <= s.psd.size(); k0 += 16) {
    double got = 0.0, want = 0.0;
    for (std::size_t k = k0; k < k0 + 16; ++k) {
      got += s.psd[k];
      want += telegraph_sampled_psd(s.f[k], delta, theta, dt);
    }
    EXPECT_NEAR(got / want, 1.0, 0.06) << "band from bin " << k0;
  }
  // And the low-frequency plateau against the Lorentzian Delta^2 tau_c.
  double low = 0.0;
  for (std::size_t k = 1; k <= 4; ++k) low += s.psd[k] / telegraph_lorentzian(s.f[k], delta, theta);
  EXPECT_NEAR(low / 4, 1.0, 0.12);  // 4 bins only: ~ 3 % each, plus the window's smoothing
}

TEST(Spectrum, SyntheticSignalIsDeterministicForASeed) {
  EXPECT_EQ(synthetic_dichotomic(1000, 1.0, 10.0, 0, 1, 9),
            synthetic_dichotomic(1000, 1.0, 10.0, 0, 1, 9));
  EXPECT_NE(synthetic_dichotomic(1000, 1.0, 10.0, 0, 1, 9),
            synthetic_dichotomic(1000, 1.0, 10.0, 0, 1, 10));
}

TEST(Spectrum, RejectsBadInput) {
  EXPECT_THROW(welch_psd(std::vector<double>(5, 1.0), 1.0), std::invalid_argument);
  WelchOptions o;
  o.segment = 200;
  EXPECT_THROW(welch_psd(std::vector<double>(100, 1.0), 1.0, o), std::invalid_argument);
  o.segment = 0;
  o.overlap = 1.0;
  EXPECT_THROW(welch_psd(std::vector<double>(100, 1.0), 1.0, o), std::invalid_argument);
  EXPECT_THROW(uniform_step({0.0, 1.0, 2.5, 3.0}), std::invalid_argument);
  EXPECT_DOUBLE_EQ(uniform_step({0.0, 0.5, 1.0, 1.5}), 0.5);
}

// The cost of a spectrum is O(n log n) whatever the length: powers of two,
// primes, and lengths of 90 % of them. kissfft, the FFT before, was O(n^2)
// on lengths with a large prime factor (a regime analysis of 65,524 samples
// took 49 s, of 695,900 over 37 minutes). welch_psd now transforms with
// FFTW, planned as Eigen's FFTW backend plans (real to complex,
// FFTW_ESTIMATE); FFTW counts the floating-point operations of each plan
// (fftw_flops), so the bound is on operations, not on time: at most 40 n
// log2 n for every length (powers of two take about 2.5; an O(n^2) length
// would take n / log2 n, some 4000 at 65,521).
TEST(Spectrum, CostIsNLogNForEveryLength) {
  const std::vector<int> lengths = {32768, 65536, 32749, 65521, 58982, 58963,
                                    65524, 130003, 695900, 117965};
  for (int n : lengths) {
    SCOPED_TRACE(n);
    std::vector<double> in(n, 1.0);
    std::vector<fftw_complex> out(n / 2 + 1);
    fftw_plan plan = fftw_plan_dft_r2c_1d(n, in.data(), out.data(), FFTW_ESTIMATE | FFTW_PRESERVE_INPUT);
    ASSERT_NE(plan, nullptr);
    double add = 0.0, mul = 0.0, fma = 0.0;
    fftw_flops(plan, &add, &mul, &fma);
    fftw_destroy_plan(plan);
    const double ops = add + mul + 2.0 * fma;
    EXPECT_LT(ops, 40.0 * n * std::log2(static_cast<double>(n)));
    // And the spectrum of that length is computed (one segment, Parseval).
    if (n <= 140000) {
      const std::vector<double> x = white_noise(static_cast<std::size_t>(n), static_cast<std::uint64_t>(n));
      WelchOptions o;
      o.segment = static_cast<std::size_t>(n);
      o.window = Window::kRectangular;
      o.remove_mean = false;
      const Spectrum s = welch_psd(x, 1.0, o);
      double sum2 = 0.0;
      for (double v : x) sum2 += v * v;
      EXPECT_NEAR(total_power(s), sum2 / n, 1e-9 * sum2 / n);
    }
  }
}

}  // namespace
}  // namespace gran
