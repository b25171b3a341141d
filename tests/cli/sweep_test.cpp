// gransim sweep (server/cli/sweep.h, cli_sweep.cpp): axes and their errors
// in-process; the command itself through the gransim binary, as a user (and
// mpirun) starts it: bad input before any run, the same bits with --jobs 1
// and 2 and under mpirun -np 2, resuming after a kill or damage, the
// refusal of a different sweep in DIR; and gransim reproduce's multi-run
// figures (ed-phase1, the fidelity study), whose runs are sweeps too: resumed
// and under mpirun they give the same figure files. Every run is 40-150 cycles of the
// snapshot preset (90 disks, ~10-40 ms each), so the file takes a few
// seconds. Every comparison is exact: a point is a plain function of its
// config and seed, and the point files carry no wall time.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server/cli/sweep.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Every directory a test asked for, removed when the test program ends. The
// pid keeps two test programs on one machine (two checkouts' suites at
// once) out of each other's directories.
struct RemovedAtExit {
  std::vector<fs::path> dirs;
  ~RemovedAtExit() {
    for (const fs::path& d : dirs) {
      fs::remove_all(d);
      fs::remove(d.string() + ".stderr");  // what the command printed (reproduce(), sweep())
    }
  }
};

fs::path fresh_dir(const std::string& name) {
  static RemovedAtExit at_exit;
  const fs::path dir =
      fs::temp_directory_path() / ("gran_sweep_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  at_exit.dirs.push_back(dir);
  return dir;
}

struct Result {
  int code = -1;
  std::string err;
};

// Runs `prefix gransim sweep ARGS --out DIR`, stderr captured.
Result sweep(const std::string& args, const fs::path& dir, const std::string& prefix = "") {
  const fs::path err = dir.string() + ".stderr";
  const std::string cmd = prefix + "'" GRANSIM_EXE "' sweep " + args + " --out '" + dir.string() +
                          "' >/dev/null 2>'" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = read_text(err);
  return r;
}

// 2 frequencies x 2 amplitudes x 2 seeds: 8 points.
const std::string kSweep =
    "--preset snapshot --axis drive.frequency=40,50 --axis drive.amplitude=0.15:0.25:2 "
    "--seeds 1:2 --cycles 40";

// Every point file named by DIR/index.json, then points.csv: the results.
std::vector<std::pair<std::string, std::string>> results(const fs::path& dir) {
  std::vector<std::pair<std::string, std::string>> out;
  const json index = json::parse(read_text(dir / "index.json"));
  for (const json& p : index.at("points")) {
    EXPECT_EQ(p.at("status"), "done") << p.dump();
    const std::string f = p.at("file").get<std::string>();
    out.emplace_back(f, read_text(dir / f));
  }
  out.emplace_back("points.csv", read_text(dir / "points.csv"));
  return out;
}

void expect_same_results(const fs::path& a, const fs::path& b) {
  const auto ra = results(a), rb = results(b);
  ASSERT_EQ(ra.size(), rb.size());
  for (std::size_t k = 0; k < ra.size(); ++k) {
    EXPECT_EQ(ra[k].first, rb[k].first);
    EXPECT_FALSE(ra[k].second.empty()) << ra[k].first;
    EXPECT_TRUE(ra[k].second == rb[k].second) << ra[k].first << " differs";
  }
}

TEST(ParamAxis, ListsTakeValuesAsSetDoes) {
  const gran::ParamAxis a = gran::parse_axis("drive.waveform=triangle,sawtooth");
  EXPECT_EQ(a.key, "drive.waveform");
  EXPECT_EQ(a.values, (std::vector<json>{"triangle", "sawtooth"}));
  EXPECT_EQ(gran::parse_axis("r=0.8,1").values, (std::vector<json>{0.8, 1}));
}

TEST(ParamAxis, RangesIncludeBothEndsAndStayIntegersWhenTheyCan) {
  EXPECT_EQ(gran::parse_axis("species.1.count=10:30:3").values, (std::vector<json>{10, 20, 30}));
  const auto lin = gran::parse_axis("x=0.1:0.3:3").values;
  EXPECT_EQ(lin.front().get<double>(), 0.1);
  EXPECT_EQ(lin.back().get<double>(), 0.3);
  const auto lg = gran::parse_axis("x=1:100:3:log").values;
  ASSERT_EQ(lg.size(), 3u);
  EXPECT_EQ(lg[0].get<double>(), 1.0);
  EXPECT_NEAR(lg[1].get<double>(), 10.0, 1e-12);  // pow() rounding in the middle point
  EXPECT_EQ(lg[2].get<double>(), 100.0);
}

TEST(ParamAxis, BadAxesNameTheAxis) {
  for (const char* bad : {"drive.frequency=", "drive.frequency=1:2", "drive.frequency=1:2:1",
                          "drive.frequency=a:2:3", "drive.frequency=0:2:3:log",
                          "drive.frequency=1:2:3:lin", "drive.frequency=1,,2"}) {
    try {
      gran::parse_axis(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const gran::UsageError& e) {
      EXPECT_EQ(e.message.rfind("--axis drive.frequency: ", 0), 0u) << e.message;
    }
  }
}

TEST(SweepCommand, BadInputExitsNamingTheAxisBeforeAnyRun) {
  const struct {
    const char* axis;
    const char* says;
  } cases[] = {
      {"drive.frequncy=40,50", "--axis drive.frequncy: value 40: drive.frequncy: unknown key"},
      {"drive.frequency=", "--axis drive.frequency: empty axis"},
      {"drive.frequency=50:10", "--axis drive.frequency: range 50:10"},
      {"drive.frequency=40,-1", "--axis drive.frequency: value -1"},
  };
  for (const auto& c : cases) {
    const fs::path dir = fresh_dir("bad");
    const Result r = sweep(std::string("--preset snapshot --cycles 10 --axis ") + c.axis, dir);
    EXPECT_EQ(r.code, 2) << c.axis;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir)) << "a run started for " << c.axis;
  }
}

TEST(SweepCommand, JobsOneAndTwoGiveTheSameBits) {
  const fs::path one = fresh_dir("jobs1"), two = fresh_dir("jobs2");
  const Result r1 = sweep(kSweep + " --jobs 1", one);
  ASSERT_EQ(r1.code, 0) << r1.err;
  // One progress line per point: done of total, elapsed, time left.
  EXPECT_NE(r1.err.find("gransim sweep: 8/8 points, "), std::string::npos) << r1.err;
  EXPECT_NE(r1.err.find(" s left; point "), std::string::npos) << r1.err;
  const Result r2 = sweep(kSweep + " --jobs 2 --quiet", two);
  ASSERT_EQ(r2.code, 0) << r2.err;
  EXPECT_EQ(r2.err, "");
  expect_same_results(one, two);
  const std::string csv = read_text(one / "points.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "id,drive.frequency,drive.amplitude,seed,status,heavy_left_mean,heavy_left_sd,"
            "light_left_mean,light_left_sd,regime,regime_confidence,switches,T_light_erg,"
            "T_heavy_erg");
  EXPECT_NE(csv.find("\n7,50,0.25,2,done,"), std::string::npos) << csv;
}

TEST(SweepCommand, SummaryOnlyKeepsTheRunsLastLine) {
  const fs::path full = fresh_dir("full"), summary = fresh_dir("summary");
  const std::string args = "--preset snapshot --axis drive.frequency=45 --cycles 40 --quiet";
  ASSERT_EQ(sweep(args, full).code, 0);
  ASSERT_EQ(sweep(args + " --summary-only", summary).code, 0);
  const std::string ndjson = read_text(full / "points/p0000.ndjson");
  const std::string last = ndjson.substr(ndjson.rfind('\n', ndjson.size() - 2) + 1);
  EXPECT_EQ(read_text(summary / "points/p0000.json"), last);
  EXPECT_EQ(json::parse(last).at("summary").count("wall_seconds"), 0u);
  EXPECT_EQ(read_text(full / "points.csv"), read_text(summary / "points.csv"));
}

TEST(SweepCommand, AResumedSweepGivesTheSameBits) {
  const fs::path whole = fresh_dir("whole"), cut = fresh_dir("cut");
  const std::string longer =
      "--preset snapshot --axis drive.frequency=40,45,50,55 --seeds 1:2 --cycles 150 --quiet";
  ASSERT_EQ(sweep(longer + " --jobs 2", whole).code, 0);
  // Killed part-way (wherever SIGKILL lands: the comparison holds for any).
  sweep(longer + " --jobs 1", cut, "timeout -s KILL 0.3 ");
  // Damage on top: one point marked running, one point's file gone.
  json index = json::parse(read_text(cut / "index.json"));
  index["points"][1]["status"] = "running";
  std::ofstream(cut / "index.json") << index.dump();
  fs::remove(cut / "points/p0006.ndjson");
  const Result r = sweep(longer + " --jobs 2", cut);
  ASSERT_EQ(r.code, 0) << r.err;
  expect_same_results(whole, cut);
  for (const auto& e : fs::directory_iterator(cut / "points"))
    EXPECT_NE(e.path().extension(), ".part") << e.path();
}

TEST(SweepCommand, ADifferentSweepInDirIsRefusedUnlessForced) {
  const fs::path dir = fresh_dir("refuse");
  ASSERT_EQ(sweep("--preset snapshot --axis drive.frequency=40,50 --cycles 40 --quiet", dir).code, 0);
  const std::string other = "--preset snapshot --axis drive.frequency=40,60 --cycles 40 --quiet";
  const Result r = sweep(other, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("holds a different sweep (different axes)"), std::string::npos) << r.err;
  const Result forced = sweep(other + " --force", dir);
  EXPECT_EQ(forced.code, 0) << forced.err;
  EXPECT_NE(read_text(dir / "points.csv").find("\n1,60,"), std::string::npos);
}

TEST(SweepCommand, MpirunGivesTheSameBitsAsLocalThreads) {
#ifndef GRAN_MPIEXEC
  GTEST_SKIP() << "gransim was built without MPI";
#else
  const fs::path local = fresh_dir("local"), mpi = fresh_dir("mpi");
  ASSERT_EQ(sweep(kSweep + " --jobs 2 --quiet", local).code, 0);
  // In the sanitizer build the ranks run without LeakSanitizer: OpenMPI's
  // plugins keep memory past MPI_Finalize and are unloaded before the leak
  // check, so their leaks have no module name to suppress. The point code
  // the ranks run is leak-checked by the local tests above.
  const Result r = sweep(kSweep + " --jobs 1", mpi,
                         "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 '" GRAN_MPIEXEC
                         "' -np 2 --oversubscribe --allow-run-as-root -x ASAN_OPTIONS ");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("gransim sweep: 8/8 points, "), std::string::npos) << r.err;
  expect_same_results(local, mpi);
#endif
}

// `prefix gransim reproduce ARGS --out DIR`, stderr captured.
Result reproduce(const std::string& args, const fs::path& dir, const std::string& prefix = "") {
  const fs::path err = dir.string() + ".stderr";
  const std::string cmd = prefix + "'" GRANSIM_EXE "' reproduce " + args + " --out '" +
                          dir.string() + "' >/dev/null 2>'" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = read_text(err);
  return r;
}

#ifdef GRAN_MPIEXEC
// As MpirunGivesTheSameBitsAsLocalThreads says, the ranks run without
// LeakSanitizer.
const std::string kMpirun = "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 '" GRAN_MPIEXEC
                            "' -np 2 --oversubscribe --allow-run-as-root -x ASAN_OPTIONS ";
#endif

// ed-phase1 on 7 x 11 points, one seed, 100 cycles (~10 ms a run): its runs
// are a sweep in OUT/ed_phase1_runs whose point files carry each run's R
// (the caption's and the effective one) and label; a killed reproduce resumed, and one under mpirun -np 2, write
// the same ed_phase1.json; another run length in the same OUT is refused
// with the directory to delete.
TEST(ReproduceSweeps, EdPhaseResumesAndRunsUnderMpirun) {
  const std::string args = "--figure ed-phase1 --cycles 100 --seeds 1:1 --quiet";
  const fs::path whole = fresh_dir("edp_whole"), cut = fresh_dir("edp_cut");
  Result r = reproduce(args + " --jobs 2", whole);
  ASSERT_EQ(r.code, 0) << r.err;
  const json index = json::parse(read_text(whole / "ed_phase1_runs/index.json"));
  ASSERT_EQ(index.at("points").size(), 77u);
  const json figure = json::parse(read_text(whole / "ed_phase1.json"));
  ASSERT_EQ(figure.size(), 77u);
  for (std::size_t k = 0; k < 77; ++k) {
    const json& p = index["points"][k];
    ASSERT_EQ(p.at("status"), "done") << p.dump();
    const json run = json::parse(read_text(whole / "ed_phase1_runs" / p.at("file").get<std::string>()));
    EXPECT_EQ(figure[k].at("seeds").at(0), run.at("label")) << k;
    EXPECT_EQ(figure[k].at("R"), run.at("R")) << k;
    // The axis beside R_MF: R at the drive as it acts, >= the caption's R
    // for every drive weaker than the printed one.
    EXPECT_EQ(figure[k].at("R_effective"), run.at("R_effective")) << k;
    EXPECT_GE(run.at("R_effective").get<double>(), run.at("R").get<double>()) << k;
  }
  const std::string expected = read_text(whole / "ed_phase1.json");
  reproduce(args + " --jobs 1", cut, "timeout -s KILL 0.4 ");
  r = reproduce(args + " --jobs 2", cut);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(read_text(cut / "ed_phase1.json") == expected);
  r = reproduce("--figure ed-phase1 --cycles 120 --seeds 1:1 --quiet", cut);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("holds a different sweep (different length"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("delete " + (cut / "ed_phase1_runs").string()), std::string::npos) << r.err;
#ifdef GRAN_MPIEXEC
  const fs::path mpi = fresh_dir("edp_mpi");
  r = reproduce(args + " --jobs 1", mpi, kMpirun);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(read_text(mpi / "ed_phase1.json") == expected);
  // Figures that are not sweeps are refused under mpirun, by rank 0 alone.
  r = reproduce("--figure panels4 --quiet", fresh_dir("mpi_panels"), kMpirun);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("--figure = panels4: under mpirun"), std::string::npos) << r.err;
#endif
}

// The fidelity study on one family at its shortest runs (1000 cycles; one
// calibration seed, one validation seed, one scale of the scan): its batches
// of runs are sweeps in OUT/fidelity_study_runs. With half of every batch's
// point files removed (as a kill would leave them unwritten) the same
// command runs those again and scores the same: fidelity_study.json equal
// but for the wall time. The seeds the calibration and the scan used are
// recorded, and none of them is a validation seed.
TEST(ReproduceSweeps, FidelityStudyResumesToTheSameScores) {
  const std::string args =
      "--figure fidelity-study --cycles 1000 --seeds 1:1 --calibration-seeds 3:3 "
      "--validation-seeds 2:2 --laws elastic --waveforms triangle --scales 0.5 --quiet --jobs 2";
  const fs::path dir = fresh_dir("fs");
  Result r = reproduce(args, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  json a = json::parse(read_text(dir / "fidelity_study.json"));
  EXPECT_GT(a.at("runs").get<int>(), 15);  // 13 panels, distribu and its reference at least
  const std::vector<std::uint64_t> fit = a.at("options").at("fit_seeds_used");
  EXPECT_EQ(fit, (std::vector<std::uint64_t>{1, 3}));  // the scan's and the calibration's
  for (const json& m : a.at("validation")) EXPECT_EQ(m.at("seeds"), json::array({2}));
  int removed = 0;
  for (const auto& batch : fs::directory_iterator(dir / "fidelity_study_runs")) {
    const json index = json::parse(read_text(batch.path() / "index.json"));
    for (const json& p : index.at("points"))
      if (p.at("id").get<int>() % 2 == 1) removed += fs::remove(batch.path() / p.at("file").get<std::string>());
  }
  EXPECT_GT(removed, 7);
  fs::remove(dir / "fidelity_study.json");
  r = reproduce(args, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  json b = json::parse(read_text(dir / "fidelity_study.json"));
  a.erase("wall_seconds");
  b.erase("wall_seconds");
  EXPECT_TRUE(a == b);
  // A validation seed that the calibration or the scan uses is refused,
  // naming the seed.
  r = reproduce("--figure fidelity-study --cycles 1000 --seeds 1:2 --calibration-seeds 5:6 "
                "--validation-seeds 2:3 --quiet",
                fresh_dir("fs_overlap"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("seed 2 is also a scan seed"), std::string::npos) << r.err;
}

}  // namespace
