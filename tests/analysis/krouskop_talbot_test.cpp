// The Krouskop-Talbot energy changes (eq. f21) in both readings of mu against
// hand-computed values and the closed form, the reduced reading against a
// Monte Carlo average of the collision rule, both weightings of dK, the
// binning against N~, and the split of a window into full and empty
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
// (1 + r)/(2 sqrt 2) = 1.85/2.828427 = 0.6540738.
// Literal, mu_mn = m_m/(m_m + m_n):
//   dE11 = 0.5 * 0.6540738 * -0.15 = -0.04905553
//   dE12 = (1/9) * 0.6540738 * 0.2611111 = 0.01897621
//   dE21 = (8/9) * 0.6540738 * -0.4673611 = -0.2717232
//   dE22 = 0.5 * 0.6540738 * -0.05625 = -0.01839582
// Reduced mass, mu_mn = m_m m_n/(m_m + m_n): the literal times m_n:
//   dE11 = -0.04905553, dE12 = 0.1518097, dE21 = -0.2717232, dE22 = -0.1471666
TEST(KrouskopTalbot, LiteralReadingMatchesHandValues) {
  const double r = 0.85;
  const KTMu lit = KTMu::kMassFraction;
  EXPECT_NEAR(krouskop_talbot_dE(1, 1, 1, 1, r, lit), -0.04905553, 1e-8);
  EXPECT_NEAR(krouskop_talbot_dE(1, 8, 1, 3, r, lit), 0.01897621, 1e-8);
  EXPECT_NEAR(krouskop_talbot_dE(8, 1, 3, 1, r, lit), -0.2717232, 1e-7);
  EXPECT_NEAR(krouskop_talbot_dE(8, 8, 3, 3, r, lit), -0.01839582, 1e-8);
}

TEST(KrouskopTalbot, ReducedMassReadingIsTheDefaultAndMatchesHandValues) {
  const double r = 0.85;
  EXPECT_NEAR(krouskop_talbot_dE(1, 1, 1, 1, r), -0.04905553, 1e-8);
  EXPECT_NEAR(krouskop_talbot_dE(1, 8, 1, 3, r), 0.1518097, 1e-7);
  EXPECT_NEAR(krouskop_talbot_dE(8, 1, 3, 1, r), -0.2717232, 1e-7);
  EXPECT_NEAR(krouskop_talbot_dE(8, 8, 3, 3, r), -0.1471666, 1e-7);
}

// With the reduced mass dE is an energy: for equal masses at equal T it is
// -(1 - r^2) T / (4 sqrt 2), whatever the mass (the literal reading instead
// scales as 1/m).
TEST(KrouskopTalbot, EqualSpeciesAtEqualTemperatureLoseTheClosedForm) {
  for (double m : {0.06545, 0.5236, 3.0}) {
    for (double T : {50.0, 700.0}) {
      for (double r : {0.85, 0.5, 1.0}) {
        const double expected = -(1.0 - r * r) * T / (4.0 * std::sqrt(2.0));
        EXPECT_NEAR(krouskop_talbot_dE(m, m, T, T, r), expected, 1e-12 * T) << m << " " << T;
      }
    }
  }
}

// M11 = 10, M12 = 30, M22 = 5, the literal mu:
//   per collision: dK1 = (-0.04905553*10 + 0.01897621*30)/40 = 0.001968278
//                  dK2 = (-0.2717232*30 - 0.01839582*5)/35 = -0.2355336
//   per participant: dK1 = (-0.04905553*20 + 0.01897621*30)/50 = -0.008236486
//                    dK2 = (-0.2717232*30 - 0.01839582*10)/40 = -0.2083913
TEST(KrouskopTalbot, BalanceWeightsByCollisionFrequenciesBothWays) {
  const KTBalance b = krouskop_talbot_balance(1, 8, 1, 3, 10, 30, 5, 0.85,
                                              {KTMu::kMassFraction, KTCount::kPerCollision});
  EXPECT_NEAR(b.dK1, 0.001968278, 1e-8);
  EXPECT_NEAR(b.dK2, -0.2355336, 1e-7);
  const KTBalance p = krouskop_talbot_balance(1, 8, 1, 3, 10, 30, 5, 0.85,
                                              {KTMu::kMassFraction, KTCount::kPerParticipant});
  EXPECT_NEAR(p.dK1, -0.008236486, 1e-8);
  EXPECT_NEAR(p.dK2, -0.2083913, 1e-7);
  const KTBalance none = krouskop_talbot_balance(1, 8, 1, 3, 0, 0, 5, 0.85);
  EXPECT_TRUE(std::isnan(none.dK1));
  EXPECT_NEAR(none.dK2, none.dE22, 1e-15);
}

// A record where the two readings of mu must disagree in sign: a light grain
// at T1 = 1 meets heavy ones at T2 = 3 as often as light ones (M11 = M12 =
// 10). The reduced mass weighs the heavy partner's gain m2/m1 = 8 times more
// than the mass fraction does:
//   literal  dK1 = (-0.04905553*10 + 0.01897621*10)/20 = -0.01503966 < 0
//   reduced  dK1 = (-0.04905553*10 + 0.1518097*10)/20  = 0.05137709 > 0.
TEST(KrouskopTalbot, TheTwoReadingsOfMuDifferInSignOnASyntheticRecord) {
  const KTReading literal{KTMu::kMassFraction, KTCount::kPerCollision};
  const KTReading reduced{KTMu::kReducedMass, KTCount::kPerCollision};
  const double lit = krouskop_talbot_balance(1, 8, 1, 3, 10, 10, 5, 0.85, literal).dK1;
  const double red = krouskop_talbot_balance(1, 8, 1, 3, 10, 10, 5, 0.85, reduced).dK1;
  EXPECT_NEAR(lit, -0.01503966, 1e-8);
  EXPECT_NEAR(red, 0.05137709, 1e-8);
  // The same through the bins of a record of such windows.
  std::vector<FullCompartmentSample> w(12, {20, 1.0, 3.0, 10, 10, 5, 1.0});
  const std::vector<KTBin> bins = bin_by_light_count(w, 1, 8, 0.85);
  ASSERT_EQ(bins.size(), 1u);
  EXPECT_LT(bins[0].balance(literal).dK1, 0.0);
  EXPECT_GT(bins[0].balance(reduced).dK1, 0.0);
}

TEST(KrouskopTalbot, ElasticEquipartitionExchangesNothing) {
  for (KTMu mu : {KTMu::kReducedMass, KTMu::kMassFraction}) {
    EXPECT_NEAR(krouskop_talbot_dE(1, 8, 2.5, 2.5, 1.0, mu), 0.0, 1e-14);
    EXPECT_NEAR(krouskop_talbot_dE(8, 1, 2.5, 2.5, 1.0, mu), 0.0, 1e-14);
  }
  // The paper's remark: for T2/T1 > 1 a light grain gains energy from a heavy one.
  EXPECT_GT(krouskop_talbot_dE(1, 8, 1.0, 3.0, 0.85), 0.0);
}

// The reduced reading has the sign and the relative weights of the
// collision rule's own average: a Monte Carlo average of the rule over
// Maxwellian velocities (component variance T/m), impact direction n = x
// (isotropy), collisions weighted by the flux g_n > 0, equals 2 sqrt 2 dE
// (core/analysis/krouskop_talbot.h). 1e6 pairs; agreement within 4 standard
// errors of the weighted mean.
TEST(KrouskopTalbot, ReducedReadingIsTheCollisionRulesAverageUpToAConstant) {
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
  EXPECT_NEAR(mean, 2.0 * std::sqrt(2.0) * krouskop_talbot_dE(mm, mn, Tm, Tn, r), 4 * se);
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
  EXPECT_TRUE(std::isnan(bins[0].balance().dK1));
  EXPECT_NEAR(bins[0].balance().dK2, krouskop_talbot_dE(8, 8, 3, 3, 0.85), 1e-15);
  EXPECT_EQ(bins[1].light, 15);
  EXPECT_DOUBLE_EQ(bins[1].M11, 2.0);
  EXPECT_EQ(bins[2].light, 20);
  EXPECT_EQ(bins[2].samples, 2);
  EXPECT_DOUBLE_EQ(bins[2].T1, 1.75);
  EXPECT_DOUBLE_EQ(bins[2].T2, 4.5);
  EXPECT_DOUBLE_EQ(bins[2].M11, 30.0 / 4.0);
  EXPECT_DOUBLE_EQ(bins[2].M12, 60.0 / 4.0);
  for (const KTReading& k : kKTReadings) {
    EXPECT_NEAR(bins[2].balance(k).dK1,
                krouskop_talbot_balance(1, 8, 1.75, 4.5, 7.5, 15, 2.5, 0.85, k).dK1, 1e-15);
  }
  s[1].duration = 0.0;
  EXPECT_THROW(bin_by_light_count(s, 1, 8, 0.85), std::invalid_argument);
}

/// A window of two compartments (one z bin each) with the time integrals
/// occ[c] = {light, heavy} of the counts, ke[c] of m v^2/2, over `looks`, and
/// the collisions n[c] = {11, 12, 22}.
WindowTally window(double looks, std::vector<std::vector<double>> occ,
                   std::vector<std::vector<double>> ke,
                   std::vector<std::vector<std::uint64_t>> n) {
  WindowTally w;
  w.t0 = 1.0;
  w.t1 = 1.5;
  w.looks = looks;
  w.occupancy.assign(2, std::vector<std::vector<double>>(2));
  w.kinetic = w.occupancy;
  w.collisions.assign(2, std::vector<std::vector<std::uint64_t>>(2, std::vector<std::uint64_t>(2)));
  for (int c = 0; c < 2; ++c) {
    for (int mu = 0; mu < 2; ++mu) {
      w.occupancy[c][mu] = {occ[c][mu]};
      w.kinetic[c][mu] = {ke[c][mu]};
    }
    w.collisions[c][0][0] = n[c][0];
    w.collisions[c][0][1] = n[c][1];
    w.collisions[c][1][1] = n[c][2];
  }
  return w;
}

TEST(KrouskopTalbot, SplitWindowTakesTheHeavierCompartmentAndItsTimeAverages) {
  // Over 10 looks compartment 1 holds 55 heavy grain-looks against 25: it is
  // full. N~ = round(75 / 10) = 8 (7.5 rounds up); T1 = 150 / 75 = 2,
  // T2 = 165 / 55 = 3: the time averages of <m v^2/2> per grain.
  const WindowTally w = window(10, {{5, 25}, {75, 55}}, {{5, 50}, {150, 165}}, {{4, 3, 3}, {4, 9, 3}});
  const WindowSplit s = split_window(w);
  ASSERT_EQ(s.full, 1);
  EXPECT_EQ(s.sample.light, 8);
  EXPECT_DOUBLE_EQ(s.sample.T1, 2.0);
  EXPECT_DOUBLE_EQ(s.sample.T2, 3.0);
  EXPECT_EQ(s.sample.M11, 4.0);  // the full compartment's collisions only
  EXPECT_EQ(s.sample.M12, 9.0);
  EXPECT_EQ(s.sample.M22, 3.0);
  EXPECT_EQ(s.sample.duration, 0.5);

  // Heavy grains split evenly over the window, or no look: no full compartment.
  EXPECT_EQ(split_window(window(10, {{5, 40}, {75, 40}}, {{1, 1}, {1, 1}}, {{0, 0, 0}, {0, 0, 0}})).full, -1);
  EXPECT_EQ(split_window(window(0, {{0, 0}, {0, 0}}, {{0, 0}, {0, 0}}, {{0, 0, 0}, {0, 0, 0}})).full, -1);
  // A full compartment with no light grain: T1 = 0 (no light temperature).
  const WindowSplit no_light =
      split_window(window(10, {{80, 10}, {0, 70}}, {{80, 10}, {0, 70}}, {{0, 0, 0}, {0, 0, 1}}));
  EXPECT_EQ(no_light.full, 1);
  EXPECT_EQ(no_light.sample.light, 0);
  EXPECT_EQ(no_light.sample.T1, 0.0);
  // Three compartments are not what the analysis is about.
  WindowTally three = w;
  three.occupancy.push_back(three.occupancy[0]);
  EXPECT_THROW(split_window(three), std::invalid_argument);
}

}  // namespace
}  // namespace gran
