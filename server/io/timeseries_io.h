// Reading occupation time series and velocity samples for `gransim analyze`
// (and the HTTP analyses): experimenters can bring their own counts.
//
// Occupation series, detected by the first non-blank character:
// - '{': NDJSON, one JSON object a line, either gransim run's
//     {"t": .., "cycle": .., "compartments": [{"counts": [n_1, n_2, ..]}, ..], ..}
//   or gransim meanfield's
//     {"t": .., "n": [[n_11, n_12, ..], ..], ..}   (compartment-major)
//   or granserve's ?format=ndjson, flat, the CSV's columns as keys
//     {"seq": .., "t": .., "cycle": .., "left_light": .., "right_heavy": .., ..}
//   Other keys are ignored. One final {"summary": ..} (gransim run) or
//   {"page": ..} (a page of granserve's) line is skipped; a data line after
//   it is an error. All lines must have the same shape and kind.
// - otherwise CSV with a header naming `t` (and optionally `cycle`) and the
//   counts as side_species: granserve's own download
//   (seq,t,cycle,..,left_light,left_heavy,right_light,right_heavy,..), the
//   issue's t,left_1,left_2,right_1,right_2, c0_light.. for other than two
//   compartments, and granserve's older N0_light..; other columns (kinetic
//   energies, temperatures, the drive) are ignored, lines starting with '#'
//   skipped. One sample a line.
// Blank lines are skipped. t must increase strictly; counts must be finite
// and >= 0. Any problem throws SeriesReadError "NAME:LINE: what is wrong".
//
// Velocity input (velocity-fit), by its first non-blank character:
// - a number: one v_x a line (blank lines and lines starting with '#' skipped);
// - '{': either one JSON object, a raw histogram of v_x
//     {"lo": .., "hi": .., "counts": [..], "underflow": .., "overflow": ..}
//   (underflow and overflow optional: counts outside [lo, hi)), or a whole
//   gransim run NDJSON file, whose final {"summary": ..} line holds
//   observables.vx[compartment][species] in that form (histograms.vx in
//   files of a gransim older than the one Observables codec).
#pragma once

#include <istream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/edmd/observables.h"
#include "core/analysis/occupation_series.h"

namespace gran {

/// A malformed input; what() is "NAME:LINE: message", line() the 1-based line.
class SeriesReadError : public std::runtime_error {
 public:
  SeriesReadError(const std::string& name, int line, const std::string& message)
      : std::runtime_error(name + ":" + std::to_string(line) + ": " + message), line_(line) {}
  int line() const { return line_; }

 private:
  int line_;
};

/// Reads an occupation series (NDJSON or CSV, see above); `name` is used in errors.
OccupationSeries read_occupation_series(std::istream& in, const std::string& name = "input");

/// Opens `path` ("-" is stdin) and reads it. Throws std::runtime_error when
/// the file cannot be opened.
OccupationSeries read_occupation_series_file(const std::string& path);

struct VelocityInput {
  enum class Kind { kSamples, kHistogram, kRun } kind = Kind::kSamples;
  std::vector<double> samples;  ///< kSamples
  Histogram histogram;          ///< kHistogram
  double outside = 0.0;         ///< kHistogram: underflow + overflow
  /// kRun: summary.observables.vx[compartment][species] and their outside counts.
  std::vector<std::vector<Histogram>> vx;
  std::vector<std::vector<double>> vx_outside;
  /// kRun: summary.observables.vx_blocks[compartment][species][block] (none
  /// in files of an older gransim) and the looks per block.
  std::vector<std::vector<std::vector<Histogram>>> vx_blocks;
  double vx_block_looks = 0.0;
};

/// Reads velocity samples or a histogram (see above).
VelocityInput read_velocity_input(std::istream& in, const std::string& name = "input");

/// Opens `path` ("-" is stdin) and reads it.
VelocityInput read_velocity_input_file(const std::string& path);

}  // namespace gran
