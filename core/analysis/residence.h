// Residence times of the hardened occupation signal (Section V, figresidence).
//
// Hardening. With f(t) the fraction of the heavy grains in the left
// compartment and a threshold q in (1/2, 1] (the paper: q = 0.8), a sample is
//   left       if f >= q,
//   right      if 1 - f >= q,
//   undecided  otherwise.
// Undecided stretches are resolved by hysteresis (a Schmitt trigger): the
// hardened state keeps the last decided side until the other side reaches the
// threshold, so a switch happens at the first sample where the other side
// holds at least q of the heavy grains, and fluctuations that dip below q
// without reaching the other side are not switches. Samples before the first
// decided one stay undecided and are not part of any residence interval.
//
// Residence intervals run from one switch to the next (both at sample times,
// so every duration is exact in units of the sampling). The first interval
// starts at the first decided sample, not at a switch: its true start is
// unknown (left-censored) and it may contain the initial transient. The last
// interval is cut by the end of the series (right-censored).
//
// Exponential fit (maximum likelihood). Residence times tau_i ~ Exp(theta).
// - kLastRightCensored (default): the first interval is dropped; the process
//   is observed from the first switch s_1 to the end t_end, with d complete
//   intervals and the last one right-censored. The likelihood
//   theta^-d exp(-S/theta), S = t_end - s_1 (complete times plus the censored
//   one), gives theta_hat = S/d. The number of switches in an exposure S is
//   Poisson(S/theta), so the exact (conservative, Garwood) interval at
//   confidence 1 - a is
//     [2S / chi2_{1-a/2}(2d + 2), 2S / chi2_{a/2}(2d)]   (upper = inf if d = 0).
// - kDropCensored: only the d complete intervals, sum S; 2S/theta ~ chi2(2d)
//   exactly, so the interval is [2S / chi2_{1-a/2}(2d), 2S / chi2_{a/2}(2d)].
// The standard error quoted is theta_hat / sqrt(d) (the Fisher information).
#pragma once

#include <cstddef>
#include <vector>

#include "core/edmd/observables.h"
#include "core/analysis/occupation_series.h"

namespace gran {

enum class Side : signed char { kUndecided = 0, kLeft = 1, kRight = 2 };
const char* to_string(Side side);

struct HardenedSignal {
  std::vector<double> t;
  std::vector<Side> instant;      ///< the rule above at each sample, without hysteresis
  std::vector<Side> state;        ///< with hysteresis: undecided only before the first decision
  std::size_t first_decided = 0;  ///< index of the first decided sample (size() if none)
};

/// Hardens f(t) (fraction in the left compartment, each in [0, 1]) with the
/// threshold q in (0.5, 1]. Throws std::invalid_argument on bad input.
HardenedSignal harden(const std::vector<double>& t, const std::vector<double>& fraction_left,
                      double threshold);

/// Hardens species mu of a two-compartment series on the given clock,
/// after dropping the leading `discard` fraction of its samples (in [0, 1):
/// the first floor(discard * n), as classify_regime() drops them, so that
/// both count the same switches).
HardenedSignal harden(const OccupationSeries& series, int mu, double threshold,
                      bool use_cycles = false, double discard = 0.0);

/// The hardened signal as numbers from the first decided sample on: `high`
/// when left, `low` when right (the paper's dichotomic N2(t): N2 and 0).
std::vector<double> hardened_values(const HardenedSignal& signal, double high, double low);

struct ResidenceInterval {
  double start = 0.0;
  double end = 0.0;
  Side side = Side::kUndecided;
  bool censored_start = false;  ///< the first interval: true start unknown
  bool censored_end = false;    ///< the last interval: cut by the end of the series
  double duration() const { return end - start; }
};

/// The residence intervals of a hardened signal, in time order.
std::vector<ResidenceInterval> residence_intervals(const HardenedSignal& signal);

/// Durations of the complete (uncensored) intervals, in time order.
std::vector<double> complete_times(const std::vector<ResidenceInterval>& intervals);

enum class Censoring { kLastRightCensored, kDropCensored };
const char* to_string(Censoring censoring);

struct ExponentialFit {
  Censoring censoring = Censoring::kLastRightCensored;
  int complete = 0;        ///< d, the number of complete residence times
  double exposure = 0.0;   ///< S of the likelihood (see the file comment)
  double mean = 0.0;       ///< theta_hat = S/d; NaN when d = 0
  double std_error = 0.0;  ///< theta_hat / sqrt(d); NaN when d = 0
  double ci_lo = 0.0;      ///< lower confidence bound (0 when S = 0)
  double ci_hi = 0.0;      ///< upper bound; +inf when d = 0
  double confidence = 0.95;
  double sample_mean = 0.0;  ///< plain mean of the complete times (NaN if none)
  double cv = 0.0;  ///< std/mean of the complete times (1 for an exponential; NaN if d < 2)
};

/// Maximum-likelihood exponential fit with its exact interval at the given
/// confidence in (0, 1).
ExponentialFit fit_exponential(const std::vector<ResidenceInterval>& intervals,
                               double confidence = 0.95,
                               Censoring censoring = Censoring::kLastRightCensored);

/// Histogram of times on [0, hi) with `bins` equal bins. hi <= 0 chooses
/// the range from the times: [0, largest] (the largest falls in the last
/// bin), unless the times are nearly equal, i.e. spread over less than a
/// quarter of [0, largest], as a limit cycle's are (the mean field's): then
/// [lo, hi) is fitted around them, an empty bin on each side, so that the
/// histogram shows their spread instead of one bar (lo > 0 says so).
Histogram residence_histogram(const std::vector<double>& times, int bins, double hi = 0.0);

/// Expected counts per bin of `hist` for n times drawn from Exp(mean):
/// n (exp(-a/mean) - exp(-b/mean)) on each bin [a, b).
std::vector<double> exponential_expected_counts(const Histogram& hist, double n, double mean);

}  // namespace gran
