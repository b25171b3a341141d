#include "server/io/config_json.h"

#include <gtest/gtest.h>

#include "server/io/json_reader.h"

namespace {

using nlohmann::json;

std::string field_of(const json& doc) {
  try {
    gran::sim_config_from_json(doc);
  } catch (const gran::FieldError& e) {
    return e.field();
  }
  return "<no error>";
}

TEST(ConfigJson, RoundTripsEveryKey) {
  gran::SimConfig config;
  config.species[1].mass = 0.1309;
  config.drive.waveform = gran::Waveform::kSine;
  config.restitution.law = gran::RestitutionLaw::kConstant;
  config.initial.layout = gran::InitialLayout::kLattice;
  config.restitution.base_law = gran::BaseLaw::kVelocityDependent;
  config.drive.scale = 0.35;
  config.seed = 42;
  const json doc = gran::to_json(config);
  const gran::SimConfig back = gran::sim_config_from_json(doc);
  EXPECT_EQ(gran::to_json(back), doc);
}

TEST(ConfigJson, PartialDocumentKeepsDefaults) {
  const gran::SimConfig config = gran::sim_config_from_json({{"box", {{"width", 40.0}}}});
  EXPECT_DOUBLE_EQ(config.box.width, 40.0);
  EXPECT_DOUBLE_EQ(config.box.height, gran::SimConfig{}.box.height);
}

TEST(ConfigJson, ErrorsNameTheKey) {
  EXPECT_EQ(field_of({{"box", {{"widht", 1.0}}}}), "box.widht");
  EXPECT_EQ(field_of({{"box", {{"width", "wide"}}}}), "box.width");
  EXPECT_EQ(field_of({{"drive", {{"waveform", "square"}}}}), "drive.waveform");
  EXPECT_EQ(field_of({{"species", json::array({{{"count", 2.5}}})}}), "species.0.count");
  EXPECT_EQ(field_of({{"species", json::array({{{"mass", -1.0}}})}}), "species.0.mass");
  EXPECT_EQ(field_of({{"restitution", {{"r", 0.0}}}}), "restitution.r");
  EXPECT_EQ(field_of({{"colour", "red"}}), "colour");
  EXPECT_EQ(field_of({{"model", "meanfield"}}), "model");
  EXPECT_EQ(field_of({{"restitution", {{"base_law", "sticky"}}}}), "restitution.base_law");
  EXPECT_EQ(field_of({{"drive", {{"scale", 0.0}}}}), "drive.scale");
  EXPECT_EQ(field_of({{"drive", {{"scale", "half"}}}}), "drive.scale");
  EXPECT_EQ(field_of({{"restitution", {{"base", 0.5}, {"base_law", "elastic"}}}}),
            "restitution.base");
}

TEST(ConfigJson, ReadsTheBaseLawAndTheDriveScale) {
  const gran::SimConfig c = gran::sim_config_from_json(
      {{"restitution", {{"base_law", "constant"}, {"base", 0.7}}}, {"drive", {{"scale", 0.4}, {"waveform", "triangle"}}}});
  EXPECT_EQ(c.restitution.base_law, gran::BaseLaw::kConstant);
  EXPECT_DOUBLE_EQ(c.restitution.base, 0.7);
  EXPECT_DOUBLE_EQ(c.drive.scale, 0.4);
  // The drive block reports both the printed and the effective amplitude.
  const json d = gran::drive_json(c);
  EXPECT_DOUBLE_EQ(d["amplitude_printed"].get<double>(), c.drive.amplitude);
  EXPECT_DOUBLE_EQ(d["amplitude_effective"].get<double>(), 0.4 * c.drive.amplitude);
  // Triangle wave: the base's speed is 4 A_eff nu.
  EXPECT_DOUBLE_EQ(d["base_speed_max"].get<double>(),
                   4.0 * 0.4 * c.drive.amplitude * c.drive.frequency);
  EXPECT_EQ(d["base_law"], "constant");
  // The default sawtooth rises through its whole stroke 2 A_eff in a period.
  const gran::SimConfig s = gran::sim_config_from_json({{"drive", {{"scale", 0.4}}}});
  EXPECT_DOUBLE_EQ(gran::drive_json(s)["base_speed_max"].get<double>(),
                   2.0 * 0.4 * s.drive.amplitude * s.drive.frequency);
}

TEST(ConfigJson, ErrorMessageSaysWhatIsAllowed) {
  try {
    gran::sim_config_from_json({{"drive", {{"waveform", "square"}}}});
    FAIL() << "no error";
  } catch (const gran::FieldError& e) {
    EXPECT_NE(std::string(e.what()).find("\"triangle\""), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("square"), std::string::npos) << e.what();
  }
}

// The departures from the text that a preset's drive makes, and the readings
// that are not departures (A as half or whole stroke, the base's law).
TEST(ConfigJson, NamesTheDrivesDeparturesFromTheText) {
  using namespace gran;
  const nlohmann::json preset = {{"caption", {{"amplitude_printed", 0.4}}}};
  SimConfig c;
  c.drive.waveform = Waveform::kTriangle;
  c.drive.amplitude = 0.4;
  for (double scale : {1.0, 0.5}) {
    c.drive.scale = scale;
    for (BaseLaw law : {BaseLaw::kElastic, BaseLaw::kVelocityDependent}) {
      c.restitution.base_law = law;
      EXPECT_TRUE(drive_departures(c, preset).empty()) << scale;
    }
  }
  c.drive.waveform = Waveform::kSawtooth;
  c.drive.scale = 0.6;
  c.drive.amplitude = 0.2;
  const std::vector<std::string> d = drive_departures(c, preset);
  ASSERT_EQ(d.size(), 3u);
  EXPECT_NE(d[0].find("asymmetric sawtooth"), std::string::npos) << d[0];
  EXPECT_NE(d[1].find("0.6, a fitted number"), std::string::npos) << d[1];
  EXPECT_NE(d[2].find("A = 0.4 sigma, not the caption's 0.8 sigma"), std::string::npos) << d[2];
  // Without a printed amplitude in the caption there is nothing to depart from.
  EXPECT_EQ(drive_departures(c, nlohmann::json::object()).size(), 2u);
  const nlohmann::json drive = drive_json(c);
  EXPECT_NEAR(drive["R_effective"].get<double>(),
              drive["R_caption"].get<double>() * 4.0 / (0.6 * 0.6), 1e-9 * drive["R_effective"].get<double>());
}

}  // namespace

// An unknown key's message lists the parameters one may write there, not the
// presets' metadata (caption, paper, figure, ...), which are not config.
TEST(ConfigJson, UnknownKeyListsTheParametersNotTheMetadata) {
  try {
    (void)gran::sim_config_from_json({{"bogus", 1}});
    FAIL() << "no error for an unknown key";
  } catch (const gran::FieldError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("allowed here"), std::string::npos) << m;
    EXPECT_NE(m.find("drive"), std::string::npos) << m;
    for (const char* meta : {"caption", "paper", "figure", "description", "reproduces"})
      EXPECT_EQ(m.find(meta), std::string::npos) << meta << " in: " << m;
  }
  // The metadata is still accepted (a preset file is a valid config).
  EXPECT_NO_THROW((void)gran::sim_config_from_json({{"caption", {{"R", 1.0}}}, {"paper", "x"}}));
}
