// What the observers accumulate during a run, copied out as plain data.
// DRAFT from the foundation: the engine issue fills and may extend it.
#pragma once

#include <cstdint>
#include <vector>

namespace gran {

/// A histogram on [lo, hi) with equal bins; counts are raw tallies.
struct Histogram {
  double lo = 0.0;
  double hi = 0.0;
  std::vector<double> counts;
};

/// Time-averaged vertical profiles per species on bins of z.
struct Profiles {
  std::vector<double> z;  ///< bin centres, cm
  /// density[species][bin]: number per unit area (cm^-2), time-averaged.
  std::vector<std::vector<double>> density;
  /// temperature[species][bin]: <m v^2/2>, erg (0 where a bin is empty).
  std::vector<std::vector<double>> temperature;
};

struct Observables {
  double duration = 0.0;  ///< s of accumulation
  /// collisions[compartment][a][b], a <= b used, counts of disk-disk events.
  std::vector<std::vector<std::vector<std::uint64_t>>> collisions;
  std::uint64_t base_collisions = 0;
  double energy_injected = 0.0;    ///< erg, by the base
  double energy_dissipated = 0.0;  ///< erg, by inelastic collisions
  double energy_initial = 0.0;     ///< erg, kinetic + potential at the start
  double energy_now = 0.0;         ///< erg
  std::vector<double> temperature;  ///< per species, time-averaged <m v^2/2>
  double pressure = 0.0;            ///< 2D, periodic runs only (else NaN)
  Profiles profiles;                       ///< whole box
  std::vector<Profiles> profiles_by_compartment;
  std::vector<std::vector<Histogram>> vx;  ///< [compartment][species]
  std::vector<std::vector<Histogram>> vz;  ///< [compartment][species]
  Histogram center_of_mass_x;
};

}  // namespace gran
