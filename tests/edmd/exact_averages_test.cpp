// The exact time averages (core/edmd/observers.h): each free flight
// integrated along its parabola when an event ends it. Checked against the
// closed form of a disk bouncing on a still, elastic base, and against the
// looks on the same trajectory of a paper preset.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "core/edmd/config.h"
#include "core/edmd/simulation.h"
#include "tests/support/bouncing_disk.h"

namespace gran {
namespace {

// One disk, elastic base and walls, no drive: its height follows one
// parabola after another between the base contact z = r and the apex
// z_max = z0 + vz0^2 / 2g. Over whole bounces the time it spends below
// height z is exactly proportional to sqrt(z_max - r) - sqrt(z_max - z),
// v_z is uniform on [-v0, v0] (v0 = sqrt(2 g (z_max - r))), and the mean
// kinetic energy at height z is m v_x^2 / 2 + m g (z_max - z).
TEST(ExactAverages, ABouncingDiskSpendsTheClosedFormTimeInEachBin) {
  const SimConfig c = test::bouncing_disk();
  SamplingDef s;
  s.dt = 0.01;
  Simulation sim(c, s);
  double px = 0.0, pz = 0.0;
  sim.momentum(px, pz);
  const double m = 2.0, r = 0.5, g = c.gravity;
  const double vx = px / m;
  const test::Orbit orbit = test::orbit_of(sim, m, r);
  const double z_max = orbit.z_max, period = orbit.period;
  ASSERT_LT(z_max, c.box.height - r);  // no top-wall bounce
  ASSERT_GT(z_max - r, 5.0);           // many bins
  const double t_end = 2000 * period;
  sim.advance(t_end);
  const Observables o = sim.observables();

  // 2000 whole periods from any start cover the orbit 2000 times: the
  // fractions are exact up to round-off (measured 5e-14; the looks, 16 per
  // 0.01 s, are off by 1.4e-5 on the same run).
  const double tol = 1e-9;
  const double u0 = std::sqrt(z_max - r);
  const Profiles& p = o.profiles;
  const double dz = p.z[1] - p.z[0];
  double covered = 0.0;
  for (std::size_t b = 0; b < p.z.size(); ++b) {
    const double lo = std::clamp(p.z[b] - 0.5 * dz, r, z_max);
    const double hi = std::clamp(p.z[b] + 0.5 * dz, r, z_max);
    const double expected = (std::sqrt(z_max - lo) - std::sqrt(z_max - hi)) / u0;
    const double measured = p.density[0][b] * dz * c.box.width;
    EXPECT_NEAR(measured, expected, tol) << "bin " << b << " at z = " << p.z[b];
    covered += measured;
    if (expected > 0.02 && hi - lo == dz) {
      // <m v^2/2> in the bin: m vx^2/2 + m g <z_max - z>, the mean over the
      // bin with the weight 1 / sqrt(z_max - z).
      const double ua = z_max - lo, ub = z_max - hi;
      const double mean_u = (std::pow(ua, 1.5) - std::pow(ub, 1.5)) /
                            (3.0 * (std::sqrt(ua) - std::sqrt(ub)));
      const double t_expected = 0.5 * m * vx * vx + m * g * mean_u;
      EXPECT_NEAR(p.temperature[0][b], t_expected, tol / expected * t_expected) << "bin " << b;
    }
  }
  EXPECT_NEAR(covered, 1.0, 1e-9);  // every moment is in some bin

  // v_z: uniform on [-v0, v0]; each bin's share is its overlap over 2 v0.
  const double v0 = std::sqrt(2.0 * g * (z_max - r));
  const Histogram& h = o.vz[0][0];
  const double total = std::accumulate(h.counts.begin(), h.counts.end(), 0.0) + h.underflow +
                       h.overflow;
  const double bw = (h.hi - h.lo) / h.counts.size();
  for (std::size_t b = 0; b < h.counts.size(); ++b) {
    const double lo = std::max(h.lo + b * bw, -v0), hi = std::min(h.lo + (b + 1) * bw, v0);
    const double expected = hi > lo ? (hi - lo) / (2.0 * v0) : 0.0;
    EXPECT_NEAR(h.counts[b] / total, expected, tol) << "v_z bin " << b;
  }
  // v_x: +-vx only (the side walls flip it), all of the time.
  const Histogram& hx = o.vx[0][0];
  double at_vx = 0.0;
  for (std::size_t b = 0; b < hx.counts.size(); ++b) {
    const double lo = hx.lo + b * bw, hi = lo + bw;
    if ((std::fabs(vx) >= lo && std::fabs(vx) < hi) || (-std::fabs(vx) >= lo && -std::fabs(vx) < hi)) {
      at_vx += hx.counts[b];
    }
  }
  EXPECT_NEAR(at_vx / total, 1.0, 1e-12);
  // The temperature: m vx^2/2 + the mean of m vz^2/2, which is m v0^2/6.
  EXPECT_NEAR(o.temperature[0], 0.5 * m * vx * vx + m * v0 * v0 / 6.0,
              tol * (0.5 * m * vx * vx + m * v0 * v0 / 2.0));
  // The equivalent looks: 16 per sample interval of 0.01 s.
  EXPECT_NEAR(o.samples, 1600.0 * t_end, 1e-9 * 1600.0 * t_end);
}

// On one trajectory (the dynamics never reads the averages) the looks are a
// sampling of the exact integrals: 16 phases per cycle over 4000 cycles.
// They agree with them to within the looks' own sampling noise; each
// tolerance is about ten times the difference measured (beside it).
TEST(ExactAverages, AgreeWithTheLooksOnTheSameTrajectory) {
  SimConfig c;  // the paper's defaults: two species, two compartments
  c.box.width = 40.0;
  c.seed = 11;
  SamplingDef exact, looks;
  looks.averages = SamplingDef::Averages::kLooks;
  Simulation a(c, exact), b(c, looks);
  a.advance(4000 / 47.0);
  b.advance(4000 / 47.0);
  ASSERT_EQ(a.state_hash() == b.state_hash(), false);  // the observers differ...
  const Snapshot sa = a.snapshot(), sb = b.snapshot();
  for (std::size_t i = 0; i < sa.disks.size(); ++i) {
    ASSERT_EQ(sa.disks[i].x, sb.disks[i].x);  // ...the trajectory does not
  }
  const Observables oa = a.observables(), ob = b.observables();
  EXPECT_NEAR(oa.samples, ob.samples, 1e-6 * ob.samples);  // 64000 looks, both ways
  for (std::size_t sp = 0; sp < 2; ++sp) {
    // Species temperatures: measured 4e-5 and 2e-5 apart, relative.
    EXPECT_NEAR(oa.temperature[sp], ob.temperature[sp], 5e-4 * ob.temperature[sp]) << sp;
    // Mean height from the profiles: measured 1e-4 cm apart.
    double za = 0.0, zb = 0.0, na = 0.0, nb = 0.0;
    for (std::size_t k = 0; k < oa.profiles.z.size(); ++k) {
      za += oa.profiles.z[k] * oa.profiles.density[sp][k];
      na += oa.profiles.density[sp][k];
      zb += ob.profiles.z[k] * ob.profiles.density[sp][k];
      nb += ob.profiles.density[sp][k];
    }
    EXPECT_NEAR(za / na, zb / nb, 2e-3) << sp;
    // The mean number in each compartment, from the v_x histograms:
    // measured 6e-4 disks apart.
    for (std::size_t comp = 0; comp < 2; ++comp) {
      const Histogram& ha = oa.vx[comp][sp];
      const Histogram& hb = ob.vx[comp][sp];
      const double ta = std::accumulate(ha.counts.begin(), ha.counts.end(), 0.0);
      const double tb = std::accumulate(hb.counts.begin(), hb.counts.end(), 0.0);
      EXPECT_NEAR(ta / oa.samples, tb / ob.samples, 6e-3) << sp << comp;
    }
  }
}

// A drive change alters the look clock's rate (16 looks per cycle): the
// flights are integrated up to it at the old rate, so the profiles still
// hold every disk at every moment.
TEST(ExactAverages, ADriveChangeKeepsTheNormalisation) {
  SimConfig c;
  c.box.width = 40.0;
  Simulation sim(c);
  sim.advance(300 / 47.0);
  sim.set_drive(c.drive.amplitude, 31.0);
  sim.advance(sim.time() + 300 / 31.0);
  const Observables o = sim.observables();
  const double dz = o.profiles.z[1] - o.profiles.z[0];
  for (std::size_t a = 0; a < 2; ++a) {
    double n = 0.0;
    for (double d : o.profiles.density[a]) n += d * dz * c.box.width;
    EXPECT_NEAR(n, c.species[a].count, 1e-9 * c.species[a].count);  // round-off only
  }
  // 300 cycles at each frequency, 16 looks each; the change waits for the
  // base's next mean crossing (< 1 cycle).
  EXPECT_NEAR(o.samples, 16.0 * 600, 16.0);
}

}  // namespace
}  // namespace gran
