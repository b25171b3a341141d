// Observers fed by the event loop: exact tallies at events (collision counts
// M_mn per compartment, base collisions, energy injected and dissipated,
// momentum delivered to each wall, collisional virial, exact time integral of
// the kinetic energy) and the time averages (profiles n_mu(z), T_mu(z),
// velocity histograms, centre-of-mass histogram, species temperatures).
//
// Time averages, two ways (SamplingDef::averages):
// - exact (the default): each free flight is integrated along its parabola
//   when an event ends it. A parabola spends a computable time in each
//   height bin (one square root per bin edge it crosses), v_z falls linearly
//   through the v_z bins, v_x is constant, and the centre of mass moves in a
//   straight line between velocity changes. Nothing is done between events
//   and nothing is sampled: the averages are the exact time integrals, in
//   units of "looks" (the integral of weight dt, weight = looks per second
//   of the look clock), so that counts, blocks and normalisations read as
//   those of the looks.
// - looks: a look at the whole system at regular phases of the look clock
//   (averages_per_sample per sample interval). Kept as the checked
//   alternative (tests/edmd/exact_averages_test.cpp).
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
  bool periodic_x = false;
  bool periodic_z = false;  ///< then z_bins * z_bin == box_height
};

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

  // ---- time averages (looks or exact)
  std::uint64_t samples = 0;  ///< ticks of the look clock (looks taken, in look mode)
  std::vector<double> ke_species;   ///< [species] sum over looks of sum m v^2/2
  std::vector<double> n_species;    ///< [species] sum over looks of counts
  // The profiles and velocity histograms of the open window (since the last
  // take_window(), or t = 0); the windows taken before it are in `closed`.
  std::vector<double> prof_n;       ///< [comp + 1][species][bin]; comp 0 = whole box (looks only;
                                    ///< exact: the sum of the others, in result())
  std::vector<double> prof_ke;      ///< same layout
  std::vector<double> prof_pass;    ///< same layout: passages (WindowTally::passages)
  std::vector<double> hist_vx;      ///< [comp][species][bin]
  std::vector<double> hist_vz;
  std::vector<double> hist_v_out;   ///< [comp][species][4]: vx under, over, vz under, over
  /// The sums of the windows already taken, added to the open ones by
  /// result() and the v_x block marks (all empty until the first
  /// take_window(): a run that never takes one keeps its sums in one place).
  struct Closed {
    std::vector<double> prof_n, prof_ke, prof_pass, hist_vx, hist_vz, hist_v_out;
    bool empty() const { return prof_n.empty(); }
  } closed;
  double window_t0 = 0.0;      ///< s, start of the open window
  double window_looks0 = 0.0;  ///< looks at its start
  std::vector<std::uint64_t> window_collisions0;  ///< collisions at its start (empty: none)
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

  // ---- exact time averages (exact == true)
  bool exact = false;
  double weight = 0.0;         ///< looks per second of the look clock, now
  double looks_before = 0.0;   ///< integral of weight dt up to weight_since
  double weight_since = 0.0;   ///< s
  std::vector<double> t_acc;   ///< [disk] time up to which its flight is integrated
  double com_t = 0.0;          ///< centre of mass integrated up to here, s
  double com_mx = 0.0;         ///< sum m x at com_t
  double com_mv = 0.0;         ///< sum m v_x
  double mass_total = 0.0;
  bool com_exact = false;      ///< false in a periodic_x box (no centre of mass)

  /// Sizes every array for `layout`, zeroes every tally.
  void setup(const ObserverLayout& layout);
  /// Exact mode from time t at `looks_per_second`: every flight starts at t.
  void begin_exact(const System& sys, double t, double looks_per_second);
  /// The equivalent number of looks up to time t (exact mode).
  double looks_at(double t) const { return looks_before + weight * (t - weight_since); }

  /// Exact mode: disk i's flight ends at t (before its velocity changes).
  void flight_end(const System& sys, std::uint32_t i, double t) {
    if (!exact) return;
    integrate_to(sys, i, t);
    if (com_exact) {
      advance_com(t);
      com_mv -= sys.mass(i) * sys.kin[i].vx;
    }
  }
  /// Exact mode: disk i's new flight starts (after its velocity changed).
  void flight_start(const System& sys, std::uint32_t i) {
    if (exact && com_exact) com_mv += sys.mass(i) * sys.kin[i].vx;
  }
  /// Exact mode: every flight integrated up to t; the centre of mass
  /// recomputed from the disks (no drift of its running sums).
  void flush(const System& sys, double t);
  /// Exact mode: the centre of mass integrated up to t, its running sums
  /// recomputed from the disks (called at every occupation sample).
  void sync_com(const System& sys, double t);
  /// Exact mode: the look clock's rate changes at t (a drive change).
  void set_weight(const System& sys, double t, double looks_per_second);
  /// A tick of the look clock: a look in look mode; in exact mode only the
  /// v_x block marks need the flights flushed.
  void tick(const System& sys, double t);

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

  /// Closes the open window at time t (every flight integrated up to t) and
  /// returns its sums; its profiles and histograms join `closed` and a new
  /// window opens. The cumulative observables are unchanged but for
  /// round-off (a sum of windows instead of one running sum).
  WindowTally take_window(const System& sys, double t);

  /// The accumulated observables at time t_now, with the current total energy.
  Observables result(const System& sys, double t_now, double energy_now) const;

 private:
  void integrate_to(const System& sys, std::uint32_t i, double t);
  /// One flight piece of species sp in compartment c: from (z0, vz0) for d s.
  void integrate_piece(std::uint32_t c, std::uint32_t sp, double m, double vx, double z0,
                       double vz0, double d, double g);
  void advance_com(double t);
  /// result() with `looks` (the number, or the equivalent number) of looks.
  Observables result_of(double t_now, double energy_now, double looks) const;
  /// Appends the current v_x histograms as a mark, merging blocks when full.
  void mark_vx_block();
  /// The looks up to t: taken, or their exact equivalent.
  double looks_until(double t) const {
    return exact ? looks_at(t) : static_cast<double>(samples);
  }
  /// Adds `closed` into the open sums (on a copy, for result()).
  void add_closed();
};

}  // namespace gran
