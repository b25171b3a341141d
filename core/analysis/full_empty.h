// The paper's "full" and "empty" compartments (Section V: figpdv, figprofili,
// figdeltaE): a run of two compartments and two species (0 light, 1 heavy) is
// cut into windows; in each window the compartment holding more heavy grains
// summed over the window's samples is "full", the other "empty"
// (core/analysis/krouskop_talbot.h, split_window). The window's increments of the
// engine's cumulative velocity histograms, compartment profiles and collision
// counts go to that side; windows with the heavy grains split evenly go to
// neither. Records of several runs (seeds) merge into one, so the paper's
// statistics can pool seeds.
#pragma once

#include <vector>

#include "core/analysis/krouskop_talbot.h"
#include "core/edmd/observables.h"
#include "core/edmd/sample.h"

namespace gran {

inline constexpr int kFull = 0;
inline constexpr int kEmpty = 1;

struct FullEmptyRecord {
  /// vx[side][species]: v_x tallies, side kFull or kEmpty.
  Histogram vx[2][2];
  std::vector<double> z;  ///< profile bin centres, cm (empty until the first window)
  /// Sums over the full compartment's looks of the number density (cm^-2) and
  /// of density times <m v^2/2>, [species][bin].
  std::vector<std::vector<double>> density_sum, energy_sum;
  double looks_full = 0.0;  ///< looks summed into density_sum
  std::vector<FullCompartmentSample> windows;  ///< one per full window, for figdeltaE
  int windows_full = 0;
  int windows_split = 0;  ///< heavy grains split evenly: given to neither side

  /// Adds the window between the engine's cumulative observables `before` and
  /// `after`, with the samples taken in it and its duration (s). Throws
  /// std::invalid_argument unless the run has two compartments of two species.
  void add_window(const Observables& before, const Observables& after,
                  const std::vector<OccupationSample>& samples, double duration);

  /// Adds another record (another seed of the same configuration). Throws
  /// std::invalid_argument when the histogram ranges or profile bins differ.
  void merge(const FullEmptyRecord& other);

  /// The full compartment's time-averaged profiles (density per unit area,
  /// <m v^2/2> where the density is non-zero); empty when no window was full.
  Profiles full_profiles() const;
};

}  // namespace gran
