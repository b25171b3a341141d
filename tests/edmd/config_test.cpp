#include "core/edmd/config.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

namespace {

bool mentions(const std::vector<gran::ConfigIssue>& issues, const std::string& field) {
  return std::any_of(issues.begin(), issues.end(),
                     [&](const gran::ConfigIssue& i) { return i.field == field; });
}

TEST(SimConfig, DefaultsArePaperParametersAndValid) {
  const gran::SimConfig config;
  EXPECT_TRUE(config.validate().empty());
  EXPECT_EQ(config.total_count(), 90);
  EXPECT_DOUBLE_EQ(config.mean_diameter(), 0.5);
  // v0 = sqrt(g sigma) by default (paper, Section II).
  EXPECT_DOUBLE_EQ(config.cutoff_velocity(), std::sqrt(981.0 * 0.5));
}

TEST(SimConfig, ValidateNamesEveryBadField) {
  gran::SimConfig config;
  config.species[1].mass = -1.0;
  config.restitution.r = 1.5;
  config.barrier.height = 100.0;
  config.drive.frequency = 0.0;
  const auto issues = config.validate();
  EXPECT_TRUE(mentions(issues, "species.1.mass"));
  EXPECT_TRUE(mentions(issues, "restitution.r"));
  EXPECT_TRUE(mentions(issues, "barrier.height"));
  EXPECT_TRUE(mentions(issues, "drive.frequency"));
  EXPECT_EQ(issues.size(), 4u);
}

TEST(SimConfig, RejectsADensityTooHighToPlace) {
  gran::SimConfig config;
  config.species[0].count = 100000;
  EXPECT_TRUE(mentions(config.validate(), "species"));
}

TEST(SimConfig, RejectsPeriodicAlongGravity) {
  gran::SimConfig config;
  config.box.periodic_z = true;
  EXPECT_TRUE(mentions(config.validate(), "box.periodic_z"));
  config.gravity = 0.0;
  config.drive.waveform = gran::Waveform::kNone;
  EXPECT_FALSE(mentions(config.validate(), "box.periodic_z"));
}

TEST(SimConfig, DriveScaleHasARange) {
  gran::SimConfig config;
  for (double bad : {0.0, -0.5, 10.5, std::nan("")}) {
    config.drive.scale = bad;
    EXPECT_TRUE(mentions(config.validate(), "drive.scale")) << bad;
  }
  config.drive.scale = 0.3;
  EXPECT_TRUE(config.validate().empty());
  EXPECT_DOUBLE_EQ(config.drive.effective_amplitude(), 0.3 * config.drive.amplitude);
}

// The stroke that must fit in the box is the one the base really moves.
TEST(SimConfig, BoxHeightCheckUsesTheEffectiveStroke) {
  gran::SimConfig config;
  config.box.height = 2.0;
  config.drive.amplitude = 1.0;  // stroke 2 cm + diameter 0.5 cm > 2 cm
  config.drive.scale = 1.0;
  EXPECT_TRUE(mentions(config.validate(), "box.height"));
  config.drive.scale = 0.5;  // effective stroke 1 cm
  EXPECT_FALSE(mentions(config.validate(), "box.height"));
}

// restitution.base only acts with the constant base law; a value given with
// another law would be silently ignored, so it is an error naming the field.
TEST(SimConfig, BaseRestitutionNeedsTheConstantLaw) {
  gran::SimConfig config;
  config.restitution.base = 0.8;
  for (gran::BaseLaw law : {gran::BaseLaw::kElastic, gran::BaseLaw::kVelocityDependent}) {
    config.restitution.base_law = law;
    const auto issues = config.validate();
    ASSERT_TRUE(mentions(issues, "restitution.base")) << to_string(law);
    EXPECT_NE(issues.front().allowed.find("constant"), std::string::npos);
  }
  config.restitution.base_law = gran::BaseLaw::kConstant;
  EXPECT_TRUE(config.validate().empty());
}

// Each enum's names are one table: every value's name reads back as the
// value, and another text is refused.
template <class E, std::size_t N>
void expect_round_trip(const gran::Named<E> (&table)[N]) {
  for (const gran::Named<E>& n : table) {
    EXPECT_STREQ(to_string(n.value), n.name);
    E back{};
    ASSERT_TRUE(from_string(n.name, back)) << n.name;
    EXPECT_EQ(back, n.value);
  }
  E none{};
  EXPECT_FALSE(from_string("bogus", none));
}

TEST(SimConfig, EnumNamesReadBack) {
  expect_round_trip(gran::kRestitutionLawNames);
  expect_round_trip(gran::kBaseLawNames);
  expect_round_trip(gran::kWaveformNames);
  expect_round_trip(gran::kInitialLayoutNames);
}

}  // namespace
