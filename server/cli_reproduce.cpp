// gransim reproduce: the paper's figures from the presets, data + report.md.
//
//   gransim reproduce (--figure NAME ... | --all) [--cycles N] [--jobs J]
//       [--drive-scale F] [--seed S] [--phase-grid NX,NY] [--window W] --out DIR
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "server/cli.h"
#include "server/reproduce.h"

namespace gran {

namespace {

std::string usage() {
  std::string figs;
  for (const std::string& f : reproduce_all_figures()) figs += " " + f;
  return "usage: gransim reproduce (--figure NAME ... | --all) [--cycles N] [--jobs J]\n"
         "                         [--drive-scale F] [--seed S] [--phase-grid NX,NY]\n"
         "                         [--window W] [--quiet] --out DIR\n"
         "\n"
         "Runs the paper's presets in parallel (J threads, default: the core count) and\n"
         "writes every curve of each figure as CSV and JSON, a PNG snapshot of each\n"
         "event-driven run, and DIR/report.md (the paper's statement beside ours).\n"
         "\n"
         "figures:" +
         figs +
         "\n"
         "  or one panel: panels4-C, panels4-freq-B, panels4dp-A, mft_solut-D, ...\n"
         "--cycles N       run length of every event-driven run (default per figure:\n"
         "                 distribu 1e5, snapshot/drive-scan/drive-variants 5e3, panels 1e4)\n"
         "--drive-scale F  multiply drive.amplitude of every event-driven run by F (R / F^2);\n"
         "                 NOT the paper's parameters: for the shifted comparison only\n"
         "--seed S         override the presets' seeds\n"
         "--phase-grid     phase1/phase2 grid (default 20,20)\n"
         "--window W       distribu: cycles per full/empty window (default 20)\n";
}

double positive(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !(v > 0) || v > 1e15)
    throw UsageError{flag + " = " + text + ": allowed a finite number > 0"};
  return v;
}

int positive_int(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || v < 1 || v > 100000)
    throw UsageError{flag + " = " + text + ": allowed an integer in 1..100000"};
  return static_cast<int>(v);
}

}  // namespace

int reproduce_main(const std::vector<std::string>& args) {
  ReproduceOptions o;
  bool all = false;
  for (std::size_t k = 0; k < args.size(); ++k) {
    const std::string& a = args[k];
    if (a == "--help" || a == "-h") {
      std::fputs(usage().c_str(), stdout);
      return 0;
    }
    auto value = [&]() -> std::string {
      if (k + 1 >= args.size()) throw UsageError{a + " needs a value\n" + usage()};
      return args[++k];
    };
    if (a == "--figure") {
      o.figures.push_back(value());
    } else if (a == "--all") {
      all = true;
    } else if (a == "--cycles") {
      o.cycles = positive(a, value());
    } else if (a == "--jobs") {
      o.jobs = positive_int(a, value());
    } else if (a == "--drive-scale") {
      o.drive_scale = positive(a, value());
    } else if (a == "--seed") {
      const std::string v = value();
      char* end = nullptr;
      const unsigned long long s = std::strtoull(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0' || v[0] == '-')
        throw UsageError{"--seed = " + v + ": allowed a non-negative integer"};
      o.seed = s;
    } else if (a == "--phase-grid") {
      const std::string g = value();
      const std::size_t comma = g.find(',');
      if (comma == std::string::npos) throw UsageError{"--phase-grid = " + g + ": allowed NX,NY"};
      o.phase_nx = positive_int("--phase-grid NX", g.substr(0, comma));
      o.phase_ny = positive_int("--phase-grid NY", g.substr(comma + 1));
      if (o.phase_nx < 2 || o.phase_ny < 2)
        throw UsageError{"--phase-grid = " + g + ": allowed NX, NY >= 2"};
    } else if (a == "--window") {
      o.window_cycles = positive(a, value());
    } else if (a == "--out") {
      o.out = value();
    } else if (a == "--quiet") {
      o.progress = false;
    } else {
      throw UsageError{"unknown argument '" + a + "'\n" + usage()};
    }
  }
  if (all && !o.figures.empty()) throw UsageError{"give --all or --figure, not both"};
  if (all) o.figures = reproduce_all_figures();
  if (o.figures.empty()) throw UsageError{"give --figure NAME (repeatable) or --all\n" + usage()};
  if (o.out.empty()) throw UsageError{"--out DIR is required\n" + usage()};
  ReproduceSummary s;
  try {
    s = run_reproduction(o);
  } catch (const std::invalid_argument& e) {
    throw UsageError{e.what()};
  }
  std::fprintf(stderr,
               "gransim reproduce: %d runs (%d failed) in %.1f s; %.3g cycles, %.3g events "
               "(event-driven); report: %s\n",
               s.runs, s.failed, s.wall_seconds, s.ed_cycles, static_cast<double>(s.ed_events),
               s.report.string().c_str());
  return s.failed ? 1 : 0;
}

}  // namespace gran
