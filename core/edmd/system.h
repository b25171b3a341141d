// The particles of the event-driven engine, as a struct of arrays.
//
// What a prediction reads of a disk is one 48-byte record, kin[i]:
//   x, z, vx, vz  centre and velocity at the disk's own local time t;
//   counter       collision counter, bumped whenever the trajectory changes
//                 (the lazy invalidation of the event queue);
//   species       index into `species_props` (mass, radius).
// A neighbour in a scan is one cache line (at most two), not one line in
// each of three arrays: at N = 1e6, where the neighbours are cache misses,
// that is what a scan costs.
// Lazy advancement: a disk's kin is moved to the current time only when the
// disk takes part in an event; everywhere else its state at time t is
// computed on the fly (state_at), exactly on its parabola.
#pragma once

#include <cstdint>
#include <vector>

namespace gran {

/// A disk's trajectory (its state at its local time t), with its counter
/// and species: the hot record.
struct Kinematics {
  double x = 0.0, z = 0.0;    ///< centre, cm
  double vx = 0.0, vz = 0.0;  ///< cm/s
  double t = 0.0;             ///< local time of this state, s
  std::uint32_t counter = 0;  ///< collision counter
  std::uint16_t species = 0;  ///< index into System::species_props
};
static_assert(sizeof(Kinematics) == 48, "the hot record should stay 48 bytes");

struct SpeciesProps {
  double mass = 1.0;    ///< g
  double radius = 0.5;  ///< cm
};

class System {
 public:
  std::vector<Kinematics> kin;          ///< the hot records
  std::vector<SpeciesProps> species_props;
  double g = 0.0;                       ///< cm/s^2, acceleration -g along z

  std::uint32_t size() const { return static_cast<std::uint32_t>(kin.size()); }
  double radius(std::uint32_t i) const { return species_props[kin[i].species].radius; }
  double mass(std::uint32_t i) const { return species_props[kin[i].species].mass; }

  /// The state of disk i at absolute time t (on its parabola), not stored.
  Kinematics state_at(std::uint32_t i, double t) const {
    const Kinematics& k = kin[i];
    const double dt = t - k.t;
    Kinematics s;
    s.x = k.x + k.vx * dt;
    s.z = k.z + (k.vz - 0.5 * g * dt) * dt;
    s.vx = k.vx;
    s.vz = k.vz - g * dt;
    s.t = t;
    s.counter = k.counter;
    s.species = k.species;
    return s;
  }
  /// Moves disk i's stored state to time t (lazy advancement).
  void advance(std::uint32_t i, double t) {
    if (kin[i].t != t) kin[i] = state_at(i, t);
  }
  /// Kinetic energy m v^2/2 of disk i (velocity at time t), erg.
  double kinetic(std::uint32_t i, double t) const {
    const Kinematics s = state_at(i, t);
    return 0.5 * mass(i) * (s.vx * s.vx + s.vz * s.vz);
  }

  void resize(std::uint32_t n) {
    kin.assign(n, Kinematics{});
  }
  std::size_t memory_bytes() const {
    return kin.capacity() * sizeof(Kinematics);
  }
};

}  // namespace gran
