// Reading occupation series (gransim run / meanfield NDJSON, CSV) and
// velocity inputs; malformed input names the line and the problem.
#include "server/io/timeseries_io.h"

#include "server/io/observables_json.h"

#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace gran {
namespace {

OccupationSeries read(const std::string& text) {
  std::istringstream in(text);
  return read_occupation_series(in, "f");
}

// The message of the SeriesReadError thrown by reading `text`, checking its line.
std::string error_of(const std::string& text, int line) {
  try {
    read(text);
  } catch (const SeriesReadError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return "";
}

TEST(TimeseriesIo, ReadsGransimRunNdjsonAndSkipsTheSummary) {
  const OccupationSeries s = read(
      R"({"t": 0.0, "cycle": 0, "events": 0, "compartments": [{"counts": [30, 15], "kinetic": [1, 2]}, {"counts": [30, 15], "kinetic": [1, 2]}], "energy": {"kinetic": 1, "potential": 2}}
{"t": 0.5, "cycle": 23.5, "compartments": [{"counts": [40, 25]}, {"counts": [20, 5]}]}

{"summary": {"events": 10}}
)");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s.compartments, 2);
  EXPECT_EQ(s.species, 2);
  EXPECT_DOUBLE_EQ(s.t[1], 0.5);
  EXPECT_DOUBLE_EQ(s.cycle[1], 23.5);
  EXPECT_DOUBLE_EQ(s.count(1, 0, 1), 25.0);
  EXPECT_DOUBLE_EQ(s.count(1, 1, 0), 20.0);
}

TEST(TimeseriesIo, ReadsMeanFieldNdjson) {
  const OccupationSeries s = read(
      "{\"t\": 0, \"n\": [[35.35, 10.1], [34.65, 9.9]], \"T\": [[1, 2], [1, 2]]}\n"
      "{\"t\": 1, \"n\": [[36, 11], [34, 9]], \"T\": [[1, 2], [1, 2]]}\n"
      "{\"summary\": {\"regime\": \"oscillating\"}}\n");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_TRUE(s.cycle.empty());
  EXPECT_DOUBLE_EQ(s.count(0, 0, 0), 35.35);
  EXPECT_DOUBLE_EQ(s.count(1, 1, 1), 9.0);
}

// gransim analyze refused granserve's own CSV (it wanted
// t,left_1,left_2,right_1,right_2): the download is read as it is, by its
// column names, with its page note skipped; so are its NDJSON form and the
// older names.
TEST(TimeseriesIo, ReadsGranservesDownloadsAsTheyAre) {
  const std::string csv =
      "seq,t,cycle,events,amplitude,frequency,r,left_light,left_heavy,right_light,right_heavy,"
      "left_light_kinetic,left_heavy_kinetic,right_light_kinetic,right_heavy_kinetic,"
      "kinetic_total,potential_total\n"
      "0,0.02,1,249,0.2,47,0.85,31,15,29,15,1,2,3,4,10,20\n"
      "1,0.04,2,300,0.2,47,0.85,30,16,30,14,1,2,3,4,10,20\n"
      "# page: samples 0 to 2 (exclusive) of 9; the next page is since=2\n";
  const OccupationSeries s = read(csv);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s.compartments, 2);
  EXPECT_EQ(s.species, 2);
  EXPECT_DOUBLE_EQ(s.cycle[1], 2.0);
  EXPECT_DOUBLE_EQ(s.count(1, 0, 1), 16.0);  // left, heavy
  EXPECT_DOUBLE_EQ(s.count(1, 1, 1), 14.0);  // right, heavy
  // The same as NDJSON, keys in the columns' order (species light, heavy).
  const OccupationSeries n = read(
      "{\"seq\":0,\"t\":0.02,\"cycle\":1,\"left_light\":31,\"left_heavy\":15,"
      "\"right_light\":29,\"right_heavy\":15,\"left_light_kinetic\":1}\n"
      "{\"seq\":1,\"t\":0.04,\"cycle\":2,\"left_light\":30,\"left_heavy\":16,"
      "\"right_light\":30,\"right_heavy\":14,\"left_light_kinetic\":1}\n"
      "{\"page\":{\"since\":0,\"next\":2,\"total\":9}}\n");
  ASSERT_EQ(n.size(), 2u);
  EXPECT_DOUBLE_EQ(n.count(1, 0, 1), 16.0);
  EXPECT_DOUBLE_EQ(n.count(1, 1, 0), 30.0);
  // Three compartments, c0_ .. c2_; a mean field's T columns are no counts.
  const OccupationSeries k = read(
      "seq,t,R_MF,r,c0_a,c1_a,c2_a,c0_a_T,c1_a_T,c2_a_T\n0,0,24,0.9,1.5,2,3,9,9,9\n");
  EXPECT_EQ(k.compartments, 3);
  EXPECT_EQ(k.species, 1);
  EXPECT_DOUBLE_EQ(k.count(0, 0, 0), 1.5);
  // granserve's older names.
  const OccupationSeries old =
      read("seq,t,cycle,N0_light,N0_heavy,N1_light,N1_heavy,K0_light\n0,0,1,31,15,29,15,1\n");
  EXPECT_EQ(old.compartments, 2);
  EXPECT_DOUBLE_EQ(old.count(0, 1, 0), 29.0);
  // A compartment without a species of the first is named.
  EXPECT_NE(error_of("t,left_a,left_b,right_a\n0,1,2,3\n", 1).find("compartment 1"),
            std::string::npos);
  EXPECT_NE(error_of("t,left_a,c1_a\n0,1,2\n", 1).find("mixes"), std::string::npos);
  EXPECT_NE(error_of("t,x,y\n0,1,2\n", 1).find("side_species"), std::string::npos);
}

TEST(TimeseriesIo, ReadsCsvWithHeader) {
  const OccupationSeries s =
      read("t,left_1,left_2,right_1,right_2\r\n0,30,15,30,15\r\n1, 31 ,16,29,14\n");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_DOUBLE_EQ(s.count(1, 0, 0), 31.0);
  EXPECT_DOUBLE_EQ(s.count(1, 1, 1), 14.0);
}

TEST(TimeseriesIo, MalformedLinesAreErrorsNamingTheLine) {
  const std::string ok = R"({"t": 0, "compartments": [{"counts": [1, 2]}, {"counts": [3, 4]}]})";
  EXPECT_NE(error_of(ok + "\n{\"t\": 1, \"compartments\": [\n", 2).find("invalid JSON"),
            std::string::npos);
  EXPECT_NE(error_of(ok + "\n{\"compartments\": []}\n", 2).find("missing \"t\""),
            std::string::npos);
  EXPECT_NE(error_of(ok + "\n" + ok + "\n", 2).find("does not increase"), std::string::npos);
  EXPECT_NE(error_of(ok + "\n{\"t\": 1, \"compartments\": [{\"counts\": [1, 2]}]}\n", 2)
                .find("1 compartments x 2 species"),
            std::string::npos);
  EXPECT_NE(
      error_of(
          ok + "\n\n{\"t\": 1, \"compartments\": [{\"counts\": [1, -2]}, {\"counts\": [3, 4]}]}\n",
          3)
          .find("compartments[0].counts[1]"),
      std::string::npos);
  EXPECT_NE(error_of(ok + "\n{\"t\": 1, \"n\": [[1, 2], [3, 4]]}\n", 2).find("mixes"),
            std::string::npos);
  EXPECT_NE(error_of(ok + "\n{\"summary\": {}}\n{\"t\": 2, \"n\": [[1, 2], [3, 4]]}\n", 3)
                .find("after the {\"summary\""),
            std::string::npos);
  EXPECT_NE(error_of("{\"t\": 0, \"x\": 1}\n", 1).find("expected \"compartments\""),
            std::string::npos);
  EXPECT_NE(error_of("time,a,b\n", 1).find("CSV header"), std::string::npos);
  EXPECT_NE(error_of("t,left_1,left_2,right_1,right_2\n0,1,2,3,4\n1,1,2,3\n", 3).find("4 columns"),
            std::string::npos);
  EXPECT_NE(
      error_of("t,left_1,left_2,right_1,right_2\n0,1,2,3,4\n1,1,x,3,4\n", 3).find("left_2 = \"x\""),
      std::string::npos);
  EXPECT_NE(error_of("t,left_1,right_1\n", 1).find("no samples"), std::string::npos);
  // The message starts with NAME:LINE.
  EXPECT_EQ(error_of("t,left_1,right_1\n0,1\n", 2).rfind("f:2: ", 0), 0u);
}

TEST(TimeseriesIo, ReadsVelocitySamplesOrAHistogram) {
  std::istringstream a("# v_x in cm/s\n1.5\n-2\n\n3e1\n");
  const VelocityInput v = read_velocity_input(a, "v");
  EXPECT_EQ(v.kind, VelocityInput::Kind::kSamples);
  EXPECT_EQ(v.samples, (std::vector<double>{1.5, -2.0, 30.0}));
  std::istringstream b("{\"lo\": -10, \"hi\": 10,\n \"counts\": [1, 2, 3, 4]}\n");
  const VelocityInput h = read_velocity_input(b, "v");
  EXPECT_EQ(h.kind, VelocityInput::Kind::kHistogram);
  EXPECT_DOUBLE_EQ(h.histogram.lo, -10.0);
  EXPECT_EQ(h.histogram.counts.size(), 4u);
  std::istringstream c("1.0\nfast\n");
  try {
    read_velocity_input(c, "v");
    ADD_FAILURE() << "no error";
  } catch (const SeriesReadError& e) {
    EXPECT_EQ(e.line(), 2);
  }
  std::istringstream d("{\"lo\": 0, \"hi\": 1, \"counts\": [1, 2], \"bins\": 2}");
  EXPECT_THROW(read_velocity_input(d, "v"), SeriesReadError);
  std::istringstream e(
      "{\"lo\": 0, \"hi\": 1, \"counts\": [1, 2], \"underflow\": 3, \"overflow\": 1}");
  EXPECT_DOUBLE_EQ(read_velocity_input(e, "v").outside, 4.0);
}

TEST(TimeseriesIo, ReadsVelocityHistogramsFromARunSummary) {
  std::istringstream in(
      R"({"t": 0, "compartments": [{"counts": [1, 2]}, {"counts": [3, 4]}]}
{"summary": {"events": 3, "histograms": {"vx": [[{"lo": -1, "hi": 1, "counts": [1, 2], "underflow": 0, "overflow": 1}, {"lo": -1, "hi": 1, "counts": [3, 4]}], [{"lo": -2, "hi": 2, "counts": [5, 6, 7]}, {"lo": -1, "hi": 1, "counts": [0, 0]}]]}}}
)");
  const VelocityInput v = read_velocity_input(in, "run");
  ASSERT_EQ(v.kind, VelocityInput::Kind::kRun);
  ASSERT_EQ(v.vx.size(), 2u);
  EXPECT_EQ(v.vx[1][0].counts.size(), 3u);
  EXPECT_DOUBLE_EQ(v.vx_outside[0][0], 1.0);
  std::istringstream bad("{\"t\": 0}\n{\"t\": 1}\n");
  try {
    read_velocity_input(bad, "run");
    ADD_FAILURE() << "no error";
  } catch (const SeriesReadError& e) {
    EXPECT_EQ(e.line(), 2);  // the last line should have been the summary
  }
}

// The summary of today's gransim run holds the histograms under
// "observables", the session API's schema (server/io/observables_json.h).
TEST(TimeseriesIo, ReadsVelocityHistogramsFromTheObservablesOfARunSummary) {
  Histogram empty;
  empty.lo = -1.0;
  empty.hi = 1.0;
  empty.counts = {0.0, 0.0};
  Observables o;
  o.vx.assign(2, std::vector<Histogram>(2, empty));
  o.vx[1][0].lo = -2.0;
  o.vx[1][0].hi = 2.0;
  o.vx[1][0].counts = {5.0, 6.0, 7.0};
  o.vx[0][1].overflow = 2.0;
  const nlohmann::json summary = {
      {"summary", {{"events", 3}, {"observables", observables_json(o, SimConfig{})}}}};
  std::istringstream in("{\"t\": 0}\n" + summary.dump() + "\n");
  const VelocityInput v = read_velocity_input(in, "run");
  ASSERT_EQ(v.kind, VelocityInput::Kind::kRun);
  ASSERT_EQ(v.vx.size(), 2u);
  EXPECT_EQ(v.vx[1][0].counts, (std::vector<double>{5.0, 6.0, 7.0}));
  EXPECT_DOUBLE_EQ(v.vx[1][0].lo, -2.0);
  EXPECT_DOUBLE_EQ(v.vx_outside[0][1], 2.0);
  // Neither key: the message names the one gransim writes now.
  std::istringstream none("{\"t\": 0}\n{\"summary\": {\"events\": 3}}\n");
  try {
    read_velocity_input(none, "run");
    ADD_FAILURE() << "no error";
  } catch (const SeriesReadError& e) {
    EXPECT_NE(std::string(e.what()).find("observables.vx"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gran
