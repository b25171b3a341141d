// gransim reproduce --figure ed-phase1: see server/cli/reproduce/ed_phase.h.
#include "server/cli/reproduce/ed_phase.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/analysis/control_parameter.h"
#include "core/util/format.h"
#include "core/util/parallel.h"
#include "core/analysis/recorded_run.h"
#include "server/io/config_json.h"
#include "server/io/json_reader.h"
#include "server/io/mean_field_json.h"
#include "server/cli/reproduce/plots.h"
#include "server/io/presets.h"
#include "server/cli/reproduce/reproduce_runs.h"
#include "server/cli/reproduce/reproduce_sweep.h"

namespace gran {

namespace {

using ojson = nlohmann::ordered_json;

const char* kLabels[] = {"symmetric", "switching", "locked", "partial", "mixed"};
const char* kColours[] = {"#4daf4a", "#ff7f00", "#377eb8", "#bbbbbb", "#e41a1c"};

}  // namespace

std::string ed_phase_label(const PanelFeatures& f) {
  if (localized(f)) return "locked";
  if (switching(f)) return "switching";
  if (equidistributed(f)) return "symmetric";
  return "partial";
}

EdPhaseResult run_ed_phase(const EdPhaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  EdPhaseResult res;
  res.options = opt;
  const PresetStore store(opt.presets_dir.empty() ? default_presets_dir() : opt.presets_dir);
  const nlohmann::json base = store.load(opt.preset);
  const double m1 = base["species"][0]["mass"].get<double>();
  const double sigma = base["species"][0]["diameter"].get<double>();
  struct Task {
    std::size_t point;
    std::size_t seed;
  };
  std::vector<Task> tasks;
  for (double ratio : opt.mass_ratios) {
    for (double w : opt.widths_sigma) {
      EdPhasePoint p;
      p.mass_ratio = ratio;
      p.width_sigma = w;
      p.seed_labels.assign(opt.seeds.size(), "");
      res.points.push_back(p);
      for (std::size_t k = 0; k < opt.seeds.size(); ++k) tasks.push_back({res.points.size() - 1, k});
    }
  }
  if (!opt.reuse.empty()) {
    // The points of an earlier run, as its ed_phase1.json has them.
    res.points.clear();
    const nlohmann::json earlier = read_json_file(opt.reuse);
    try {
      for (const nlohmann::json& e : earlier) {
        EdPhasePoint p;
        p.mass_ratio = e.at("m2_m1").get<double>();
        p.width_sigma = e.at("Lx_sigma").get<double>();
        p.R = e.at("R").get<double>();
        p.R_effective = e.contains("R_effective") && e["R_effective"].is_number()
                            ? e["R_effective"].get<double>()
                            : kReproNaN;
        p.seed_labels = e.at("seeds").get<std::vector<std::string>>();
        if (e.at("error").is_string()) p.error = e["error"].get<std::string>();
        res.points.push_back(p);
      }
    } catch (const nlohmann::json::exception& e) {
      throw std::invalid_argument(opt.reuse.string() + ": not an ed_phase1.json (" + e.what() + ")");
    }
    tasks.clear();
    res.runs = 0;
  }
  if (!tasks.empty()) {
    // The runs are a sweep (server/cli/reproduce/reproduce_sweep.h) in
    // OUT/ed_phase1_runs: m2 slowest, then Lx, the seed fastest, so that
    // point k is task k. Each point's file keeps its R and its label.
    SweepSpec spec;
    spec.base = base;
    ParamAxis mass{"species.1.mass", {}}, width{"box.width", {}};
    for (double ratio : opt.mass_ratios) mass.values.push_back(ratio * m1);
    for (double w : opt.widths_sigma) width.values.push_back(w * sigma);
    spec.axes = {mass, width};
    spec.seeds = opt.seeds;
    spec.length.cycles = opt.cycles;
    spec.analysis = "gransim reproduce ed-phase1 2: record_run, 20000 events per cycle at most, "
                    "the scorecard's label (ed_phase_label), R both ways";
    const double cycles = opt.cycles;
    spec.runner = [cycles](const SweepPoint& point, std::ostream& out) {
      const SimConfig cfg = sim_config_from_json(point.doc);
      RecordOptions ro;
      ro.cycles = cycles;
      ro.max_events_per_cycle = 20000.0;
      const RecordedRun run = record_run(cfg, ro);
      std::string label, error = run.error;
      try {
        label = ed_phase_label(panel_features(run.series));
      } catch (const std::exception& e) {
        label = "error";
        error = e.what();
      }
      const ojson j{{"R", control_parameter_R(cfg)},
                    {"R_effective", effective_control_parameter_R(cfg)},
                    {"label", label},
                    {"error", error.empty() ? ojson() : ojson(error)},
                    {"cycles", run.cycles},
                    {"events", run.events}};
      out << j.dump() << "\n";
      PointOutcome o;
      o.id = point.id;
      o.ok = o.file_written = true;
      return o;
    };
    const std::vector<SweepPoint> planned = plan_sweep(spec);
    const SweepFiles got =
        run_reproduce_sweep(spec, planned, opt.out / "ed_phase1_runs", opt.jobs, opt.progress);
    for (std::size_t k = 0; k < tasks.size(); ++k) {
      EdPhasePoint& p = res.points[tasks[k].point];
      const nlohmann::json& f = got.files[k];
      if (f.is_object()) {
        p.R = f.at("R").get<double>();
        p.R_effective = f.at("R_effective").get<double>();
        p.seed_labels[tasks[k].seed] = f.at("label").get<std::string>();
        if (f.at("error").is_string()) p.error = f["error"].get<std::string>();
      } else {
        p.seed_labels[tasks[k].seed] = "error";
        p.error = got.errors[k];
      }
    }
  }
  if (opt.reuse.empty()) res.runs = static_cast<int>(tasks.size());
  for (EdPhasePoint& p : res.points) {
    std::map<std::string, int> votes;
    for (const std::string& l : p.seed_labels) ++votes[l];
    p.label = "mixed";
    for (const auto& [l, n] : votes)
      if (2 * n > static_cast<int>(p.seed_labels.size())) p.label = l;
  }
  // The other ranks of an MPI job only ran points.
  if (!reproduce_writes_files()) return res;
  try {
    PhaseSweep sweep = phase_sweep_from_json(store.load("phase1"));
    sweep.nx = sweep.ny = 20;
    sweep.threads = std::max(1, opt.jobs);
    res.mean_field = compute_phase_diagram(sweep);
  } catch (const std::exception& e) {
    res.mean_field_error = e.what();
  }
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::vector<std::vector<double>> rows;
  ojson j = ojson::array();
  for (const EdPhasePoint& p : res.points) {
    const int code = static_cast<int>(std::find(std::begin(kLabels), std::end(kLabels), p.label) -
                                      std::begin(kLabels));
    rows.push_back({p.mass_ratio, p.width_sigma, p.R, p.R_effective, static_cast<double>(code)});
    j.push_back({{"m2_m1", p.mass_ratio},
                 {"Lx_sigma", p.width_sigma},
                 {"R", p.R},
                 {"R_effective", json_number<ojson>(p.R_effective)},
                 {"label", p.label},
                 {"seeds", p.seed_labels},
                 {"error", p.error.empty() ? ojson() : ojson(p.error)}});
  }
  repro_write_csv(opt.out / "ed_phase1.csv",
                  "m2_m1,Lx_sigma,R,R_effective,label_0sym_1switch_2locked_3partial_4mixed", rows);
  repro_write_text(opt.out / "ed_phase1.json", j.dump(1) + "\n");
  return res;
}

FigureOut figure_ed_phase(const EdPhaseResult& res, const std::filesystem::path& dir) {
  Figure f;
  f.title = "Event-driven regimes (left, R at the drive as it acts) beside the mean-field "
            "phase1 (right, R_{MF})";
  f.cols = 2;
  f.width = 1500;
  f.height = 650;
  PlotPanel a;
  a.title = "event-driven, " + std::to_string(res.options.seeds.size()) + " seeds per point, " +
            significant(res.options.cycles, 3) + " cycles";
  a.xlabel = "m_2 / m_1";
  a.ylabel = "R_{effective} (eq. R at the triangle-equivalent amplitude)";
  a.logy = true;
  for (int k = 0; k < 5; ++k) {
    PlotSeries s;
    s.title = kLabels[k];
    s.style = PlotStyle::kPoints;
    s.point = 5;
    s.color = kColours[k];
    for (const EdPhasePoint& p : res.points) {
      if (p.label != kLabels[k]) continue;
      s.x.push_back(p.mass_ratio);
      s.y.push_back(std::isfinite(p.R_effective) ? p.R_effective : p.R);
    }
    if (!s.x.empty()) a.series.push_back(s);
  }
  a.key = "outside right top";
  const PlotPanel b =
      mean_field_phase_panel(res.mean_field, "mean field phase1 (N_1 = 70, N_2 = 20)", true);
  f.panels = {a, b};
  return draw_figure_out(f, dir, "fig_ed_phase1");
}

std::string ed_phase_markdown(const EdPhaseResult& res) {
  std::ostringstream md;
  md << "## ed-phase1: the event-driven regime map (beyond the paper)\n\n";
  if (res.options.reuse.empty()) {
    md << res.points.size() << " points (" << res.runs << " runs of "
       << significant(res.options.cycles, 3) << " cycles, preset " << res.options.preset
       << " with m2 and Lx varied), " << significant(res.wall_seconds, 4) << " s wall.\n\n";
  } else {
    md << res.points.size() << " points of " << res.options.reuse.string()
       << " (an earlier run, redrawn; the mean field recomputed).\n\n";
  }
  md << "| m2/m1 \\ Lx/sigma (R caption / effective) |";
  for (double w : res.options.widths_sigma) md << " " << significant(w, 3) << " |";
  md << "\n| --- |";
  for (std::size_t k = 0; k < res.options.widths_sigma.size(); ++k) md << " --- |";
  md << "\n";
  for (double ratio : res.options.mass_ratios) {
    md << "| " << significant(ratio, 3) << " |";
    for (double w : res.options.widths_sigma) {
      for (const EdPhasePoint& p : res.points) {
        if (p.mass_ratio != ratio || p.width_sigma != w) continue;
        md << " " << p.label << " (" << significant(p.R, 3) << " / " << significant(p.R_effective, 3)
           << ") |";
      }
    }
    md << "\n";
  }
  // Where switching occurs, per mass ratio.
  md << "\nSwitching (majority of seeds) at: ";
  bool any = false;
  for (double ratio : res.options.mass_ratios) {
    std::string at;
    for (const EdPhasePoint& p : res.points)
      if (p.mass_ratio == ratio && p.label == "switching")
        at += (at.empty() ? "" : ", ") + significant(p.R, 3) + " (effective " +
              significant(p.R_effective, 3) + ")";
    if (!at.empty()) {
      md << (any ? "; " : "") << "m2/m1 = " << significant(ratio, 3) << ": R = " << at;
      any = true;
    }
  }
  if (!any) md << "no point";
  md << ".\n\n";
  if (!res.mean_field_error.empty()) md << "Mean-field phase1: error " << res.mean_field_error << "\n\n";
  return md.str();
}

}  // namespace gran
