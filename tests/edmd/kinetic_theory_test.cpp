// The engine against two closed forms of kinetic theory that the paper's
// physics rests on, beside the Enskog rate and the Henderson equation of
// state already in observers_test.cpp:
//   - Haff's law: a homogeneous gas of disks with constant restitution
//     alpha cools as T(t) = T0 / (1 + t/t0)^2;
//   - the barometric law: an elastic gas on a static base under gravity has
//     a uniform temperature and n(z) proportional to exp(-m g z / T).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/edmd/simulation.h"
#include "tests/support/periodic_gas.h"

namespace gran {
namespace {

// N disks of diameter 1 and mass 1 in a periodic square at area fraction phi.
SimConfig periodic_gas(int n, double phi, double alpha, std::uint64_t seed) {
  SimConfig c = test::periodic_gas({{"a", n, 1.0, 1.0}}, phi, alpha);
  c.seed = seed;
  return c;
}

// Haff (1983) in 2D with T = <m v^2/2> (one T per degree of freedom): each
// collision loses (1 - alpha^2) T on average (the collision-weighted
// <(g.n)^2> of a Maxwellian is 4 T/m) and a disk collides at the Enskog rate
// w = 2 n sigma chi sqrt(pi T/m), so dT/dt = -(1 - alpha^2) w T/2 and
//   T(t) = T0 / (1 + t/t0)^2,  1/t0 = (1 - alpha^2) w0 / 4,
// chi = (1 - 7 phi/16)/(1 - phi)^2 (Henderson's contact value).
TEST(KineticTheory, HomogeneousCoolingFollowsHaffsLaw) {
  const int n = 2000;
  const double phi = 0.1, alpha = 0.9;
  const double density = 4.0 * phi / M_PI;
  const double chi = (1.0 - 7.0 * phi / 16.0) / ((1.0 - phi) * (1.0 - phi));
  const double w0 = 2.0 * density * chi * std::sqrt(M_PI);
  const double t0 = 4.0 / ((1.0 - alpha * alpha) * w0);  // about 40
  for (std::uint64_t seed : {1u, 2u}) {
    SamplingDef s;
    s.dt = t0 / 2.0;
    s.averages_per_sample = 0;
    Simulation sim(periodic_gas(n, phi, alpha, seed), s);
    sim.advance(t0 * 1.0000001);
    const std::vector<OccupationSample> q = sim.take_samples();
    ASSERT_EQ(q.size(), 2u);
    for (const OccupationSample& sample : q) {
      const double t = sample.t / t0;
      const double haff = 1.0 / ((1.0 + t) * (1.0 + t));
      const double temp = sample.kinetic_total / n;
      // 5 %: seeds scatter by 2-3 % at t = t0 (about 12 collisions per
      // disk); Haff's law neglects the non-Gaussian a2 (about +0.5 % on the
      // rate at alpha = 0.9) and the velocity correlations that build up
      // later (by t = 3 t0 the gas runs 3-8 % hotter than the law).
      EXPECT_NEAR(temp / haff, 1.0, 0.05) << "seed " << seed << ", t/t0 = " << t;
    }
  }
}

// 500 elastic disks on a static base, g = 1, in a box so wide that the gas
// is ideal (area fraction 0.003 at the base, where the hard-disk
// compressibility factor 1 + 2 phi chi would flatten ln n(z) by 4 phi):
// the profile of the centres is exp(-m g z / T) with T the kinetic
// temperature.
TEST(KineticTheory, ElasticGasUnderGravityIsBarometric) {
  SimConfig c;
  c.species = {{"a", 500, 1.0, 1.0}};
  c.box.width = 4000.0;
  c.box.height = 100.0;
  c.compartments = 1;
  c.gravity = 1.0;
  c.restitution.law = RestitutionLaw::kConstant;
  c.restitution.r = 1.0;
  c.drive.waveform = Waveform::kNone;
  c.drive.frequency = 0.0;
  c.initial.temperature = 10.0;  // the fall from random heights heats it to ~33
  c.seed = 3;
  SamplingDef s;
  s.dt = 10.0;
  s.averages_per_sample = 0;
  Simulation sim(c, s);
  sim.advance(2000.0);  // the initial fall and equilibration (a flight lasts ~16)
  sim.take_samples();
  std::vector<double> hist(100, 0.0);  // centres per unit height
  for (int k = 1; k <= 2000; ++k) {
    sim.advance(2000.0 + 10.0 * k);
    for (const DiskView& d : sim.snapshot().disks) {
      const int b = static_cast<int>(d.z);
      if (b >= 0 && b < 100) hist[b] += 1.0;
    }
  }
  double temp = 0.0;
  const std::vector<OccupationSample> q = sim.take_samples();
  for (const OccupationSample& sample : q) temp += sample.kinetic_total / 500.0;
  temp /= q.size();
  // Least-squares slope of ln n(z) over z = 5 .. 60 (about two scale heights).
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int m = 0;
  for (int b = 5; b < 60; ++b) {
    ASSERT_GT(hist[b], 0.0);
    const double z = b + 0.5, y = std::log(hist[b]);
    sx += z;
    sy += y;
    sxx += z * z;
    sxy += z * y;
    ++m;
  }
  const double slope = (m * sxy - sx * sy) / (m * sxx - sx * sx);
  // 3 %: 1e6 sampled centres give the slope to about 0.5 %; the residual
  // excluded-volume flattening is below 1.2 % (4 phi at the base).
  EXPECT_NEAR(-slope * temp / (c.species[0].mass * c.gravity), 1.0, 0.03)
      << "slope " << slope << ", T = " << temp;
}

}  // namespace
}  // namespace gran
