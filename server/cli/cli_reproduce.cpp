// gransim reproduce: the paper's figures from the presets, data + report.md.
//
//   gransim reproduce (--figure NAME ... | --all) [--cycles N] [--jobs J]
//       [--seeds S0:S1 | --seed S] [--drive-scale F] [--base-law LAW] [--printed]
//       [--phase-grid NX,NY] [--window W] [--quiet] --out DIR
#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "server/cli/cli.h"
#include "server/cli/reproduce/reproduce.h"
#include "server/cli/reproduce/reproduce_sweep.h"
#include "server/cli/sweep_mpi.h"

namespace gran {

namespace {

std::string usage() {
  std::string figs, extra;
  for (const std::string& f : reproduce_all_figures()) figs += " " + f;
  for (const std::string& f : reproduce_extra_figures()) extra += " " + f;
  return "usage: gransim reproduce (--figure NAME ... | --all) [--cycles N] [--jobs J]\n"
         "                         [--seeds S0:S1 | --seed S] [--drive-scale F]\n"
         "                         [--base-law LAW] [--printed] [--phase-grid NX,NY]\n"
         "                         [--window W] [--quiet] --out DIR\n"
         "\n"
         "Runs the paper's presets in parallel (J threads, default: the core count) and\n"
         "writes every curve of each figure as CSV and JSON, a PNG snapshot of each\n"
         "event-driven run, each figure as a PNG plot with its gnuplot script\n"
         "(fig_*.png, fig_*.gp; needs gnuplot, Debian's gnuplot-nox), and\n"
         "DIR/report.md: the paper's statement beside ours, and the scorecard of\n"
         "docs/reproduction.md on the runs.\n"
         "\n"
         "figures (--all):" +
         figs +
         "\n"
         "  or one panel: panels4-C, panels4-freq-B, panels4dp-A, mft_solut-D, ...\n"
         "figures not in --all:" +
         extra +
         "\n"
         "  fidelity-study: the drive calibrated on figpdv's speeds, validated on the\n"
         "  paper's claims on held-out seeds, and the scorecard's sensitivity to the\n"
         "  scale (hours on 2 cores); ed-phase1: the event-driven regime map beside the\n"
         "  mean-field phase1 (about half an hour). Their runs are sweeps (docs/sweeps.md)\n"
         "  in DIR/fidelity_study_runs and DIR/ed_phase1_runs: the same command resumes a\n"
         "  killed run, and under mpirun (these two figures only) the runs go over the\n"
         "  ranks\n"
         "--cycles N       run length of every event-driven run (default: distribu 3e5,\n"
         "                 panels4, -freq, dp 1e5, snapshot 2e4, drive-variants 1e4); for\n"
         "                 fidelity-study the panels' and the calibration's length, the\n"
         "                 snapshot's N/5, distribu's and its reference's 3 N\n"
         "--seeds S0:S1    run every paper panel on the seeds S0..S1 (the scorecard pools\n"
         "                 them; fidelity-study: the scan's seeds, default 1:4; ed-phase1 1:3)\n"
         "--seed S         override the presets' seed\n"
         "--drive-scale F  set drive.scale of every event-driven run (1: the printed\n"
         "                 half stroke; the presets carry the drive study's value)\n"
         "--base-law LAW   set restitution.base_law: elastic, constant, velocity_dependent\n"
         "--printed        the printed reading of the drive: triangle, drive.scale 1, elastic\n"
         "                 base, distribu at its caption's A = 0.8 sigma (before --drive-scale\n"
         "                 and --base-law, which still apply)\n"
         "--phase-grid     phase1/phase2 grid (default 20,20)\n"
         "--window W       distribu: cycles per full/empty window (default 20)\n"
         "--write-claims   write each preset's claims (\"reproduces\") from the scorecard\n"
         "                 into its file, with this command, the commit and the seeds, and\n"
         "                 DIR/claims.json (needs --all)\n"
         "fidelity-study only:\n"
         "--scales a,b,... the scan's drive scales (default 0.21 to 1; 'none': no scan)\n"
         "--laws L,...     base laws: elastic, velocity_dependent (default both)\n"
         "--waveforms W,.. waveforms: triangle, sawtooth (default both)\n"
         "--calibration-seeds S0:S1  the calibration's seeds (default 1:2)\n"
         "--validation-seeds S0:S1   the held-out seeds (default 101:104); one that the\n"
         "                 calibration or the scan uses is refused\n"
         "ed-phase1 only:\n"
         "--merge FILE     an earlier ed_phase1.json is redrawn, not re-run\n";
}

double positive(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !(v > 0) || v > 1e15)
    throw UsageError{flag + " = " + text + ": allowed a finite number > 0"};
  return v;
}

int positive_int(const std::string& flag, const std::string& text) {
  return parse_int(flag, text, 1, 100000);
}

}  // namespace

int reproduce_main(const std::vector<std::string>& args) {
  ReproduceOptions o;
  o.command_line = "gransim reproduce";
  for (const std::string& a : args) o.command_line += " " + a;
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
      if (*o.drive_scale > 10.0) throw UsageError{"--drive-scale = " + args[k] + ": allowed (0, 10]"};
    } else if (a == "--printed") {
      o.printed = true;
    } else if (a == "--seed") {
      o.seed = parse_count(a, value());
    } else if (a == "--phase-grid") {
      const std::string g = value();
      const std::size_t comma = g.find(',');
      if (comma == std::string::npos) throw UsageError{"--phase-grid = " + g + ": allowed NX,NY"};
      o.phase_nx = positive_int("--phase-grid NX", g.substr(0, comma));
      o.phase_ny = positive_int("--phase-grid NY", g.substr(comma + 1));
      if (o.phase_nx < 2 || o.phase_ny < 2)
        throw UsageError{"--phase-grid = " + g + ": allowed NX, NY >= 2"};
    } else if (a == "--scales") {
      const std::string list = value();
      if (list == "none") {
        o.study_no_scan = true;
      } else {
        for (const std::string& item : split_list(list)) o.study_scales.push_back(positive(a, item));
      }
    } else if (a == "--laws") {
      o.study_laws = split_list(value());
    } else if (a == "--waveforms") {
      o.study_waveforms = split_list(value());
    } else if (a == "--merge") {
      o.study_merge = value();
    } else if (a == "--seeds") {
      o.seeds = parse_seed_range(a, value());
    } else if (a == "--calibration-seeds") {
      o.study_calibration_seeds = parse_seed_range(a, value());
    } else if (a == "--validation-seeds") {
      o.study_validation_seeds = parse_seed_range(a, value());
    } else if (a == "--base-law") {
      o.base_law = value();
    } else if (a == "--window") {
      o.window_cycles = positive(a, value());
    } else if (a == "--out") {
      o.out = value();
    } else if (a == "--write-claims") {
      o.write_claims = true;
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
    // Under mpirun rank 0 alone reports bad input.
    if (launcher_rank() != 0) return 2;
    throw UsageError{e.what()};
  } catch (const UsageError&) {
    if (launcher_rank() != 0) return 2;
    throw;
  }
  if (!reproduce_writes_files()) return 0;  // a rank of an MPI job other than 0
  for (const std::string& w : s.figure_warnings)
    std::fprintf(stderr, "gransim reproduce: figure not drawn: %s\n", w.c_str());
  std::fprintf(stderr,
               "gransim reproduce: %d runs (%d failed) in %.1f s; %.3g cycles, %.3g events "
               "(event-driven); report: %s\n",
               s.runs, s.failed, s.wall_seconds, s.ed_cycles, static_cast<double>(s.ed_events),
               s.report.string().c_str());
  return s.failed ? 1 : 0;
}

}  // namespace gran
