// One disk of mass 2 g and diameter 1 cm bouncing on a still, elastic base
// in a 200 cm tall box, with no drive: its height follows one parabola after
// another, whose time in each height bin has a closed form. Shared by the
// exact averages' tests and the windows' passages test.
#pragma once

#include <cmath>

#include "core/edmd/config.h"
#include "core/edmd/simulation.h"

namespace gran::test {

inline SimConfig bouncing_disk() {
  SimConfig c;
  c.species = {{"a", 1, 2.0, 1.0}};
  c.compartments = 1;
  c.box.width = 10.0;
  c.box.height = 200.0;
  c.drive.waveform = Waveform::kNone;
  c.drive.amplitude = 0.0;
  c.drive.frequency = 0.0;
  c.restitution.base_law = BaseLaw::kElastic;
  c.initial.temperature = 2e4;
  return c;
}

/// The apex z_max of the disk's orbit and its bounce period, from its state
/// at the start (g the config's gravity, r its radius).
struct Orbit {
  double z_max = 0.0, period = 0.0;
};
inline Orbit orbit_of(const Simulation& sim, double mass, double radius) {
  double px = 0.0, pz = 0.0;
  sim.momentum(px, pz);
  const double g = sim.config().gravity, vz = pz / mass;
  Orbit o;
  o.z_max = sim.snapshot().disks[0].z + vz * vz / (2.0 * g);
  o.period = 2.0 * std::sqrt(2.0 * (o.z_max - radius) / g);
  return o;
}

}  // namespace gran::test
