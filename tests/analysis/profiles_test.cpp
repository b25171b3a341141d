// The figprofili claims computed on constructed exponential profiles.
#include "core/analysis/profiles.h"

#include <cmath>

#include <gtest/gtest.h>

namespace gran {
namespace {

// Bin centres z = 0.25 + 0.5 k cm, k < 80. Light: T = 4 e^(-z/20), heavy:
// T = 8 e^(-z/5): the heavy are hotter at the base and colder above
// 4 e^(-z/20) = 8 e^(-z/5), i.e. z (1/5 - 1/20) = ln 2, z = 4.62 cm.
// Densities: light peaked at z = 6, heavy at z = 2. Above z = 6 the "full"
// profiles are 1.5 times the reference ones.
Profiles make(double scale_high) {
  Profiles p;
  p.density.assign(2, {});
  p.temperature.assign(2, {});
  for (int k = 0; k < 80; ++k) {
    const double z = 0.25 + 0.5 * k;
    p.z.push_back(z);
    const double high = z > 6.0 ? scale_high : 1.0;
    p.density[0].push_back(high * std::exp(-std::pow((z - 6.0) / 4.0, 2)));
    p.density[1].push_back(high * std::exp(-std::pow((z - 2.0) / 2.0, 2)));
    p.temperature[0].push_back(high * 4.0 * std::exp(-z / 20.0));
    p.temperature[1].push_back(high * 8.0 * std::exp(-z / 5.0));
  }
  return p;
}

TEST(Profiles, ClaimsOnConstructedProfiles) {
  const Profiles full = make(1.5), ref = make(1.0);
  const ProfileClaims c = profile_claims(full, &ref, 6.0);
  EXPECT_TRUE(c.heavy_hotter_at_base);
  EXPECT_NEAR(c.temperature_crossover_z, 4.75, 1e-12);  // first bin centre above 4.62
  EXPECT_DOUBLE_EQ(c.density_peak_z[0],
                   6.25);  // 5.75 and 6.25 tie in shape; the 1.5 above z = 6 wins
  EXPECT_DOUBLE_EQ(c.density_peak_z[1], 1.75);  // 1.75 and 2.25 tie: the first bin is kept
  EXPECT_GT(c.light_fraction_above, 0.9);
  EXPECT_NEAR(c.decay_length[0], 20.0, 1e-9);
  EXPECT_NEAR(c.decay_length[1], 5.0, 1e-9);
  EXPECT_NEAR(c.density_ratio_above[0], 1.5, 1e-12);
  EXPECT_NEAR(c.temperature_ratio_above[1], 1.5, 1e-12);
  Profiles bad = ref;
  bad.z.pop_back();
  EXPECT_THROW(profile_claims(full, &bad, 6.0), std::invalid_argument);
}

}  // namespace
}  // namespace gran
