// The Krouskop-Talbot energy changes against hand-computed values, the
// per-collision form against a Monte Carlo average of the collision rule, and
// the binning against N~, and the split of a window into full and empty
// compartments.
#include "core/analysis/krouskop_talbot.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace gran {
namespace {

// m1 = 1, m2 = 8, T1 = 1, T2 = 3, r = 0.85 by hand:
//   bracket_12 = 1.85 (3*1 + 1*8)/(1*9) - 2 = 1.85*11/9 - 2 = 0.2611111
//   bracket_11 = 1.85 (2*1)/(1*2) - 2 = -0.15 (= (r - 1) T/m)
//   bracket_21 = 1.85 (1*8 + 3*1)/(8*9) - 2*3/8 = 0.2826389 - 0.75 = -0.4673611
//   bracket_22 = (r - 1) T2/m2 = -0.05625
// printed: mu_mn (1+r)/(2 sqrt 2) bracket, mu_mn = m_m/(m_m + m_n), (1.85/2.828427 = 0.6540738)
//   dE11 = 0.5 * 0.6540738 * -0.15 = -0.04905553
//   dE12 = (1/9) * 0.6540738 * 0.2611111 = 0.01897621
//   dE21 = (8/9) * 0.6540738 * -0.4673611 = -0.2717232
//   dE22 = 0.5 * 0.6540738 * -0.05625 = -0.01839582
// per collision: m_m m_n/(m_m + m_n) (1 + r) bracket
//   dE11 = 0.5 * 1.85 * -0.15 = -0.13875,  dE12 = (8/9) 1.85 0.2611111 = 0.4293827
//   dE21 = (8/9) 1.85 (-0.4673611) = -0.7685494,  dE22 = 4 * 1.85 * -0.05625 = -0.41625
TEST(KrouskopTalbot, PrintedFormulaMatchesHandValues) {
  const double r = 0.85;
  EXPECT_NEAR(krouskop_talbot_dE(1, 1, 1, 1, r), -0.04905553, 1e-8);
  EXPECT_NEAR(krouskop_talbot_dE(1, 8, 1, 3, r), 0.01897621, 1e-8);
  EXPECT_NEAR(krouskop_talbot_dE(8, 1, 3, 1, r), -0.2717232, 1e-7);
  EXPECT_NEAR(krouskop_talbot_dE(8, 8, 3, 3, r), -0.01839582, 1e-8);
}

TEST(KrouskopTalbot, PerCollisionFormMatchesHandValues) {
  const double r = 0.85;
  const KTConvention c = KTConvention::kPerCollision;
  EXPECT_NEAR(krouskop_talbot_dE(1, 1, 1, 1, r, c), -0.13875, 1e-12);
  EXPECT_NEAR(krouskop_talbot_dE(1, 8, 1, 3, r, c), 0.4293827, 1e-7);
  EXPECT_NEAR(krouskop_talbot_dE(8, 1, 3, 1, r, c), -0.7685494, 1e-7);
  EXPECT_NEAR(krouskop_talbot_dE(8, 8, 3, 3, r, c), -0.41625, 1e-12);
}

TEST(KrouskopTalbot, BalanceWeightsByCollisionFrequencies) {
  // M11 = 10, M12 = 30, M22 = 5:
  //   dK1 = (-0.04905553*10 + 0.01897621*30)/40 = 0.001968278
  //   dK2 = (-0.2717232*30 - 0.01839582*5)/35 = -0.2355336
  const KTBalance b = krouskop_talbot_balance(1, 8, 1, 3, 10, 30, 5, 0.85);
  EXPECT_NEAR(b.dK1, 0.001968278, 1e-8);
  EXPECT_NEAR(b.dK2, -0.2355336, 1e-7);
  const KTBalance none = krouskop_talbot_balance(1, 8, 1, 3, 0, 0, 5, 0.85);
  EXPECT_TRUE(std::isnan(none.dK1));
  EXPECT_NEAR(none.dK2, none.dE22, 1e-15);
}

TEST(KrouskopTalbot, ElasticEquipartitionExchangesNothing) {
  for (KTConvention c : {KTConvention::kPrinted, KTConvention::kPerCollision}) {
    EXPECT_NEAR(krouskop_talbot_dE(1, 8, 2.5, 2.5, 1.0, c), 0.0, 1e-14);
    EXPECT_NEAR(krouskop_talbot_dE(8, 1, 2.5, 2.5, 1.0, c), 0.0, 1e-14);
  }
  // The paper's remark: for T2/T1 > 1 a light grain gains energy from a heavy one.
  EXPECT_GT(krouskop_talbot_dE(1, 8, 1.0, 3.0, 0.85), 0.0);
}

TEST(KrouskopTalbot, PerCollisionFormIsTheAverageOfTheCollisionRule) {
  // Monte Carlo: Maxwellian velocities (component variance T/m), impact
  // direction n = x (isotropy), collisions weighted by the flux g_n > 0; the
  // rule v_m' = v_m - mu_nm (1 + r) g_n n. 1e6 pairs; agreement within 4
  // standard errors of the weighted mean.
  const double mm = 1.0, mn = 8.0, Tm = 1.0, Tn = 3.0, r = 0.85;
  std::mt19937_64 rng(17);
  std::normal_distribution<double> gm(0.0, std::sqrt(Tm / mm)), gn(0.0, std::sqrt(Tn / mn));
  double sw = 0.0, sw2 = 0.0, swx = 0.0, swx2 = 0.0;
  const double mu_nm = mn / (mm + mn);
  for (int i = 0; i < 1000000; ++i) {
    const double vmx = gm(rng), vmy = gm(rng), vnx = gn(rng);
    const double g = vmx - vnx;
    if (g <= 0.0) continue;
    const double vx2 = vmx - mu_nm * (1 + r) * g;
    const double dE = 0.5 * mm * ((vx2 * vx2 + vmy * vmy) - (vmx * vmx + vmy * vmy));
    sw += g;
    sw2 += g * g;
    swx += g * dE;
    swx2 += g * dE * dE;
  }
  const double mean = swx / sw;
  // Standard error of a weighted mean, with Kish's n_eff = (sum w)^2 / sum w^2.
  const double var = swx2 / sw - mean * mean;
  const double se = std::sqrt(var / (sw * sw / sw2));
  EXPECT_NEAR(mean, krouskop_talbot_dE(mm, mn, Tm, Tn, r, KTConvention::kPerCollision), 4 * se);
}

TEST(KrouskopTalbot, BinsByLightCountWithRatesAndMeanTemperatures) {
  std::vector<FullCompartmentSample> s = {
      {20, 1.0, 3.0, 10, 30, 5, 1.0},
      {20, 2.0, 5.0, 20, 30, 5, 3.0},  // same N~: T1 = (1*1 + 2*3)/4 = 1.75, T2 = 4.5
      {15, 1.0, 3.0, 4, 8, 2, 2.0},
      {0, 0.0, 3.0, 0, 0, 6, 1.0},
  };
  const auto bins = bin_by_light_count(s, 1, 8, 0.85);
  ASSERT_EQ(bins.size(), 3u);
  EXPECT_EQ(bins[0].light, 0);
  EXPECT_TRUE(std::isnan(bins[0].balance.dK1));
  EXPECT_NEAR(bins[0].balance.dK2, krouskop_talbot_dE(8, 8, 3, 3, 0.85), 1e-15);
  EXPECT_EQ(bins[1].light, 15);
  EXPECT_DOUBLE_EQ(bins[1].M11, 2.0);
  EXPECT_EQ(bins[2].light, 20);
  EXPECT_EQ(bins[2].samples, 2);
  EXPECT_DOUBLE_EQ(bins[2].T1, 1.75);
  EXPECT_DOUBLE_EQ(bins[2].T2, 4.5);
  EXPECT_DOUBLE_EQ(bins[2].M11, 30.0 / 4.0);
  EXPECT_DOUBLE_EQ(bins[2].M12, 60.0 / 4.0);
  EXPECT_NEAR(bins[2].balance.dK1, krouskop_talbot_balance(1, 8, 1.75, 4.5, 7.5, 15, 2.5, 0.85).dK1,
              1e-15);
  s[1].duration = 0.0;
  EXPECT_THROW(bin_by_light_count(s, 1, 8, 0.85), std::invalid_argument);
}

OccupationSample sample(std::vector<std::vector<int>> counts,
                        std::vector<std::vector<double>> kinetic) {
  OccupationSample s;
  s.counts = std::move(counts);
  s.kinetic = std::move(kinetic);
  return s;
}

/// A tally with n[c] = {n11, n12, n22} in compartment c (n21 mirrors n12).
CollisionTally tally(std::uint64_t a11, std::uint64_t a12, std::uint64_t a22, std::uint64_t b11,
                     std::uint64_t b12, std::uint64_t b22) {
  return {{{a11, a12}, {a12, a22}}, {{b11, b12}, {b12, b22}}};
}

TEST(KrouskopTalbot, SplitWindowTakesTheHeavierCompartmentAndItsCountIncrements) {
  // Compartment 1 (index 1) holds more heavy grains over the window (5 + 6
  // against 3 + 2): it is full. N~ = round((7 + 8)/2) = 8 (7.5 rounds up);
  // T1 = mean of 14/7 and 24/8 = 2.5; T2 = mean of 10/5 and 18/6 = 2.5.
  const std::vector<OccupationSample> w = {sample({{1, 3}, {7, 5}}, {{1.0, 3.0}, {14.0, 10.0}}),
                                           sample({{0, 2}, {8, 6}}, {{0.0, 2.0}, {24.0, 18.0}})};
  const CollisionTally before = tally(1, 2, 3, 10, 20, 30);
  const CollisionTally after = tally(5, 5, 5, 14, 29, 33);
  const WindowSplit s = split_window(w, before, after, 0.5);
  ASSERT_EQ(s.full, 1);
  EXPECT_EQ(s.sample.light, 8);
  EXPECT_DOUBLE_EQ(s.sample.T1, 2.5);
  EXPECT_DOUBLE_EQ(s.sample.T2, 2.5);
  EXPECT_EQ(s.sample.M11, 4.0);  // the full compartment's increments only
  EXPECT_EQ(s.sample.M12, 9.0);
  EXPECT_EQ(s.sample.M22, 3.0);
  EXPECT_EQ(s.sample.duration, 0.5);

  // Heavy grains split evenly over the window: no full compartment.
  const std::vector<OccupationSample> even = {sample({{1, 3}, {7, 4}}, {{1, 3}, {7, 4}}),
                                              sample({{1, 4}, {7, 3}}, {{1, 4}, {7, 3}})};
  EXPECT_EQ(split_window(even, before, after, 0.5).full, -1);
  EXPECT_EQ(split_window({}, before, after, 0.5).full, -1);
  // A full compartment with no light grain: T1 = 0 (no light temperature).
  const WindowSplit none =
      split_window({sample({{0, 1}, {5, 8}}, {{0, 1}, {5, 8}})}, before, after, 1);
  EXPECT_EQ(none.full, 1);
  EXPECT_EQ(none.sample.light, 5);
  const WindowSplit no_light =
      split_window({sample({{5, 1}, {0, 8}}, {{5, 1}, {0, 8}})}, before, after, 1);
  EXPECT_EQ(no_light.sample.light, 0);
  EXPECT_EQ(no_light.sample.T1, 0.0);
  // Three compartments are not what the analysis is about.
  const CollisionTally three = {before[0], before[1], before[1]};
  EXPECT_THROW(split_window(w, three, three, 1), std::invalid_argument);
}

TEST(KrouskopTalbot, PerCollisionBalanceOfABinNeedsALightTemperature) {
  KTBin b;
  b.light = 20;
  b.T1 = 1.0, b.T2 = 3.0, b.M11 = 1, b.M12 = 2, b.M22 = 3;
  const std::optional<KTBalance> k = per_collision_balance(b, 1, 8, 0.85);
  ASSERT_TRUE(k.has_value());
  EXPECT_DOUBLE_EQ(
      k->dK1, krouskop_talbot_balance(1, 8, 1, 3, 1, 2, 3, 0.85, KTConvention::kPerCollision).dK1);
  b.light = 0;
  EXPECT_FALSE(per_collision_balance(b, 1, 8, 0.85).has_value());
  b.light = 3;
  b.T1 = std::nan("");
  EXPECT_FALSE(per_collision_balance(b, 1, 8, 0.85).has_value());
}

}  // namespace
}  // namespace gran
