// An occupation time series as plain data: per sample the time and the
// number of grains of each species in each compartment. Counts are real so
// that the same struct carries the event-driven counts (integers) and the
// mean-field occupations n_{a,mu}(t). The analyses (residence, spectrum,
// regime) are pure functions of it.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "core/edmd/sample.h"

namespace gran {

struct OccupationSeries {
  int compartments = 2;
  int species = 2;
  std::vector<double> t;      ///< sample times, strictly increasing, the series' own unit
  std::vector<double> cycle;  ///< driving periods at each sample, or empty when unknown
  /// counts[i * compartments * species + a * species + mu]: species mu in compartment a.
  std::vector<double> counts;

  std::size_t size() const { return t.size(); }
  double count(std::size_t i, int a, int mu) const {
    return counts[(i * compartments + a) * species + mu];
  }
  /// Appends one sample; `row` holds compartments * species counts, compartment-major.
  void append(double time, const std::vector<double>& row, double cycle_value = -1.0);
};

/// The series of the engine's samples (t in s, cycles kept). Throws
/// std::invalid_argument when the samples disagree on the shape.
OccupationSeries series_from_samples(const std::vector<OccupationSample>& samples);

/// The rule of every series analysis (residence, spectrum, regime; the
/// sessions' and gransim analyze's alike): left and right, i.e. two
/// compartments. "" when `compartments` is 2, else what is wrong.
std::string two_compartments_problem(const std::string& analysis, int compartments);

/// Fraction of species mu in compartment 0 (the left one) at each sample:
/// n_0 / sum_a n_a. Throws when a sample holds no grain of mu.
std::vector<double> left_fraction(const OccupationSeries& series, int mu);

/// The series' clock: t, or the cycle count when use_cycles (throws when the
/// series has no cycles).
std::vector<double> series_clock(const OccupationSeries& series, bool use_cycles);

/// Throws std::invalid_argument unless the shape is consistent, t is strictly
/// increasing and finite, and every count is finite and >= 0.
void check_series(const OccupationSeries& series);

}  // namespace gran
