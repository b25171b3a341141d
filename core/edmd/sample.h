// One point of the occupation time series: per compartment and species the
// counts and kinetic energies, plus the system's total energies.
#pragma once

#include <cstdint>
#include <vector>

namespace gran {

struct OccupationSample {
  double t = 0.0;            ///< s
  double cycle = 0.0;        ///< t * nu (driving periods since t = 0)
  std::uint64_t events = 0;  ///< events processed so far
  /// counts[compartment][species]; compartment 0 is the leftmost (x < Lx/K).
  std::vector<std::vector<int>> counts;
  /// kinetic[compartment][species]: total m v^2 / 2 there, erg.
  std::vector<std::vector<double>> kinetic;
  double kinetic_total = 0.0;    ///< erg
  double potential_total = 0.0;  ///< erg, m g z summed
};

}  // namespace gran
