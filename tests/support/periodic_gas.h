// A granular gas with nothing around it: the given species in a fully
// periodic square sized for area fraction phi, no gravity, no drive, no
// barrier, a constant restitution (1: elastic hard disks). Shared by the
// kinetic-theory, simulation and observers tests and the engine benchmark.
#pragma once

#include <cmath>
#include <utility>
#include <vector>

#include "core/edmd/config.h"

namespace gran::test {

inline SimConfig periodic_gas(std::vector<SpeciesDef> species, double phi,
                              double restitution = 1.0) {
  double disk_area = 0.0;
  for (const SpeciesDef& s : species) disk_area += s.count * M_PI * 0.25 * s.diameter * s.diameter;
  SimConfig c;
  c.species = std::move(species);
  const double side = std::sqrt(disk_area / phi);
  c.box = {side, side, true, true};
  c.compartments = 1;
  c.gravity = 0.0;
  c.restitution.law = RestitutionLaw::kConstant;
  c.restitution.r = restitution;
  c.drive.waveform = Waveform::kNone;
  c.drive.frequency = 0.0;
  c.initial.temperature = 1.0;
  return c;
}

}  // namespace gran::test
