// Observers fed by the event loop: exact tallies at events (collision counts
// M_mn per compartment, base collisions, energy injected and dissipated,
// momentum delivered to each wall, collisional virial, exact time integral of
// the kinetic energy) and regular looks at the whole system for the time
// averages (profiles n_mu(z), T_mu(z), velocity histograms, centre-of-mass
// histogram, species temperatures).
//
// Pressure (2D, fully periodic systems, force per unit length): the virial
// theorem for impulsive forces, with K = N k T in 2D,
//   P A = <K> + (1 / (2 t)) sum_collisions r_12 . dp_1,
// r_12 = r_1 - r_2 at contact (length d = (s1 + s2)/2, along -n) and
// dp_1 = -m1 k1 n, so r_12 . dp_1 = d |dp_1| > 0. <K> is the exact time
// integral of the piecewise-constant kinetic energy (g = 0 there) over t.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "core/edmd/event_queue.h"
#include "core/edmd/observables.h"
#include "core/edmd/system.h"

namespace gran {

/// Binning and sizes of the observers, fixed at the start of a run.
struct ObserverLayout {
  std::uint32_t species = 1;
  std::uint32_t compartments = 1;
  double box_width = 1.0;
  double box_height = 1.0;
  double z_lo = 0.0;       ///< lower edge of the first profile bin, cm
  double z_bin = 1.0;      ///< profile bin height, cm
  std::uint32_t z_bins = 1;
  double v_max = 1.0;      ///< velocity histograms cover [-v_max, v_max)
  std::uint32_t v_bins = 200;
  std::uint32_t x_bins = 200;  ///< centre-of-mass histogram on [0, Lx)
  bool pressure = false;   ///< fully periodic: accumulate the virial
};

inline constexpr int kEventKinds = static_cast<int>(EventKind::kCellUp) + 1;

/// Time blocks of the v_x histograms, for errors that respect the
/// correlation between looks (core/analysis/velocity_fit.h,
/// blocked_fit_errors): the observers keep the cumulative v_x histograms at
/// the end of every block of `vx_block_looks` looks. When 2 kVelocityBlocks
/// marks exist, every other one is dropped and the block length doubles
/// (adjacent blocks merge), so a run of any length has between
/// kVelocityBlocks and 2 kVelocityBlocks - 1 complete blocks of equal length
/// once it has 2 kVelocityBlocks looks, at a fixed memory cost.
inline constexpr std::uint32_t kVelocityBlocks = 16;

struct Observers {
  ObserverLayout lay;

  // ---- exact tallies at events
  std::vector<std::uint64_t> collisions;  ///< [comp][a][b], flattened
  std::uint64_t base_collisions = 0;
  double injected = 0.0;
  double dissipated = 0.0;
  double energy_initial = 0.0;
  double dp_left = 0.0, dp_right = 0.0, dp_top = 0.0, dp_base = 0.0;  ///< sum |dp|
  double virial = 0.0;      ///< sum d |dp_1| over disk-disk collisions
  double k_now = 0.0;       ///< running total kinetic energy (pressure runs)
  double k_integral = 0.0;  ///< integral of k_now dt
  double k_last_t = 0.0;
  std::uint64_t event_counts[kEventKinds] = {};
  std::uint64_t stale = 0;

  // ---- regular looks
  std::uint64_t samples = 0;
  std::vector<double> ke_species;   ///< [species] sum over looks of sum m v^2/2
  std::vector<double> n_species;    ///< [species] sum over looks of counts
  std::vector<double> prof_n;       ///< [comp + 1][species][bin]; comp 0 = whole box
  std::vector<double> prof_ke;      ///< same layout
  std::vector<double> hist_vx;      ///< [comp][species][bin]
  std::vector<double> hist_vz;
  std::vector<double> hist_v_out;   ///< [comp][species][4]: vx under, over, vz under, over
  std::vector<double> hist_com;     ///< [bin]
  double com_under = 0.0, com_over = 0.0;
  /// Looks per v_x block (a power of two; 0: no blocks, e.g. a state saved
  /// by a build without them).
  std::uint64_t vx_block_looks = 1;
  /// Cumulative v_x histograms at the end of each complete block:
  /// [mark][comp][species][bin, then underflow, overflow], flattened.
  std::vector<double> vx_marks;
  /// Numbers in one mark: compartments * species * (v_bins + 2).
  std::size_t vx_mark_size() const {
    return static_cast<std::size_t>(lay.compartments) * lay.species * (lay.v_bins + 2);
  }

  /// Sizes every array for `layout`, zeroes every tally.
  void setup(const ObserverLayout& layout);

  std::uint32_t compartment_of(double x) const {
    const double u = x * lay.compartments / lay.box_width;
    if (!(u > 0.0)) return 0;
    const std::uint32_t c = static_cast<std::uint32_t>(u);
    return c < lay.compartments ? c : lay.compartments - 1;
  }

  void on_disk_disk(std::uint32_t comp, std::uint32_t a, std::uint32_t b, double lost,
                    double contact, double dp1) {
    if (a > b) std::swap(a, b);
    ++collisions[(static_cast<std::size_t>(comp) * lay.species + a) * lay.species + b];
    dissipated += lost;
    if (lay.pressure) virial += contact * dp1;
  }
  void on_base(double in, double lost, double dp) {
    ++base_collisions;
    injected += in;
    dissipated += lost;
    dp_base += dp;
  }
  /// Pressure runs: the total kinetic energy changes by dk at time t.
  void on_kinetic_change(double t, double dk) {
    k_integral += k_now * (t - k_last_t);
    k_last_t = t;
    k_now += dk;
  }

  /// One look at the whole system at time t (each disk's state on its
  /// parabola at t): profiles, histograms, temperatures.
  void look(const System& sys, double t);

  /// The accumulated observables at time t_now, with the current total energy.
  Observables result(double t_now, double energy_now) const;

 private:
  /// Appends the current v_x histograms as a mark, merging blocks when full.
  void mark_vx_block();
};

}  // namespace gran
