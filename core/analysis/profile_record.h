// Vertical profiles of one compartment, accumulated window by window from the
// engine's raw sums (WindowTally, Simulation::take_window) into time blocks:
// the full compartment of figprofili (core/analysis/full_empty.h) and the
// single-compartment reference run.
//
// Each window's sums are added to the block it falls in, as they are; no
// profile is ever a difference of running totals. From the blocks:
//   density      sum(occupancy) / (sum(looks) * bin area), grains per cm^2;
//   temperature  sum(kinetic) / sum(occupancy), the time-averaged <m v^2/2>, erg;
//   errors       the standard error of each over the time blocks (batch
//                means, blocks weighted by their looks for the density and by
//                their occupancy for the temperature:
//                se^2 = B/(B - 1) sum w_b^2 (x_b - x)^2 / (sum w_b)^2
//                over the B blocks with w_b > 0), NaN with fewer than 2;
//   dropped bins a species' bin with fewer than `min_passages` flights through
//                it (WindowTally::passages) over the whole record is NaN in
//                density, temperature and errors: a bin that a handful of
//                flights decide is noise, not a profile.
// Records of several runs (seeds) merge by appending their blocks, which are
// then independent samples of the same profile.
#pragma once

#include <cstddef>
#include <vector>

#include "core/edmd/observables.h"

namespace gran {

/// A bin needs this many flights through it (pooled over the record) to be
/// kept: with ~50 independent passages its mean <m v^2/2> is within about
/// 1/sqrt(50) = 14 % (the spread of a Maxwellian's energy is its mean).
inline constexpr double kMinProfilePassages = 50.0;

/// The raw sums of one time block, [species][bin].
struct ProfileBlock {
  double looks = 0.0;
  std::vector<std::vector<double>> occupancy, kinetic, passages;
};

/// Profiles with their errors and the bins that were kept.
struct ProfileEstimate {
  Profiles mean;  ///< density (cm^-2) and temperature (erg) per species and bin; NaN where dropped
  std::vector<std::vector<double>> density_error, temperature_error;  ///< [species][bin]
  std::vector<std::vector<double>> passages;                          ///< [species][bin], pooled
  int blocks = 0;  ///< blocks with looks > 0
  double min_passages = 0.0;
  int dropped = 0;  ///< species-bins dropped
};

struct ProfileRecord {
  std::vector<double> z;  ///< bin centres, cm (empty until the first window)
  double bin_area = 0.0;  ///< cm^2
  std::vector<ProfileBlock> blocks;

  /// Adds compartment `compartment` of the window to time block `block`
  /// (created, with the blocks before it, when missing). Throws
  /// std::invalid_argument on a compartment the window does not have or on
  /// bins unlike the record's.
  void add(const WindowTally& window, int compartment, std::size_t block);
  /// Appends another record's blocks (another seed). Throws
  /// std::invalid_argument when the bins differ.
  void merge(const ProfileRecord& other);
  bool empty() const { return z.empty(); }
  /// The profiles, their errors and the dropped bins (see the file comment).
  ProfileEstimate estimate(double min_passages = kMinProfilePassages) const;
};

}  // namespace gran
