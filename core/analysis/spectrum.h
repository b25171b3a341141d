// Power spectra of occupation signals (Section V, inset of figresidence).
//
// Welch estimate, one-sided power spectral density. The series x_j, sampled
// every dt, is cut into segments of L samples starting every L - overlap*L
// samples; each segment has its mean removed (option), is multiplied by the
// window w_j and transformed, X_k = sum_j w_j x_j exp(-2 pi i j k / L), with
// Eigen's FFT (kissfft). With U = sum_j w_j^2 the one-sided PSD at
// f_k = k/(L dt), k = 0..L/2, is
//   P_k = c_k dt |X_k|^2 / U,  c_k = 1 at k = 0 and k = L/2, else 2,
// averaged over the segments. Units: x^2 per unit frequency (frequency in
// cycles per time unit of dt, not rad). Parseval: sum_k P_k df with
// df = 1/(L dt) equals the mean of (w_j x_j)^2 / mean(w_j^2) over a segment,
// i.e. exactly (1/L) sum x_j^2 for the rectangular window; sum P df is the
// variance of x when the mean is removed.
//
// Random telegraph signal. A signal jumping between two levels a distance
// Delta apart, staying in each for exponential times of mean theta (switch
// rate 1/theta), has the autocovariance (Delta/2)^2 exp(-2|s|/theta), i.e. the
// correlation time tau_c = theta/2, and the one-sided PSD in the convention
// above
//   S(f) = Delta^2 tau_c / (1 + (2 pi f tau_c)^2)
// (the two-sided density (Delta/2)^2 2 tau_c/(1 + (2 pi f tau_c)^2), doubled);
// int_0^inf S df = Delta^2/4, the variance. Sampled every dt the sequence has
// the covariance (Delta/2)^2 rho^|k|, rho = exp(-2 dt/theta), whose exact
// one-sided PSD is
//   S_dt(f) = 2 dt (Delta/2)^2 (1 - rho^2) / (1 - 2 rho cos(2 pi f dt) + rho^2),
// which tends to S(f) as dt -> 0 (the difference is aliasing near f = 1/(2dt)).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace gran {

enum class Window { kHann, kRectangular };
const char* to_string(Window window);

struct WelchOptions {
  /// Samples per segment; 0 picks the largest power of two <= n/8 (at least
  /// 16, at most n).
  std::size_t segment = 0;
  double overlap = 0.5;  ///< fraction of a segment shared by neighbours, in [0, 1)
  Window window = Window::kHann;
  bool remove_mean = true;  ///< subtract each segment's mean before the window
};

struct Spectrum {
  std::vector<double> f;    ///< k/(L dt), k = 0..L/2
  std::vector<double> psd;  ///< one-sided PSD, x^2 per unit frequency
  double df = 0.0;
  std::size_t segment = 0;  ///< L
  int segments = 0;         ///< number of segments averaged
};

/// Welch PSD of x sampled every dt > 0. Throws std::invalid_argument when
/// x has fewer than 8 samples, the segment is out of [8, n] or the overlap
/// is out of [0, 1).
Spectrum welch_psd(const std::vector<double>& x, double dt, const WelchOptions& options = {});

/// sum_k psd_k df: the power of the signal (Parseval).
double total_power(const Spectrum& spectrum);

/// The sampling step of t when it is uniform to a relative 1e-6 (else throws
/// std::invalid_argument naming the first bad step).
double uniform_step(const std::vector<double>& t);

/// n samples every dt of a dichotomic signal with levels low and high and
/// exponential residence times of mean theta in each level; the initial level
/// is random (stationary start). Deterministic for a seed (own generator
/// arithmetic, no std:: distributions).
std::vector<double> synthetic_dichotomic(std::size_t n, double dt, double theta, double low,
                                         double high, std::uint64_t seed);

/// S(f) of the random telegraph signal above (jump Delta, mean residence theta).
double telegraph_lorentzian(double f, double delta, double theta);

/// S_dt(f): the same signal sampled every dt (exact for the sampled sequence).
double telegraph_sampled_psd(double f, double delta, double theta, double dt);

}  // namespace gran
