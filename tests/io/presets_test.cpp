#include "server/io/presets.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/analysis/control_parameter.h"
#include "server/io/config_json.h"
#include "server/io/json_reader.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

gran::PresetStore store() { return gran::PresetStore(fs::path(GRAN_SOURCE_DIR) / "assets/presets"); }

TEST(Presets, OnePerFigurePanelOfThePaper) {
  const std::vector<std::string> expected = {
      "distribu",        "mft_solut-A",     "mft_solut-B",     "mft_solut-C",
      "mft_solut-D",     "panels4-A",       "panels4-B",       "panels4-C",
      "panels4-D",       "panels4-freq-A",  "panels4-freq-B",  "panels4-freq-C",
      "panels4-freq-D",  "panels4dp-A",     "panels4dp-B",     "panels4dp-C",
      "panels4dp-D",     "phase1",          "phase2",          "snapshot"};
  // The paper's presets name their figure; a user's own preset (no
  // "figure") may sit beside them.
  std::vector<std::string> paper;
  for (const std::string& name : store().names())
    if (store().load(name).contains("figure")) paper.push_back(name);
  EXPECT_EQ(paper, expected);
}

TEST(Presets, EveryPresetLoadsAndMatchesItsCaption) {
  int checked = 0;
  for (const std::string& name : store().names()) {
    SCOPED_TRACE(name);
    const json doc = store().load(name);
    ASSERT_TRUE(doc.contains("model"));
    if (doc["model"] == "edmd") {
      const gran::SimConfig config = gran::sim_config_from_json(doc);
      const double R = gran::control_parameter_R(config);
      if (doc.contains("caption") && doc["caption"].contains("R")) {
        // Captions print R with one decimal: ours must round to it.
        EXPECT_DOUBLE_EQ(std::round(R * 10) / 10, doc["caption"]["R"].get<double>());
        ++checked;
      }
    } else if (doc.contains("caption")) {
      EXPECT_DOUBLE_EQ(doc["R_MF"].get<double>(), doc["caption"]["R_MF"].get<double>());
      ++checked;
    }
  }
  EXPECT_EQ(checked, 12);  // 4 panels4 + 4 panels4dp + 4 mft_solut captions
}

// Every preset says what the paper reports and whether the default shows it,
// one line per claim, so the page never claims what the run will not show.
// The lines are the committed report's, docs/figures/claims.json, which
// `gransim reproduce --all --seeds 101:104 --write-claims` wrote together
// with them: a claim typed by hand, a report regenerated without its
// presets, or a preset's drive changed without measuring again fails here.
TEST(Presets, EveryPresetsClaimsAreTheCommittedReports) {
  const json report = gran::read_json_file(fs::path(GRAN_SOURCE_DIR) / "docs/figures/claims.json");
  for (const std::string& name : store().names()) {
    SCOPED_TRACE(name);
    const json doc = store().load(name);
    if (!doc.contains("figure")) {  // not the paper's: it claims nothing
      EXPECT_FALSE(doc.contains("reproduces")) << "claims come from --write-claims, for a figure";
      continue;
    }
    ASSERT_TRUE(doc.contains("reproduces"));
    ASSERT_TRUE(doc["reproduces"].is_array());
    EXPECT_FALSE(doc["reproduces"].empty());
    ASSERT_TRUE(report.contains(name)) << "no claims of " << name << " in docs/figures/claims.json";
    EXPECT_EQ(doc["reproduces"], report[name]);
    for (const json& c : doc["reproduces"]) {
      EXPECT_FALSE(c.at("claim").get<std::string>().empty());
      EXPECT_FALSE(c.at("measured").get<std::string>().empty());
      const std::string ours = c.at("ours").get<std::string>();
      EXPECT_TRUE(ours == "yes" || ours == "no" || ours == "not judged" ||
                  ours == "calibration target")
          << ours;
      const json& by = c.at("measured_by");
      EXPECT_EQ(by.at("command").get<std::string>().rfind("gransim reproduce", 0), 0u);
      EXPECT_FALSE(by.at("commit").get<std::string>().empty());
      // Measured at the drive the preset has now.
      if (doc["model"] == "edmd") {
        EXPECT_EQ(by.at("drive"), gran::drive_json(gran::sim_config_from_json(doc)));
      }
    }
  }
  for (const auto& [name, claims] : report.items()) {
    EXPECT_TRUE(store().contains(name)) << name << " is in the report but not a preset";
  }
}

TEST(Presets, SimulationPresetsUseTheCaptionParameters) {
  const gran::SimConfig c = gran::sim_config_from_json(store().load("panels4-freq-C"));
  const double sigma = 0.5;
  EXPECT_DOUBLE_EQ(c.box.width, 68 * sigma);
  EXPECT_DOUBLE_EQ(c.box.height, 82.4 * sigma);
  EXPECT_DOUBLE_EQ(c.barrier.height, 12 * sigma);
  EXPECT_DOUBLE_EQ(c.drive.amplitude, 0.4 * sigma);
  EXPECT_DOUBLE_EQ(c.drive.frequency, 50.0);
  EXPECT_NEAR(c.species[1].mass / c.species[0].mass, 8.0, 1e-3);  // 5.236e-1 / 6.545e-2
  const gran::SimConfig d = gran::sim_config_from_json(store().load("distribu"));
  // distribu's caption prints A = 0.8 sigma; the preset carries our
  // conjecture, 0.4 sigma, and says so beside the caption.
  EXPECT_DOUBLE_EQ(d.drive.amplitude, 0.4 * sigma);
  EXPECT_DOUBLE_EQ(store().load("distribu")["caption"]["amplitude_printed"].get<double>(), 0.8 * sigma);
  EXPECT_TRUE(store().load("distribu")["caption"].contains("conjecture"));
  const gran::SimConfig dp = gran::sim_config_from_json(store().load("panels4dp-A"));
  EXPECT_DOUBLE_EQ(dp.species[1].mass, 2 * dp.species[0].mass);
}

class BrokenPresets : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("gran_presets_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / (name + ".json")) << text;
  }
  std::string error_of(const std::string& name) {
    try {
      gran::PresetStore(dir_).load(name);
    } catch (const gran::FieldError& e) {
      return e.what();
    }
    return "<no error>";
  }
  fs::path dir_;
};

TEST_F(BrokenPresets, UnparsableFileNamesTheFile) {
  write("bad", "{\"model\": \"edmd\",");
  const std::string error = error_of("bad");
  EXPECT_NE(error.find("bad.json"), std::string::npos) << error;
}

TEST_F(BrokenPresets, UnknownKeyNamesTheFileAndTheKey) {
  write("typo", R"({"model": "edmd", "drive": {"frequncy": 47}})");
  const std::string error = error_of("typo");
  EXPECT_NE(error.find("typo.json"), std::string::npos) << error;
  EXPECT_NE(error.find("drive.frequncy"), std::string::npos) << error;
}

TEST_F(BrokenPresets, NamesOutsideTheFolderAreRefused) {
  write("ok", R"({"model": "edmd"})");
  EXPECT_NE(error_of("../ok").find("unknown preset"), std::string::npos);
  EXPECT_EQ(error_of("ok"), "<no error>");
}

}  // namespace
