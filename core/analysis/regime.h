// The regime of an occupation time series, with the same labels for the
// event-driven runs and the mean-field solutions:
//   symmetric    populations fluctuate about equal shares (unimodal at 0),
//   bistable     the population switches between two sides, dwelling in each,
//                stochastically (no spectral peak),
//   asymmetric   one side holds the majority for the whole analysed stretch,
//   oscillating  the populations swing back and forth periodically.
//
// Features, computed after discarding the first `discard` fraction of the
// samples (the transient), on x(t) = (n_left - n_right)/(n_left + n_right) of
// one species (by default the heaviest, the last index):
//   m, s      mean and standard deviation of x;
//   q         the fraction of samples decided in the sense of core/analysis/residence.h
//             (|x| >= 2 threshold - 1, i.e. >= threshold of the grains on one
//             side);
//   k         the number of switches of the hardened (hysteresis) signal;
//   rho       the spectral peak ratio: the largest 3-bin running mean of the
//             Welch PSD of x (segments of n/segments samples, Hann, 50 %
//             overlap) over the bins k >= 5 (at least 5 periods per
//             segment), divided by the low-frequency plateau a = mean PSD of
//             bins 1..3. A random telegraph signal (Lorentzian), with or
//             without white noise, has a non-increasing spectrum, so rho stays
//             near or below 1 up to the estimation noise (white binomial
//             noise gives rho of 2 to 5 with 4 segments); a periodic signal
//             puts a peak far above the plateau of any Lorentzian matching the
//             lowest frequencies.
//   rho_1     the same with a single segment (the whole analysed stretch):
//             finer frequencies, so 5 periods in the series suffice, but each
//             bin fluctuates by 100 % (white noise gives rho_1 up to ~75 and
//             a telegraph signal up to ~130 over 100 seeds), so
//             its bar is far higher.
// Rules, first match wins:
//   1. oscillating  if s >= amplitude_min and (rho >= peak_ratio_min or
//                   rho_1 >= peak_ratio_whole_min);
//   2. if q >= decided_min:
//      a. oscillating when k >= 1, s >= amplitude_min and there are at least
//         regular_min_times complete residence times with a coefficient of
//         variation below regular_cv_max (a limit cycle switches regularly,
//         cv ~ 0; exponential residence times have cv = 1): this catches
//         cycles with too few periods for rule 1;
//      b. bistable when k >= 1, asymmetric when k = 0;
//   3. asymmetric   if |m| >= mean_min and |m| >= 2 s (0 lies outside the
//                   bulk of the distribution of x);
//   4. symmetric    otherwise.
// Confidence. Each rule's deciding inequalities are turned into margins
// M >= 1 (by how much a criterion is passed, as a ratio: the larger of
// rho/peak_ratio_min and rho_1/peak_ratio_whole_min,
// s/amplitude_min, |m|/mean_min, |m|/(2 s), and for q >= decided_min the
// ratio of the distances to 1, (1 - decided_min)/(1 - q), and their inverses
// for the criteria that must fail); c(M) = M^2/(1 + M^2)
// is 0.5 at the boundary, 0.9 at M = 3; the confidence is the smallest c over
// the criteria that decided the label (for bistable also c(k) = 1 - 2^-k, so
// one switch gives 0.5; for rule 2a the margin regular_cv_max/cv and
// 1 - 2^-(d - regular_min_times + 2)).
//
// The labels print as the strings of gran::Regime (core/meanfield/mean_field_analysis.h,
// the mean-field model's own classifier of its limit sets, which has no
// "bistable"), so both can be set side by side on one R axis.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "core/analysis/occupation_series.h"

namespace gran {

enum class RegimeLabel { kSymmetric, kBistable, kAsymmetric, kOscillating };
/// "symmetric", "bistable", "asymmetric", "oscillating".
const char* to_string(RegimeLabel regime);

struct SeriesRegimeOptions {
  double threshold = 0.8;                ///< hardening threshold, in (0.5, 1]
  double discard = 0.1;                  ///< leading fraction of samples dropped, in [0, 1)
  int segments = 4;                      ///< Welch segment = analysed samples / segments, >= 1
  double peak_ratio_min = 10.0;          ///< rule 1, Welch spectrum
  double peak_ratio_whole_min = 1000.0;  ///< rule 1, periodogram of the whole stretch
  double amplitude_min = 0.01;           ///< rule 1: minimum std of x
  double decided_min = 0.5;              ///< rule 2: minimum decided fraction q
  int regular_min_times =
      5;  ///< rule 2a: least complete residence times (exponential ones: P(cv < 0.25) = 0.5 %)
  double regular_cv_max = 0.25;  ///< rule 2a: largest cv of regular switching
  double mean_min = 0.05;        ///< rule 3: minimum |mean x|
};

struct SeriesRegime {
  RegimeLabel regime = RegimeLabel::kSymmetric;
  double confidence = 0.0;        ///< in [0, 1]
  std::string reason;             ///< the rule that decided, with its numbers
  std::size_t samples = 0;        ///< samples analysed (after the discard)
  double mean = 0.0;              ///< m
  double std_dev = 0.0;           ///< s
  double decided_fraction = 0.0;  ///< q
  int switches = 0;               ///< k
  double residence_cv = 0.0;      ///< cv of the complete residence times (NaN if < 2)
  /// ML mean residence time (fit_exponential, the last stay right-censored)
  /// over the analysed stretch, on the series' clock; NaN without a switch.
  double residence_mean = 0.0;
  double peak_ratio = 0.0;        ///< rho (0 when not computable)
  double peak_ratio_whole = 0.0;  ///< rho_1, one segment (the whole stretch)
  double peak_frequency = 0.0;    ///< frequency of the largest ratio, per time unit of t
};

/// Classifies f(t) (fraction of one species in the left compartment).
/// Throws std::invalid_argument on bad options or fewer than 32 analysed samples.
SeriesRegime classify_regime(const std::vector<double>& t, const std::vector<double>& fraction_left,
                             const SeriesRegimeOptions& options = {});

/// Classifies species mu (-1: the last species) of a two-compartment series.
SeriesRegime classify_regime(const OccupationSeries& series, int mu = -1,
                             const SeriesRegimeOptions& options = {}, bool use_cycles = false);

/// c(M) = M^2/(1 + M^2) for M >= 0.
double margin_confidence(double margin);

}  // namespace gran
