#include "core/analysis/spectrum.h"

#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

// FFTW, not Eigen's default kissfft: kissfft is O(n^2) on lengths with large
// prime factors (a regime analysis of 65,524 samples took 49 s, of 695,900
// more than 37 minutes); FFTW is O(n log n) for every length.
#define EIGEN_FFTW_DEFAULT
#include <fftw3.h>
#include <unsupported/Eigen/FFT>

#include "core/util/task.h"

namespace gran {

const char* to_string(Window window) {
  switch (window) {
    case Window::kHann: return "hann";
    case Window::kRectangular: return "rectangular";
  }
  return "?";
}

namespace {

// FFTW's planner is not reentrant; spectra are computed on several threads
// (gransim reproduce, the server's analyses). Once, before the first plan.
void make_fftw_thread_safe() {
  static const bool done = [] {
    fftw_make_planner_thread_safe();
    return true;
  }();
  (void)done;
}

}  // namespace

Spectrum welch_psd(const std::vector<double>& x, double dt, const WelchOptions& options) {
  make_fftw_thread_safe();
  const std::size_t n = x.size();
  if (n < 8)
    throw std::invalid_argument("spectrum: the series has " + std::to_string(n) +
                                " samples, at least 8 are needed");
  if (!(dt > 0.0) || !std::isfinite(dt))
    throw std::invalid_argument("spectrum: dt = " + std::to_string(dt) + ", must be > 0");
  if (!(options.overlap >= 0.0 && options.overlap < 1.0))
    throw std::invalid_argument("spectrum: overlap = " + std::to_string(options.overlap) +
                                ", must be in [0, 1)");
  std::size_t L = options.segment;
  if (L == 0) {
    L = 16;
    while (2 * L <= n / 8) L *= 2;
    if (L > n) L = n;
  }
  if (L < 8 || L > n)
    throw std::invalid_argument("spectrum: segment = " + std::to_string(L) + ", must be in [8, " +
                                std::to_string(n) + "] (the series length)");
  std::size_t step = L - static_cast<std::size_t>(std::lround(options.overlap * L));
  if (step < 1) step = 1;

  std::vector<double> w(L, 1.0);
  if (options.window == Window::kHann) {
    // Periodic Hann window (the DFT-even form): w_j = sin^2(pi j / L).
    for (std::size_t j = 0; j < L; ++j) {
      const double s = std::sin(std::numbers::pi * static_cast<double>(j) / L);
      w[j] = s * s;
    }
  }
  double U = 0.0;
  for (double v : w) U += v * v;

  Spectrum out;
  out.segment = L;
  out.df = 1.0 / (L * dt);
  const std::size_t K = L / 2 + 1;
  out.f.resize(K);
  out.psd.assign(K, 0.0);
  for (std::size_t k = 0; k < K; ++k) out.f[k] = k * out.df;

  Eigen::FFT<double> fft;
  fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
  std::vector<double> seg(L);
  std::vector<std::complex<double>> X;
  for (std::size_t start = 0; start + L <= n; start += step) {
    if ((out.segments & 63) == 0) task_checkpoint(static_cast<double>(start) / n);
    double mean = 0.0;
    if (options.remove_mean) {
      for (std::size_t j = 0; j < L; ++j) mean += x[start + j];
      mean /= L;
    }
    for (std::size_t j = 0; j < L; ++j) seg[j] = (x[start + j] - mean) * w[j];
    fft.fwd(X, seg);
    for (std::size_t k = 0; k < K; ++k) {
      const double c = (k == 0 || (L % 2 == 0 && k == L / 2)) ? 1.0 : 2.0;
      out.psd[k] += c * dt * std::norm(X[k]) / U;
    }
    ++out.segments;
  }
  for (double& p : out.psd) p /= out.segments;
  return out;
}

double total_power(const Spectrum& s) {
  double sum = 0.0;
  for (double p : s.psd) sum += p;
  return sum * s.df;
}

double uniform_step(const std::vector<double>& t) {
  if (t.size() < 2) throw std::invalid_argument("series: fewer than 2 samples, no time step");
  const double dt = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
  if (!(dt > 0.0)) throw std::invalid_argument("series: t does not increase");
  for (std::size_t i = 1; i < t.size(); ++i) {
    const double step = t[i] - t[i - 1];
    if (std::fabs(step - dt) > 1e-6 * dt)
      throw std::invalid_argument("series: the spectrum needs uniform sampling, but the step " +
                                  std::to_string(step) + " before sample " + std::to_string(i) +
                                  " differs from the mean step " + std::to_string(dt));
  }
  return dt;
}

std::vector<double> synthetic_dichotomic(std::size_t n, double dt, double theta, double low,
                                         double high, std::uint64_t seed) {
  if (!(dt > 0.0))
    throw std::invalid_argument("synthetic: dt = " + std::to_string(dt) + ", must be > 0");
  if (!(theta > 0.0))
    throw std::invalid_argument("synthetic: mean residence = " + std::to_string(theta) +
                                ", must be > 0");
  std::mt19937_64 rng(seed);
  // Uniform in (0, 1]: 53 random bits, never 0, so -log(u) is finite.
  auto uniform = [&rng]() { return (static_cast<double>(rng() >> 11) + 1.0) * 0x1.0p-53; };
  bool up = (rng() >> 63) != 0;
  double next = -theta * std::log(uniform());
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = i * dt;
    while (next <= t) {
      up = !up;
      next += -theta * std::log(uniform());
    }
    x[i] = up ? high : low;
  }
  return x;
}

double telegraph_lorentzian(double f, double delta, double theta) {
  const double tc = 0.5 * theta;
  const double a = 2.0 * std::numbers::pi * f * tc;
  return delta * delta * tc / (1.0 + a * a);
}

double telegraph_sampled_psd(double f, double delta, double theta, double dt) {
  const double rho = std::exp(-2.0 * dt / theta);
  const double c = std::cos(2.0 * std::numbers::pi * f * dt);
  return 2.0 * dt * 0.25 * delta * delta * (1.0 - rho * rho) / (1.0 - 2.0 * rho * c + rho * rho);
}

}  // namespace gran
