// gransim's shared flags for the model document (server/cli/cli_model.cpp):
// --preset / --config / --set parsing, the loading and model checks with
// their messages, and run, meanfield and phase going through them.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server/cli/cli.h"
#include "server/io/json_reader.h"
#include "tests/support/usage_error.h"

namespace gran {
int run_main(const std::vector<std::string>& args);
int meanfield_main(const std::vector<std::string>& args);
int phase_main(const std::vector<std::string>& args);
}  // namespace gran

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Args = std::vector<std::string>;

const char* kUsage = "usage: test\n";

using gran::test::usage_error;

template <class F>
std::string field_error(F&& f, std::string* field = nullptr) {
  try {
    f();
  } catch (const gran::FieldError& e) {
    if (field) *field = e.field();
    return e.what();
  }
  return "";
}

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("gran_cli_model_test_" + std::to_string(::getpid()) + "_" + name);
}

std::vector<json> read_lines(const fs::path& file) {
  std::ifstream in(file);
  std::vector<json> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(json::parse(line));
  return lines;
}

TEST(CliModel, ParseTakesModelFlagsInOrderAndHandsTheRestToTheCommand) {
  gran::ModelArgs model;
  std::vector<std::string> seen;
  const auto flag = [&](const std::string& a, const gran::ArgValue& value) {
    if (a != "--out") return false;
    seen.push_back(value());
    return true;
  };
  ASSERT_TRUE(gran::parse_command_args(
      {"--set", "a.b=1", "--preset", "p", "--out", "f", "--set", "c=2"}, kUsage, model, flag));
  EXPECT_EQ(model.preset, "p");
  EXPECT_FALSE(model.config.has_value());
  EXPECT_EQ(model.sets, (Args{"a.b=1", "c=2"}));  // applied in the order given
  EXPECT_EQ(seen, Args{"f"});
  EXPECT_EQ(model.sources(), 1);
}

TEST(CliModel, ParseErrorsCarryTheFlagAndTheUsage) {
  const auto none = [](const std::string&, const gran::ArgValue&) { return false; };
  const auto out = [](const std::string& a, const gran::ArgValue& value) {
    if (a == "--out") value();
    return a == "--out";
  };
  gran::ModelArgs model;
  EXPECT_EQ(usage_error([&] { gran::parse_command_args({"--bogus"}, kUsage, model, none); }),
            std::string("unknown argument '--bogus'\n") + kUsage);
  EXPECT_EQ(usage_error([&] { gran::parse_command_args({"--set"}, kUsage, model, none); }),
            std::string("--set needs a value\n") + kUsage);
  EXPECT_EQ(usage_error([&] { gran::parse_command_args({"--out"}, kUsage, model, out); }),
            std::string("--out needs a value\n") + kUsage);
  // --help wins over what follows it: the command prints its usage, exits 0.
  testing::internal::CaptureStdout();
  EXPECT_FALSE(gran::parse_command_args({"--help", "--bogus"}, kUsage, model, none));
  EXPECT_EQ(testing::internal::GetCapturedStdout(), kUsage);
}

TEST(CliModel, LoadsAPresetAndAppliesTheSets) {
  gran::ModelArgs model;
  model.preset = "mft_solut-A";
  model.sets = {"R_MF=12", "species.1.mass=4", "R_MF=24"};
  const json doc = gran::load_model_document(model, "meanfield");
  EXPECT_EQ(doc["R_MF"], 24);  // the later assignment wins
  EXPECT_EQ(doc["species"][1]["mass"], 4);
  EXPECT_EQ(doc["figure"], "mft_solut");

  model.sets = {"species.7.mass=4"};  // no such list item
  std::string field;
  EXPECT_NE(field_error([&] { gran::load_model_document(model, "meanfield"); }, &field), "");
  EXPECT_EQ(field, "species.7");
}

TEST(CliModel, LoadsAConfigFileWithoutAModelKeyAsEdmd) {
  const fs::path file = temp_file("config.json");
  std::ofstream(file) << R"({"gravity": 500.0})";
  gran::ModelArgs model;
  model.config = file.string();
  model.sets = {"seed=3"};
  const json doc = gran::load_model_document(model, "edmd");
  EXPECT_EQ(doc, json({{"gravity", 500.0}, {"seed", 3}}));
  // The mean-field commands need the model named.
  EXPECT_EQ(
      field_error([&] { gran::load_model_document(model, "meanfield"); }),
      "model: " + file.string() + ": not a mean-field document (model must be \"meanfield\")");
  fs::remove(file);
}

TEST(CliModel, LoadErrorsNameTheSourceAndTheModel) {
  gran::ModelArgs model;
  EXPECT_EQ(usage_error([&] { gran::load_model_document(model, "meanfield"); }),
            "give exactly one of --preset NAME or --config FILE.json");
  model.preset = "panels4-A";
  model.config = "x.json";
  EXPECT_EQ(usage_error([&] { gran::load_model_document(model, "meanfield"); }),
            "give exactly one of --preset NAME or --config FILE.json");
  model.config.reset();
  std::string field;
  EXPECT_EQ(field_error([&] { gran::load_model_document(model, "meanfield"); }, &field),
            "model: preset panels4-A: not a mean-field document (model must be \"meanfield\")");
  EXPECT_EQ(field, "model");
  model.preset = "mft_solut-A";
  EXPECT_EQ(field_error([&] { gran::load_model_document(model, "edmd"); }),
            "model: got \"meanfield\": gransim run needs an \"edmd\" config (use gransim "
            "meanfield for mean-field presets)");
}

TEST(CliModel, RunTakesItsDocumentThroughTheSharedFlags) {
  EXPECT_EQ(usage_error([] {
              gran::run_main({"--events", "10"});
            }).rfind("give exactly one of --preset, --config, --load-state\n", 0),
            0u);
  EXPECT_EQ(usage_error([] {
              gran::run_main({"--preset", "snapshot", "--load-state", "s", "--events", "1"});
            }).rfind("give exactly one of --preset, --config, --load-state\n", 0),
            0u);
  const fs::path out = temp_file("run.ndjson");
  ASSERT_EQ(gran::run_main({"--preset", "snapshot", "--set", "drive.frequency=40", "--seed", "7",
                            "--events", "3000", "--out", out.string()}),
            0);
  const std::vector<json> lines = read_lines(out);
  ASSERT_FALSE(lines.empty());
  const json& summary = lines.back()["summary"];
  EXPECT_EQ(summary["events"], 3000);  // the budget stops the run exactly
  EXPECT_EQ(summary["events_total"], 3000);
  fs::remove(out);
}

// --averages: the summary's time averages exact (the default) or from 16
// looks per cycle. The dynamics is the same (the same events and samples);
// a look is the unit of both, so 20 cycles are 320 looks, counted in looks
// mode and the equivalent time in exact mode (round-off apart).
// gransim run --trajectory: frames every E cycles from the start in
// extended XYZ, the run's samples the same bits as without it (the stops at
// the frames split the run, which changes nothing), and each frame's disks
// left of the barrier are the counts of the sample at its cycle.
TEST(CliModel, RunWritesATrajectoryWithoutChangingTheRun) {
  const fs::path plain = temp_file("plain.ndjson"), with = temp_file("with.ndjson"),
                 xyz = temp_file("run.extxyz");
  ASSERT_EQ(gran::run_main({"--preset", "panels4-C", "--cycles", "30", "--out", plain.string()}), 0);
  ASSERT_EQ(gran::run_main({"--preset", "panels4-C", "--cycles", "30", "--out", with.string(),
                            "--trajectory", xyz.string(), "--every", "1.5"}),
            0);
  const std::vector<json> a = read_lines(plain), b = read_lines(with);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k + 1 < a.size(); ++k) EXPECT_EQ(a[k], b[k]) << "sample " << k;
  EXPECT_EQ(a.back()["summary"]["events_total"], b.back()["summary"]["events_total"]);
  // The one column schema: names, integers.
  EXPECT_TRUE(a[0]["cycle"].is_number_integer()) << a[0].dump();
  EXPECT_TRUE(a[0].contains("left_heavy") && a[0].contains("right_light_kinetic")) << a[0].dump();
  std::ifstream in(xyz);
  std::string line;
  int frames = 0;
  while (std::getline(in, line)) {
    const int n = std::stoi(line);
    ASSERT_EQ(n, 90);
    std::getline(in, line);
    ASSERT_NE(line.find("Lattice=\"40 0 0 0 41.2 0 0 0 1\""), std::string::npos) << line;
    const std::size_t at = line.find(" cycle=");
    const double cycle = std::stod(line.substr(at + 7));
    EXPECT_NEAR(cycle, 1.5 * frames, 1e-9);
    int left_light = 0, left_heavy = 0;
    for (int i = 0; i < n; ++i) {
      std::getline(in, line);
      std::istringstream disk(line);
      std::string grain;
      int type = 0;
      double x = 0;
      disk >> grain >> type >> x;
      (grain == "light" ? left_light : left_heavy) += x < 20.0 ? 1 : 0;
    }
    // Whole cycles are samples (sample k is cycle k + 1).
    const int whole = static_cast<int>(std::lround(cycle));
    if (whole >= 1 && std::fabs(cycle - whole) < 1e-9) {
      const json& sample = a[static_cast<std::size_t>(whole - 1)];
      EXPECT_EQ(sample["cycle"], whole);
      EXPECT_EQ(sample["left_light"], left_light) << "cycle " << whole;
      EXPECT_EQ(sample["left_heavy"], left_heavy) << "cycle " << whole;
    }
    ++frames;
  }
  EXPECT_EQ(frames, 21);  // cycles 0, 1.5, .., 30
  EXPECT_NE(usage_error([] {
              gran::run_main({"--preset", "snapshot", "--cycles", "1", "--trajectory", "x"});
            }).find("together"),
            std::string::npos);
  fs::remove(plain);
  fs::remove(with);
  fs::remove(xyz);
}

TEST(CliModel, RunTakesTheAveragesMode) {
  const fs::path exact = temp_file("exact.ndjson"), looks = temp_file("looks.ndjson");
  ASSERT_EQ(gran::run_main({"--preset", "snapshot", "--cycles", "20", "--out", exact.string()}), 0);
  ASSERT_EQ(gran::run_main({"--preset", "snapshot", "--cycles", "20", "--averages", "looks",
                            "--out", looks.string()}),
            0);
  const std::vector<json> a = read_lines(exact), b = read_lines(looks);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k + 1 < a.size(); ++k) EXPECT_EQ(a[k], b[k]) << "sample " << k;
  const json& sa = a.back()["summary"];
  const json& sb = b.back()["summary"];
  EXPECT_EQ(sa["events"], sb["events"]);
  EXPECT_EQ(sb["observables"]["samples"].get<double>(), 320.0);
  EXPECT_NEAR(sa["observables"]["samples"].get<double>(), 320.0, 1e-9);  // time x 16 nu
  EXPECT_NE(sa["observables"]["profiles"], sb["observables"]["profiles"]);  // two estimators
  EXPECT_EQ(usage_error([] {
              gran::run_main({"--preset", "snapshot", "--cycles", "1", "--averages", "fast"});
            }),
            "--averages = fast: allowed exact, looks");
  EXPECT_NE(usage_error([] {
              gran::run_main({"--load-state", "s", "--cycles", "1", "--averages", "looks"});
            }).find("--averages are not allowed"),
            std::string::npos);
  fs::remove(exact);
  fs::remove(looks);
}

TEST(CliModel, MeanfieldAndPhaseTakeTheirDocumentThroughTheSharedFlags) {
  const fs::path out = temp_file("mf.ndjson");
  ASSERT_EQ(gran::meanfield_main({"--preset", "mft_solut-A", "--set", "R_MF=12", "--t-end", "4",
                                  "--dt", "1", "--out", out.string()}),
            0);
  const std::vector<json> lines = read_lines(out);
  ASSERT_GE(lines.size(), 2u);
  // The --set reached the model: the summary reports the overridden R_MF.
  EXPECT_DOUBLE_EQ(lines.back()["summary"]["R_MF"].get<double>(), 12.0);
  fs::remove(out);

  EXPECT_EQ(field_error([] {
              gran::phase_main({"--preset", "panels4-A"});
            }),
            "model: preset panels4-A: not a mean-field document (model must be \"meanfield\")");
  EXPECT_EQ(usage_error([] {
              gran::phase_main({"--preset", "phase1", "--grid", "3"});
            }),
            "--grid = 3: allowed NX,NY");
  EXPECT_EQ(
      usage_error([] { gran::phase_main({"--config"}); }).rfind("--config needs a value\n", 0), 0u);
}

}  // namespace
