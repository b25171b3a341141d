// Observables accumulated by the engine (core/edmd/observers.h): temperatures,
// profiles, histograms, pressure, wall fluxes.
#include "core/edmd/observers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <vector>

#include "core/edmd/predict.h"
#include "core/edmd/simulation.h"
#include "tests/support/periodic_gas.h"

namespace gran {
namespace {

// Elastic binary mixture (m2/m1 = 8) under gravity on a static base.
SimConfig elastic_mixture() {
  SimConfig c;
  c.species = {{"light", 60, 6.545e-2, 0.5}, {"heavy", 60, 5.236e-1, 0.5}};
  c.box.width = 12.0;
  c.box.height = 30.0;
  c.compartments = 1;
  c.restitution.law = RestitutionLaw::kConstant;
  c.restitution.r = 1.0;
  c.drive.waveform = Waveform::kNone;
  c.drive.frequency = 0.0;
  c.initial.temperature = 500.0;
  c.seed = 4;
  return c;
}

// The species start at the same kinetic temperature but the heavy disks hold
// 8x the potential energy: falling, they heat first; elastic collisions must
// then bring both species to one temperature (equilibrium in a gravity field
// has the same T at every height for every species).
TEST(Observers, ElasticMixtureUnderGravityReachesEqualTemperatures) {
  SamplingDef s;
  s.dt = 0.05;
  Simulation sim(elastic_mixture(), s);
  sim.advance(20.0);  // equilibration
  sim.take_samples();
  sim.advance(60.0);
  const auto samples = sim.take_samples();
  ASSERT_GT(samples.size(), 100u);
  // Temperature of each species in each sample, then block averages (20
  // blocks) to estimate the statistical error of the mean of T1 - T2.
  std::vector<double> diff, t1s;
  for (const auto& q : samples) {
    const double t1 = q.kinetic[0][0] / q.counts[0][0];
    const double t2 = q.kinetic[0][1] / q.counts[0][1];
    diff.push_back(t1 - t2);
    t1s.push_back(t1);
  }
  const int blocks = 20;
  const std::size_t per = diff.size() / blocks;
  std::vector<double> means;
  for (int b = 0; b < blocks; ++b) {
    means.push_back(std::accumulate(diff.begin() + b * per, diff.begin() + (b + 1) * per, 0.0) /
                    per);
  }
  const double mean = std::accumulate(means.begin(), means.end(), 0.0) / blocks;
  double var = 0.0;
  for (double m : means) var += (m - mean) * (m - mean);
  const double err = std::sqrt(var / (blocks - 1) / blocks);
  const double t_mean = std::accumulate(t1s.begin(), t1s.end(), 0.0) / t1s.size();
  // Equal within 4 standard errors of the block means (a false alarm about
  // once in 15000 seeds) and within 5 % (so a tiny error bar cannot hide a
  // real bias being called a pass).
  EXPECT_LT(std::fabs(mean), 4.0 * err + 1e-12) << "T1 - T2 = " << mean << " +- " << err;
  EXPECT_LT(std::fabs(mean), 0.05 * t_mean) << "T = " << t_mean;
  // The observables' own temperature (all looks since t = 0) is positive.
  const Observables o = sim.observables();
  ASSERT_EQ(o.temperature.size(), 2u);
  EXPECT_GT(o.temperature[0], 0.0);
}

// Both ways of taking the time averages account for every disk at every
// moment, in the profiles and in the histograms.
void expect_averages_integrate_to_the_disk_counts(SamplingDef::Averages mode) {
  SimConfig c;  // the paper's defaults, two compartments
  c.box.width = 40.0;
  SamplingDef sampling;
  sampling.averages = mode;
  Simulation sim(c, sampling);
  sim.advance(200 / 47.0);
  const Observables o = sim.observables();
  ASSERT_GT(o.samples, 0u);
  const double dz = o.profiles.z[1] - o.profiles.z[0];
  for (std::size_t a = 0; a < 2; ++a) {
    double n = 0.0;
    for (double d : o.profiles.density[a]) n += d * dz * c.box.width;
    // Every disk lies within the binned range at every moment: exact up to
    // round-off in the sums (of looks, or of the pieces of every flight).
    EXPECT_NEAR(n, c.species[a].count, 1e-9 * c.species[a].count);
    double by_comp = 0.0;
    for (const Profiles& p : o.profiles_by_compartment) {
      for (double d : p.density[a]) by_comp += d * dz * c.box.width / 2;
    }
    EXPECT_NEAR(by_comp, c.species[a].count, 1e-9 * c.species[a].count);
  }
  // Histograms: one count per disk and look (or its time integral), in
  // range or in under/overflow; 1e-12 relative: round-off of ~1e5 pieces.
  double total = 0.0;
  for (const auto& comp : o.vx) {
    for (const Histogram& h : comp) {
      total += std::accumulate(h.counts.begin(), h.counts.end(), 0.0) + h.underflow + h.overflow;
    }
  }
  EXPECT_NEAR(total, 90.0 * o.samples, 1e-12 * total);
  const Histogram& com = o.center_of_mass_x;
  EXPECT_NEAR(std::accumulate(com.counts.begin(), com.counts.end(), 0.0) + com.underflow +
                  com.overflow,
              o.samples, 1e-12 * o.samples);
  // Every collision is counted once, in some compartment.
  std::uint64_t m = 0;
  for (const auto& comp : o.collisions) {
    for (const auto& row : comp) m += std::accumulate(row.begin(), row.end(), std::uint64_t{0});
  }
  std::uint64_t disk_disk = 0;
  for (const auto& [name, n] : o.events_by_kind) {
    if (name == "disk_disk") disk_disk = n;
  }
  EXPECT_EQ(m, disk_disk);
  EXPECT_GT(o.wall_flux.base, 0.0);
  EXPECT_TRUE(std::isnan(o.pressure));  // walls: no bulk pressure
}

TEST(Observers, DensityProfilesIntegrateToTheDiskCounts) {
  expect_averages_integrate_to_the_disk_counts(SamplingDef::Averages::kExact);
}

TEST(Observers, DensityProfilesOfTheLooksIntegrateToTheDiskCounts) {
  expect_averages_integrate_to_the_disk_counts(SamplingDef::Averages::kLooks);
}

// Elastic hard disks at area fraction 0.3: the virial pressure must follow
// the hard-disk equation of state. Henderson's Z = (1 + phi^2/8)/(1 - phi)^2
// is within 0.5 % of simulations up to phi = 0.5; Z(0.3) = 2.064.
TEST(Observers, PeriodicHardDiskPressureFollowsTheEquationOfState) {
  const int n = 500;
  const double phi = 0.3, r = 0.25;
  const SimConfig c = test::periodic_gas({{"a", n, 1.0, 2 * r}}, phi);
  const double side = c.box.width;
  SamplingDef s;
  s.dt = 1.0;
  Simulation sim(c, s);
  sim.advance(kNever, 2000000);
  const Observables o = sim.observables();
  const double area = side * side;
  const double t = sim.total_energy() / n;  // K = N T in 2D
  const double z = o.pressure * area / (n * t);
  // 3 %: statistical error of the collision virial over ~1e6 collisions
  // is below 1 %, plus the finite-size and equilibration transient.
  EXPECT_NEAR(z, (1 + phi * phi / 8) / ((1 - phi) * (1 - phi)), 0.03 * 2.064);
}

}  // namespace
}  // namespace gran
