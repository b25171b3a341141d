// The small record a parameter sweep keeps of each run (gransim sweep's
// points.csv): the left fraction of the heavy and the light species (mean
// and standard deviation), the regime label of core/analysis/regime.h with
// its switch count, and the species' temperatures. A pure function of the
// run's samples and final observables, so the same run gives the same bits
// on any thread, rank or machine.
//
// "Heavy" is the species of the largest mass (the last one on a tie),
// "light" the one of the smallest (the first on a tie). The fractions are
// taken over the samples the regime analyses: the first `discard` fraction
// (SeriesRegimeOptions, 10 %) is the transient and is dropped. The standard
// deviation is the population one (divided by n).
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "core/analysis/occupation_series.h"
#include "core/analysis/regime.h"
#include "core/edmd/config.h"
#include "core/edmd/observables.h"

namespace gran {

struct SweepRecord {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::size_t samples = 0;  ///< samples of the run (before the discard)
  /// NaN unless the run has two compartments and at least one analysed sample.
  double heavy_left_mean = kNaN, heavy_left_sd = kNaN;
  double light_left_mean = kNaN, light_left_sd = kNaN;
  std::string regime;        ///< to_string(RegimeLabel), "" when not computable
  std::string regime_error;  ///< why not (too few samples, one compartment, ...)
  double regime_confidence = kNaN;
  int switches = -1;  ///< of the heavy species' hardened signal; -1 without a regime
  /// Per species (config order), time-averaged <m v^2/2>, erg.
  std::vector<double> temperature;
};

/// The record of one run of `config`: its samples and its final observables.
/// Never throws for a series the regime cannot classify (regime_error says why);
/// a cancelled or late task (core/util/task.h) stops it with TaskStopped.
SweepRecord sweep_record(const SimConfig& config, const std::vector<OccupationSample>& samples,
                         const Observables& observables);

}  // namespace gran
