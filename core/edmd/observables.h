// What the observers accumulate during a run, copied out as plain data.
// Owned by the engine (issue 3). Time averages (profiles, histograms,
// temperatures) are exact integrals along every free flight, in units of
// looks (`SamplingDef::averages_per_sample` per occupation-sample interval,
// 16 by default), or, in look mode, that many evenly spaced looks, so that
// every phase of the drive is seen (core/edmd/observers.h). The collision
// counts, energies, wall fluxes and the pressure are exact tallies over
// events (the kinetic part of the pressure is an exact time integral).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace gran {

/// A histogram on [lo, hi) with equal bins; counts are raw tallies.
struct Histogram {
  double lo = 0.0;
  double hi = 0.0;
  std::vector<double> counts;
  double underflow = 0.0;  ///< tallies below lo
  double overflow = 0.0;   ///< tallies at or above hi
};

/// Time-averaged vertical profiles per species on bins of z.
struct Profiles {
  std::vector<double> z;  ///< bin centres, cm
  /// density[species][bin]: number per unit area (cm^-2), time-averaged.
  std::vector<std::vector<double>> density;
  /// temperature[species][bin]: <m v^2/2>, erg (0 where a bin is empty).
  std::vector<std::vector<double>> temperature;
};

/// Momentum delivered per unit time and unit length (dyn/cm) to each wall:
/// the mean normal force per unit length.
struct WallFlux {
  double left = 0.0;
  double right = 0.0;
  double top = 0.0;
  double base = 0.0;
};

/// What the observers gathered over one window of a run: from the previous
/// Simulation::take_window() (or t = 0) to this one. The sums are raw (counts
/// and integrals, not averages) and added up while the window ran, never
/// taken as differences of running totals, so a window late in a long run is
/// as exact as the first (a bin the window never saw holds exactly 0).
struct WindowTally {
  double t0 = 0.0, t1 = 0.0;  ///< s
  /// Looks in the window: taken (look mode), or the integral of the look rate
  /// over the window (exact mode), as Observables::samples counts them.
  double looks = 0.0;
  /// Profile bins [z_lo + b z_bin, z_lo + (b + 1) z_bin), b = 0 .. bins - 1.
  double z_lo = 0.0, z_bin = 0.0;
  double compartment_width = 0.0;  ///< cm: a bin's area is z_bin * compartment_width
  /// [compartment][species][bin]:
  /// occupancy  the grains in the bin summed over the looks (exact mode: the
  ///            integral of count x look rate over time);
  /// kinetic    their m v^2/2 summed the same way (erg x looks), so that
  ///            kinetic / occupancy is the time-averaged <m v^2/2> there;
  /// passages   the flights through the bin: one per monotone (rising or
  ///            falling) part of a free flight inside it (look mode: the
  ///            grains seen there, one per look).
  std::vector<std::vector<std::vector<double>>> occupancy, kinetic, passages;
  /// v_x tallies of the window, [compartment][species] (as Observables::vx).
  std::vector<std::vector<Histogram>> vx;
  /// Disk-disk collisions in the window, [compartment][a][b], a <= b used.
  std::vector<std::vector<std::vector<std::uint64_t>>> collisions;
};

struct Observables {
  double duration = 0.0;  ///< s of accumulation (since t = 0)
  /// Looks behind the time averages: taken (look mode), or the equivalent
  /// number of the exact integrals (exact mode: the integral of the look
  /// rate over time, not a whole number).
  double samples = 0.0;
  /// collisions[compartment][a][b], a <= b used, counts of disk-disk events;
  /// the compartment is the one holding the contact point.
  std::vector<std::vector<std::vector<std::uint64_t>>> collisions;
  std::uint64_t base_collisions = 0;
  double energy_injected = 0.0;    ///< erg, work of the base
  double energy_dissipated = 0.0;  ///< erg, inelastic disk-disk and base losses
  double energy_initial = 0.0;     ///< erg, kinetic + potential at t = 0
  double energy_now = 0.0;         ///< erg
  /// Per species, time-averaged <m v^2/2> (erg): the paper's temperature.
  std::vector<double> temperature;
  /// 2D pressure (dyn/cm) from the kinetic plus collisional virial; only for
  /// fully periodic runs (periodic_x and periodic_z), else NaN.
  double pressure = 0.0;
  WallFlux wall_flux;
  Profiles profiles;                       ///< whole box
  std::vector<Profiles> profiles_by_compartment;
  std::vector<std::vector<Histogram>> vx;  ///< [compartment][species]
  std::vector<std::vector<Histogram>> vz;  ///< [compartment][species]
  /// vx_blocks[compartment][species][block]: the v_x histogram of each
  /// complete time block of vx_block_looks looks, oldest first (observers.h,
  /// kVelocityBlocks); the looks after the last complete block are in vx
  /// only. Empty when the state came from a build without blocks.
  std::vector<std::vector<std::vector<Histogram>>> vx_blocks;
  std::uint64_t vx_block_looks = 0;
  Histogram center_of_mass_x;
  /// Processed events by kind name (disk_disk, base, cell_up, ...), and the
  /// stale (invalidated) queue entries that were dropped.
  std::vector<std::pair<std::string, std::uint64_t>> events_by_kind;
  std::uint64_t stale_events = 0;
};

}  // namespace gran
