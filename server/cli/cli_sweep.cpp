// gransim sweep: event-driven runs over the cartesian product of parameter
// axes and seeds, on local threads or the ranks of an MPI job; see
// server/cli/sweep.h and docs/sweeps.md.
//
//   gransim sweep (--preset NAME | --config FILE.json) [--set key.path=value ...]
//       --axis key=v1,v2,... | --axis key=lo:hi:n[:log] ... [--seeds S0:S1]
//       (--cycles N | --time SECONDS | --events N) [--jobs J] --out DIR
//       [--summary-only] [--force] [--quiet]
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "server/cli/cli.h"
#include "server/cli/sweep.h"
#include "server/cli/sweep_mpi.h"

namespace gran {

namespace {

const char* kSweepUsage =
    "usage: gransim sweep (--preset NAME | --config FILE.json) [--set key.path=value ...]\n"
    "                     --axis key=v1,v2,... | --axis key=lo:hi:n[:log]  (repeatable)\n"
    "                     [--seeds S0:S1] (--cycles N | --time SECONDS | --events N)\n"
    "                     [--jobs J] --out DIR [--summary-only] [--force] [--quiet]\n"
    "\n"
    "Runs `gransim run` at every point of the cartesian product of the axes and the\n"
    "seeds (the first axis varies slowest, the seed fastest) on J threads (default:\n"
    "every core), or on the ranks of `mpirun -np N gransim sweep ...` (J threads per\n"
    "rank). An axis is a dotted preset key as --set takes it, with a list of values or\n"
    "n values from lo to hi (evenly, or log spaced with :log).\n"
    "\n"
    "DIR/points/pNNNN.ndjson  each point's `gransim run` NDJSON (pNNNN.json, the\n"
    "                         summary line only, with --summary-only), without the\n"
    "                         wall time, so that the same point gives the same bits\n"
    "DIR/index.json           the sweep, and each point's values, seed, status (pending,\n"
    "                         running, done, failed with its message), wall time and record\n"
    "DIR/points.csv           per point: heavy and light left fraction mean and sd, the\n"
    "                         regime label, switches, temperatures\n"
    "\n"
    "The same command again resumes the sweep: points done are skipped. A different\n"
    "sweep in DIR is refused unless --force (which starts afresh). A progress line per\n"
    "finished point goes to stderr (--quiet: none). Exit 0 when every point is done,\n"
    "1 when one failed, 2 on bad input (before any run).\n";

}  // namespace

int sweep_main(const std::vector<std::string>& args) {
  ModelArgs source;
  SweepSpec spec;
  std::string out;
  int jobs = 0;
  bool force = false, quiet = false;
  std::vector<std::string> axes;
  const auto flag = [&](const std::string& a, const ArgValue& value) {
    if (a == "--axis") {
      axes.push_back(value());
    } else if (a == "--seeds") {
      spec.seeds = parse_seed_range(a, value());
    } else if (parse_run_length_flag(spec.length, a, value)) {
    } else if (a == "--jobs") {
      jobs = parse_int(a, value(), 1, 1024);
    } else if (a == "--out") {
      out = value();
    } else if (a == "--summary-only") {
      spec.summary_only = true;
    } else if (a == "--force") {
      force = true;
    } else if (a == "--quiet") {
      quiet = true;
    } else {
      return false;
    }
    return true;
  };
  // Bad input is reported by rank 0 alone when a launcher started us.
  const bool quiet_rank = launcher_rank() != 0;
  try {
    if (!parse_command_args(args, kSweepUsage, source, flag)) return 0;
    if (source.sources() != 1)
      throw UsageError{std::string("give exactly one of --preset, --config\n") + kSweepUsage};
    spec.length.require_one(kSweepUsage);
    if (axes.empty()) throw UsageError{std::string("give at least one --axis\n") + kSweepUsage};
    if (out.empty()) throw UsageError{std::string("--out DIR is required\n") + kSweepUsage};
    std::size_t planned = 1;  // each axis bounded by the room the ones before it leave
    for (const std::string& a : axes) {
      spec.axes.push_back(parse_axis(a, kMaxCliSweepPoints / planned));
      planned *= spec.axes.back().values.size();
    }
    try {
      spec.base = load_model_document(source, "edmd");
    } catch (const std::exception& e) {
      throw UsageError{e.what()};
    }
    const std::vector<SweepPoint> points = plan_sweep(spec);
    const std::filesystem::path dir(out);
    const auto open_book = [&] {
      return std::make_unique<SweepBook>(spec, points, dir, force, !quiet);
    };
    return run_sweep(spec, points, dir, jobs, open_book);
  } catch (const UsageError&) {
    if (quiet_rank) return 2;
    throw;
  }
}

}  // namespace gran
