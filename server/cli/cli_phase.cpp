// gransim phase: a mean-field phase diagram (figs. phase1, phase2) as one
// JSON document: the grid points with their regimes, the transition lines
// (bisected), the Hopf and pitchfork points of the symmetric state.
//
//   gransim phase (--preset phase1 | --preset phase2 | --config FILE.json)
//       [--grid NX,NY] [--set key.path=value ...] [--threads N] [--out FILE]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/meanfield/phase_diagram.h"
#include "server/cli/cli.h"
#include "server/io/mean_field_json.h"

namespace gran {

namespace {

using nlohmann::json;

const char* kPhaseUsage =
    "usage: gransim phase (--preset phase1 | --preset phase2 | --config FILE.json)\n"
    "                     [--grid NX,NY] [--set key.path=value ...] [--threads N] [--out FILE]\n"
    "\n"
    "Computes a mean-field phase diagram: the regime (symmetric, oscillating,\n"
    "asymmetric) of a run at every grid point (x = m2/m1 or N2/N, R_MF log-spaced),\n"
    "the transitions between regimes bisected in R_MF with their onset kind, and\n"
    "the Hopf / pitchfork points of the symmetric state from its eigenvalues.\n"
    "Sweeps run on all cores (--threads to limit). --set sweep.R_max=100 etc.\n";

int positive_int(const std::string& flag, const std::string& text) {
  return parse_int(flag, text, 1, 1024);
}

}  // namespace

int phase_main(const std::vector<std::string>& args) {
  ModelArgs source;
  std::string out_path;
  int nx = 0, ny = 0, threads = 0;
  const auto flag = [&](const std::string& a, const ArgValue& value) {
    if (a == "--grid") {
      const std::string g = value();
      const auto comma = g.find(',');
      if (comma == std::string::npos) throw UsageError{"--grid = " + g + ": allowed NX,NY"};
      nx = positive_int("--grid NX", g.substr(0, comma));
      ny = positive_int("--grid NY", g.substr(comma + 1));
      if (ny < 2) throw UsageError{"--grid NY = " + std::to_string(ny) + ": allowed >= 2"};
    } else if (a == "--threads") {
      threads = positive_int(a, value());
    } else if (a == "--out") {
      out_path = value();
    } else {
      return false;
    }
    return true;
  };
  if (!parse_command_args(args, kPhaseUsage, source, flag)) return 0;
  const json doc = load_model_document(source, "meanfield");
  PhaseSweep sweep = phase_sweep_from_json(doc);
  if (nx > 0) {
    sweep.nx = nx;
    sweep.ny = ny;
  }
  if (threads > 0) sweep.threads = threads;
  std::fprintf(stderr, "gransim phase: %d x %d grid (%s), running...\n", sweep.nx, sweep.ny,
               to_string(sweep.axis));
  const PhaseDiagram d = compute_phase_diagram(sweep);
  const nlohmann::ordered_json j = phase_document_json(d, source.preset.value_or(""), doc);
  std::ofstream file;
  if (!out_path.empty()) {
    file.open(out_path);
    if (!file) throw std::runtime_error("--out " + out_path + ": cannot open for writing");
  }
  std::ostream& out = out_path.empty() ? std::cout : file;
  out << j.dump() << '\n';
  out.flush();
  if (!out) throw std::runtime_error("writing the output failed");
  std::fprintf(stderr, "gransim phase: %d runs on %d threads in %.2f s; %zu transitions, %zu "
               "stability points\n",
               d.runs, d.threads, d.seconds, d.transitions.size(), d.stability.size());
  return 0;
}

}  // namespace gran
