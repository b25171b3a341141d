#include "core/analysis/control_parameter.h"

#include <cmath>

#include <gtest/gtest.h>

namespace {

struct CaptionR {
  double width_in_sigma;
  double mass_ratio;
  double printed_R;
};

// paper-notes.md: every R printed in the figure captions (panels4, panels4dp).
constexpr CaptionR kCaptions[] = {
    {160, 8, 5.8},  {120, 8, 10.4}, {80, 8, 23.4}, {62, 8, 39.0},
    {240, 2, 2.6},  {220, 2, 3.1},  {200, 2, 3.7}, {160, 2, 5.8},
};

TEST(ControlParameter, ReproducesEveryCaptionToPrintedPrecision) {
  const double sigma = 0.5;  // cm
  for (const CaptionR& c : kCaptions) {
    gran::SimConfig config;
    config.box.width = c.width_in_sigma * sigma;
    config.species[1].mass = c.mass_ratio * config.species[0].mass;
    const double R = gran::control_parameter_R(config);
    // Printed with one decimal: the computed value must round to it.
    EXPECT_NEAR(R, c.printed_R, 0.05) << "Lx = " << c.width_in_sigma << " sigma";
    EXPECT_DOUBLE_EQ(std::round(R * 10) / 10, c.printed_R) << "Lx = " << c.width_in_sigma;
  }
}

TEST(ControlParameter, FollowsEachFactorOfEquationR) {
  const double base = gran::control_parameter_R(981, 6, 0.2, 47, 0.85, 90, 0.5, 40);
  // R is linear in g h, falls as (A nu)^-2 and grows as (N sigma / Lx)^2.
  EXPECT_NEAR(gran::control_parameter_R(981, 12, 0.2, 47, 0.85, 90, 0.5, 40), 2 * base,
              1e-12 * base);
  EXPECT_NEAR(gran::control_parameter_R(981, 6, 0.4, 47, 0.85, 90, 0.5, 40), base / 4,
              1e-12 * base);
  EXPECT_NEAR(gran::control_parameter_R(981, 6, 0.2, 47, 0.85, 90, 0.5, 80), base / 4,
              1e-12 * base);
  EXPECT_EQ(gran::control_parameter_R(981, 6, 0.2, 47, 1.0, 90, 0.5, 40), 0.0);
}

// R at the effective drive: the caption's formula with the amplitude of the
// triangle whose base moves as fast as this drive's while it moves. The
// triangle at scale 1 is the caption itself; a scale s divides R by s^2;
// the sawtooth rises at half the triangle's speed (2 A nu against 4 A nu), so
// its R is 4 times the triangle's at the same scale; the sine's mean |v| is
// the triangle's.
TEST(ControlParameter, EffectiveRUsesTheTriangleEquivalentAmplitude) {
  gran::SimConfig c;
  c.box.width = 40.0;
  c.drive.waveform = gran::Waveform::kTriangle;
  c.drive.scale = 1.0;
  const double R = gran::control_parameter_R(c);
  EXPECT_DOUBLE_EQ(gran::effective_control_parameter_R(c), R);
  c.drive.scale = 0.5;
  EXPECT_NEAR(gran::effective_control_parameter_R(c), 4.0 * R, 1e-12 * R);
  EXPECT_DOUBLE_EQ(gran::control_parameter_R(c), R);  // the caption's R stays the caption's
  c.drive.waveform = gran::Waveform::kSawtooth;
  EXPECT_NEAR(gran::triangle_equivalent_amplitude(c.drive), 0.25 * c.drive.amplitude, 1e-15);
  EXPECT_NEAR(gran::effective_control_parameter_R(c), 16.0 * R, 1e-12 * R);
  c.drive.waveform = gran::Waveform::kSine;
  EXPECT_NEAR(gran::effective_control_parameter_R(c), 4.0 * R, 1e-12 * R);
  c.drive.waveform = gran::Waveform::kNone;
  EXPECT_TRUE(std::isinf(gran::effective_control_parameter_R(c)));
}

}  // namespace
