// gransim analyze (server/cli/cli_analyze.cpp) reads its analyses and their
// parameters from the table the server's routes use (server/io/analysis_table.h):
// every series analysis is offered, every parameter is a flag that reaches
// the analysis, and a bad value of any of them is refused naming the flag.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/analysis/residence.h"
#include "server/cli/cli.h"
#include "server/io/analysis_json.h"
#include "server/io/analysis_table.h"
#include "server/io/timeseries_io.h"
#include "tests/support/usage_error.h"

namespace gran {
int analyze_main(const std::vector<std::string>& args);
}  // namespace gran

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using gran::test::usage_error;

/// A CSV series (t,left_1,left_2,right_1,right_2) of 400 samples whose heavy
/// grains (10) switch sides every 50 samples, the light ones (20) spread.
struct SeriesFile {
  fs::path path = fs::temp_directory_path() /
                  ("gran_cli_analyze_test_" + std::to_string(::getpid()) + ".csv");
  SeriesFile() {
    std::ofstream f(path);
    f << "t,left_1,left_2,right_1,right_2\n";
    for (int k = 0; k < 400; ++k) {
      const int heavy_left = (k / 50) % 2 == 0 ? 9 : 1;
      const int light_left = 10 + (k % 3) - 1;
      f << 0.02 * k << "," << light_left << "," << heavy_left << "," << 20 - light_left << ","
        << 10 - heavy_left << "\n";
    }
  }
  ~SeriesFile() { fs::remove(path); }
};

json run_analyze(const std::vector<std::string>& args, const fs::path& out) {
  std::vector<std::string> a = args;
  a.insert(a.end(), {"--out", out.string()});
  EXPECT_EQ(gran::analyze_main(a), 0);
  std::ifstream in(out);
  std::stringstream text;
  text << in.rdbuf();
  fs::remove(out);
  return json::parse(text.str());
}

TEST(CliAnalyze, EverySeriesAnalysisOfTheTableRuns) {
  const SeriesFile file;
  for (const gran::AnalysisEntry& a : gran::analysis_table()) {
    if (!a.on_series()) continue;
    SCOPED_TRACE(a.name);
    const json j = run_analyze({a.name, "--input", file.path.string()}, file.path.string() + ".json");
    EXPECT_EQ(j["analysis"], a.name);
  }
}

TEST(CliAnalyze, TheFlagsReachTheAnalysis) {
  // The same parameters as GET .../analysis/residence?threshold=0.6&...:
  // the answer is the one residence_json gives with them.
  const SeriesFile file;
  const json got = run_analyze({"residence", "--input", file.path.string(), "--threshold", "0.6",
                                "--confidence", "0.9", "--censoring", "drop", "--bins", "7"},
                               file.path.string() + ".json");
  gran::SeriesPick pick;
  pick.species = 1;
  pick.threshold = 0.6;
  pick.cycles = false;  // gransim analyze's clock is t
  const json expected = gran::residence_json(gran::read_occupation_series_file(file.path.string()),
                                             pick, 0.9, gran::Censoring::kDropCensored, 7);
  EXPECT_EQ(got, json::parse(expected.dump()));
}

TEST(CliAnalyze, ABadValueOfAnyParameterIsRefusedNamingItsFlag) {
  const SeriesFile file;
  for (const gran::AnalysisEntry& a : gran::analysis_table()) {
    if (!a.on_series()) continue;
    for (const gran::AnalysisParam& p : a.params) {
      std::string flag = std::string("--") + p.name;
      for (char& c : flag)
        if (c == '_') c = '-';
      SCOPED_TRACE(std::string(a.name) + " " + flag);
      // No parameter takes "nonsense": not a number, not one of the choices.
      const std::string m = usage_error([&] {
        gran::analyze_main({a.name, "--input", file.path.string(), flag, "nonsense"});
      });
      EXPECT_EQ(m.rfind(flag + " = 'nonsense'", 0), 0u) << m;
    }
  }
}

TEST(CliAnalyze, AnUnknownAnalysisListsTheTable) {
  const std::string m = usage_error([] { gran::analyze_main({"fourier", "--input", "x"}); });
  for (const gran::AnalysisEntry& a : gran::analysis_table()) {
    if (a.on_series()) {
      EXPECT_NE(m.find(a.name), std::string::npos) << m;
    }
  }
  EXPECT_NE(m.find("velocity-fit"), std::string::npos) << m;
}

}  // namespace
