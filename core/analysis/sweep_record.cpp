#include "core/analysis/sweep_record.h"

#include <cmath>
#include <exception>

#include "core/util/task.h"

namespace gran {

namespace {

struct MeanSd {
  double mean = SweepRecord::kNaN, sd = SweepRecord::kNaN;
};

// Mean and population standard deviation of x[from..], two passes (no
// cancellation of large sums).
MeanSd mean_sd(const std::vector<double>& x, std::size_t from) {
  MeanSd r;
  if (from >= x.size()) return r;
  const double n = static_cast<double>(x.size() - from);
  double s = 0.0;
  for (std::size_t i = from; i < x.size(); ++i) s += x[i];
  r.mean = s / n;
  double s2 = 0.0;
  for (std::size_t i = from; i < x.size(); ++i) s2 += (x[i] - r.mean) * (x[i] - r.mean);
  r.sd = std::sqrt(s2 / n);
  return r;
}

}  // namespace

SweepRecord sweep_record(const SimConfig& config, const std::vector<OccupationSample>& samples,
                         const Observables& observables) {
  SweepRecord r;
  r.samples = samples.size();
  r.temperature = observables.temperature;
  int heavy = 0, light = 0;
  for (std::size_t mu = 0; mu < config.species.size(); ++mu) {
    const int m = static_cast<int>(mu);
    if (config.species[mu].mass >= config.species[static_cast<std::size_t>(heavy)].mass) heavy = m;
    if (config.species[mu].mass < config.species[static_cast<std::size_t>(light)].mass) light = m;
  }
  if (config.compartments != 2) {
    r.regime_error = "the run has " + std::to_string(config.compartments) +
                     " compartments; left fractions and the regime need 2";
    return r;
  }
  try {
    const OccupationSeries series = series_from_samples(samples);
    const SeriesRegimeOptions options;
    // The regime's own discard: floor(discard * n) leading samples.
    const auto from = static_cast<std::size_t>(options.discard * static_cast<double>(series.size()));
    const MeanSd h = mean_sd(left_fraction(series, heavy), from);
    const MeanSd l = mean_sd(left_fraction(series, light), from);
    r.heavy_left_mean = h.mean;
    r.heavy_left_sd = h.sd;
    r.light_left_mean = l.mean;
    r.light_left_sd = l.sd;
    const SeriesRegime g =
        classify_regime(series, heavy, options, config.drive.frequency > 0.0 && !series.cycle.empty());
    r.regime = to_string(g.regime);
    r.regime_confidence = g.confidence;
    r.switches = g.switches;
  } catch (const TaskStopped&) {
    throw;  // a cancelled or late task is not a regime that failed
  } catch (const std::exception& e) {
    r.regime_error = e.what();
  }
  return r;
}

}  // namespace gran
