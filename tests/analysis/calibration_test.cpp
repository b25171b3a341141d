// The calibration of drive.scale to figpdv's four speeds
// (core/analysis/calibration.h) on synthetic speeds whose answer is known.
#include "core/analysis/calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace gran {
namespace {

const std::array<double, 4> kPaper = {38.29, 22.12, 59.44, 32.40};

// Speeds that are power laws of the scale with four different exponents,
// all equal to the paper's at s0: the fit finds s0 from a ladder that does
// not hold it, to round-off.
std::vector<CalibrationPoint> power_laws(double s0, const std::vector<double>& ladder,
                                         double noise = 0.0, unsigned seed = 1) {
  const double b[4] = {0.55, 0.8, 0.45, 0.7};
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, noise > 0.0 ? noise : 1.0);
  std::vector<CalibrationPoint> out;
  for (double s : ladder) {
    CalibrationPoint p;
    p.scale = s;
    for (int k = 0; k < 4; ++k)
      p.v[k] = kPaper[k] * std::pow(s / s0, b[k]) * (noise > 0.0 ? std::exp(noise * n(rng)) : 1.0);
    out.push_back(p);
  }
  return out;
}

TEST(Calibration, RecoversAKnownScaleFromPowerLawSpeeds) {
  for (double s0 : {0.17, 0.3137, 0.52}) {
    const CalibrationFit f = fit_calibration(power_laws(s0, {0.1, 0.141, 0.2, 0.283, 0.4, 0.566, 0.8}), kPaper);
    ASSERT_TRUE(std::isfinite(f.scale)) << f.why;
    EXPECT_NEAR(f.scale, s0, 1e-12 * s0);
    EXPECT_TRUE(f.bracketed);
    EXPECT_GE(f.points_used, 3);
  }
}

// With 2 % noise on every speed (what 2 seeds of 1e5 cycles leave) the
// scale is found within 5 %: a 2 % speed error moves ln s by 2 % / b, b the
// exponents' typical size 0.6, i.e. 3 %; four speeds average it down.
TEST(Calibration, ToleratesNoisySpeeds) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const CalibrationFit f =
        fit_calibration(power_laws(0.31, {0.2, 0.24, 0.283, 0.34, 0.4, 0.48}, 0.02, seed), kPaper);
    EXPECT_NEAR(f.scale, 0.31, 0.05 * 0.31) << "seed " << seed;
  }
}

// The best point at the end of the ladder: still fitted (extrapolated on the
// local power law), but flagged as not bracketed; too few points or
// unusable speeds give no fit at all.
TEST(Calibration, SaysWhenTheLadderDoesNotBracketTheFit) {
  const CalibrationFit edge = fit_calibration(power_laws(0.9, {0.2, 0.283, 0.4, 0.566}), kPaper);
  EXPECT_FALSE(edge.bracketed);
  EXPECT_NEAR(edge.scale, 0.9, 1e-9);
  std::vector<CalibrationPoint> few = power_laws(0.3, {0.2, 0.4});
  EXPECT_TRUE(std::isnan(fit_calibration(few, kPaper).scale));
  std::vector<CalibrationPoint> bad = power_laws(0.3, {0.2, 0.28, 0.4});
  bad[1].v[2] = std::nan("");
  EXPECT_TRUE(std::isnan(fit_calibration(bad, kPaper).scale));
  EXPECT_THROW(fit_calibration(few, kPaper, 1.0), std::invalid_argument);
}

TEST(Calibration, CostIsTheSumOfSquaredLogRatios) {
  CalibrationPoint p;
  p.v = {kPaper[0] * std::exp(0.1), kPaper[1] * std::exp(-0.2), kPaper[2], kPaper[3] * std::exp(0.3)};
  EXPECT_NEAR(calibration_cost(p, kPaper), 0.01 + 0.04 + 0.09, 1e-12);
}

}  // namespace
}  // namespace gran
