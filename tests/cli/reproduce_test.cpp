// gransim reproduce on tiny runs: the files of a figure are written, the
// report has its row, options reach the runs, bad names are refused.
#include "server/cli/reproduce/reproduce.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// Every directory a test asked for, removed when the test program ends; the
// pid keeps two suites on one machine apart.
struct RemovedAtExit {
  std::vector<fs::path> dirs;
  ~RemovedAtExit() {
    for (const fs::path& d : dirs) fs::remove_all(d);
  }
};

fs::path fresh_dir(const std::string& name) {
  static RemovedAtExit at_exit;
  const fs::path d =
      fs::temp_directory_path() / ("gran_reproduce_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  at_exit.dirs.push_back(d);
  return d;
}

TEST(Reproduce, OnePanelWritesSeriesJsonPngAndReportRow) {
  gran::ReproduceOptions o;
  o.figures = {"panels4-C", "mft_solut-A"};
  o.cycles = 40.0;
  o.jobs = 2;
  o.out = fresh_dir("panel");
  o.progress = false;
  const gran::ReproduceSummary s = gran::run_reproduction(o);
  EXPECT_EQ(s.runs, 2);
  EXPECT_EQ(s.failed, 0);
  // 40 cycles sampled once a cycle: header + 40 rows (the engine samples at
  // the end of each period).
  const std::string csv = slurp(o.out / "panels4-C_series.csv");
  ASSERT_FALSE(csv.empty());
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "t,cycle,left_1,left_2,right_1,right_2");
  const long lines = std::count(csv.begin(), csv.end(), '\n');
  EXPECT_GE(lines, 40);
  EXPECT_LE(lines, 42);
  ASSERT_TRUE(fs::exists(o.out / "panels4-C.png"));
  EXPECT_GT(fs::file_size(o.out / "panels4-C.png"), 1000u);
  const nlohmann::json j = nlohmann::json::parse(slurp(o.out / "panels4-C.json"));
  EXPECT_NEAR(j["R"].get<double>(), 23.4, 0.05);  // the caption's value, printed to 3 digits
  EXPECT_EQ(j["seed"].get<int>(), 1);
  EXPECT_NEAR(j["cycles"].get<double>(), 40.0, 1e-9);
  EXPECT_TRUE(j["error"].is_null());
  ASSERT_TRUE(fs::exists(o.out / "mft_solut-A_series.csv"));
  const std::string report = slurp(o.out / "report.md");
  EXPECT_NE(report.find("| panels4-C | 23.4 |"), std::string::npos) << report;
  EXPECT_NE(report.find("40 cycles, seed 1"), std::string::npos) << report;
  EXPECT_NE(report.find("| mft_solut-A | R_MF 6 |"), std::string::npos) << report;
  fs::remove_all(o.out);
}

// --drive-scale and --base-law set the drive of every run; R stays the
// caption's (it is computed from the printed amplitude).
TEST(Reproduce, DriveOptionsSetTheScaleAndTheBaseLawButNotR) {
  gran::ReproduceOptions o;
  o.figures = {"panels4-D"};
  o.cycles = 10.0;
  o.jobs = 1;
  o.drive_scale = 0.5;
  o.base_law = "velocity_dependent";
  o.seed = 7;
  o.out = fresh_dir("scale");
  o.progress = false;
  gran::run_reproduction(o);
  const nlohmann::json j = nlohmann::json::parse(slurp(o.out / "panels4-D.json"));
  EXPECT_EQ(j["drive"]["amplitude_printed"].get<double>(), 0.2);
  EXPECT_NEAR(j["drive"]["amplitude_effective"].get<double>(), 0.1, 1e-15);
  EXPECT_EQ(j["drive"]["base_law"], "velocity_dependent");
  EXPECT_NEAR(j["R"].get<double>(), 39.0, 0.05);
  EXPECT_EQ(j["seed"].get<int>(), 7);
  EXPECT_NE(slurp(o.out / "report.md").find("set by the command line"), std::string::npos);
  fs::remove_all(o.out);
}

// --printed runs the printed reading: triangle, scale 1, elastic base, and
// distribu at its caption's amplitude (the preset carries our conjecture's).
TEST(Reproduce, PrintedRestoresThePrintedDriveAndDistribusCaptionAmplitude) {
  gran::ReproduceOptions o;
  o.figures = {"distribu"};
  o.cycles = 20.0;
  o.jobs = 1;
  o.printed = true;
  o.out = fresh_dir("printed");
  o.progress = false;
  gran::run_reproduction(o);
  const nlohmann::json j = nlohmann::json::parse(slurp(o.out / "distribu.json"));
  EXPECT_EQ(j["drive"]["waveform"], "triangle");
  EXPECT_EQ(j["drive"]["amplitude_printed"].get<double>(), 0.4);     // 0.8 sigma
  EXPECT_EQ(j["drive"]["amplitude_effective"].get<double>(), 0.4);   // scale 1
  EXPECT_EQ(j["drive"]["base_law"], "elastic");
  EXPECT_NE(slurp(o.out / "report.md").find("--printed"), std::string::npos);
  fs::remove_all(o.out);
}

// Every panel of a figure is drawn as a PNG plot with its gnuplot script
// beside it (when gnuplot is there: scripts/common.sh installs it).
TEST(Reproduce, DrawsEachFigureWithItsScript) {
  gran::ReproduceOptions o;
  o.figures = {"panels4"};
  o.cycles = 30.0;
  o.jobs = 2;
  o.out = fresh_dir("figures");
  o.progress = false;
  const gran::ReproduceSummary s = gran::run_reproduction(o);
  ASSERT_TRUE(fs::exists(o.out / "fig_panels4.gp"));
  const std::string gp = slurp(o.out / "fig_panels4.gp");
  EXPECT_NE(gp.find("set multiplot layout 2,2"), std::string::npos);
  EXPECT_NE(gp.find("N_2 (heavy)"), std::string::npos);
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) {
    EXPECT_TRUE(s.figure_warnings.empty()) << s.figure_warnings.front();
    ASSERT_TRUE(fs::exists(o.out / "fig_panels4.png"));
    EXPECT_GT(fs::file_size(o.out / "fig_panels4.png"), 10000u);
    EXPECT_NE(slurp(o.out / "report.md").find("![panels4](fig_panels4.png)"), std::string::npos);
  } else {
    GTEST_SKIP() << "gnuplot not installed: only the script is checked";
  }
  fs::remove_all(o.out);
}

TEST(Reproduce, UnknownFigureIsRefusedByName) {
  gran::ReproduceOptions o;
  o.figures = {"panels5"};
  o.out = fresh_dir("bad");
  try {
    gran::run_reproduction(o);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'panels5'"), std::string::npos) << e.what();
  }
}

}  // namespace

// ed-phase1 --merge: an earlier run's points are redrawn, not re-run, with
// their majority labels recomputed from the seeds' labels; a file that is not
// an ed_phase1.json is refused by name.
TEST(Reproduce, EdPhaseRedrawsAnEarlierRunsPoints) {
  const fs::path dir = fresh_dir("edphase");
  fs::create_directories(dir);
  const fs::path earlier = dir / "earlier.json";
  std::ofstream(earlier) << R"([
    {"m2_m1": 8, "Lx_sigma": 80, "R": 23.4, "label": "x",
     "seeds": ["switching", "switching", "locked"], "error": null},
    {"m2_m1": 2, "Lx_sigma": 240, "R": 2.6, "label": "x",
     "seeds": ["symmetric", "locked", "partial"], "error": null}])";
  gran::ReproduceOptions o;
  o.figures = {"ed-phase1"};
  o.jobs = 1;
  o.study_merge = earlier;
  o.out = dir / "out";
  o.progress = false;
  gran::run_reproduction(o);
  const nlohmann::json j = nlohmann::json::parse(slurp(o.out / "ed_phase1.json"));
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[0]["label"], "switching");  // 2 of 3 seeds
  EXPECT_EQ(j[1]["label"], "mixed");      // no majority
  EXPECT_NE(slurp(o.out / "report.md").find("redrawn"), std::string::npos);
  std::ofstream(earlier) << R"({"not": "a list of points"})";
  o.out = dir / "bad";
  EXPECT_THROW(gran::run_reproduction(o), std::invalid_argument);
  fs::remove_all(dir);
}
