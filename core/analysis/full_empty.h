// The paper's "full" and "empty" compartments (Section V: figpdv, figprofili,
// figdeltaE): a run of two compartments and two species (0 light, 1 heavy) is
// cut into windows (Simulation::take_window); in each window the compartment
// holding more heavy grains (the larger time integral of its heavy count,
// core/analysis/krouskop_talbot.h, split_window) is "full", the other
// "empty". The window's v_x tallies go to each side, its profile sums to the
// full compartment's ProfileRecord (in time blocks, for error bars), its
// figdeltaE sample to `windows`; windows with the heavy grains split evenly
// go to neither. Every window adds its own sums: nothing is a difference of
// running totals. Records of several runs (seeds) merge into one, so the
// paper's statistics can pool seeds.
#pragma once

#include <cstddef>
#include <vector>

#include "core/analysis/krouskop_talbot.h"
#include "core/analysis/profile_record.h"
#include "core/edmd/observables.h"

namespace gran {

inline constexpr int kFull = 0;
inline constexpr int kEmpty = 1;

struct FullEmptyRecord {
  /// vx[side][species]: v_x tallies, side kFull or kEmpty.
  Histogram vx[2][2];
  ProfileRecord full;  ///< the full compartment's profiles
  std::vector<FullCompartmentSample> windows;  ///< one per full window, for figdeltaE
  int windows_full = 0;
  int windows_split = 0;  ///< heavy grains split evenly: given to neither side

  /// Adds one window, its profiles to time block `block`. Throws
  /// std::invalid_argument unless the run has two compartments of two species.
  void add_window(const WindowTally& window, std::size_t block);

  /// Adds another record (another seed of the same configuration). Throws
  /// std::invalid_argument when the histogram ranges or profile bins differ.
  void merge(const FullEmptyRecord& other);
};

}  // namespace gran
