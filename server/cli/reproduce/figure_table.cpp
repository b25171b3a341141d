// The figures of gransim reproduce: see server/cli/reproduce/figure_table.h.
#include "server/cli/reproduce/figure_table.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>
#include <stdexcept>
#include <utility>

#include "core/util/format.h"
#include "core/util/parallel.h"
#include "server/cli/reproduce/ed_phase.h"
#include "server/cli/reproduce/fidelity_study.h"
#include "server/cli/reproduce/reproduce_figures.h"
#include "server/cli/reproduce/reproduce_sweep.h"

namespace gran {

namespace {

const char* const kPanelLetters[] = {"A", "B", "C", "D"};

std::string heading(const FigureEntry& f) { return std::string(f.name) + " (" + f.caption + ")"; }

// ---------------------------------------------------------------- plans

void plan_panels(const FigureEntry& f, FigurePlan& p) {
  for (const char* letter : kPanelLetters) p.add_panel(f, std::string(f.panels) + "-" + letter);
}

void plan_snapshot(const FigureEntry& f, FigurePlan& p) {
  EdSpec s;
  s.figure = s.stem = s.preset = f.name;
  s.cycles = p.cycles(f);
  s.pngs = 4;
  p.add_ed(s);
}

void plan_distribu(const FigureEntry& f, FigurePlan& p) {
  EdSpec s;
  s.figure = s.stem = s.preset = f.name;
  s.cycles = p.cycles(f);
  s.distribu = true;
  p.add_ed(s);
  EdSpec ref = s;
  ref.stem = "distribu_reference";
  ref.distribu = false;
  ref.reference = true;
  // As long as distribu: its profiles high up are as well sampled.
  ref.cycles = s.cycles;
  p.add_ed(ref);
}

void plan_phase(const FigureEntry& f, FigurePlan& p) { p.phases.push_back(f.name); }

void plan_drive_variants(const FigureEntry& f, FigurePlan& p) {
  const std::vector<std::pair<std::string, std::vector<std::string>>> variants = {
      {"triangle", {"drive.waveform=triangle"}},  // the printed reading's wave
      {"sine", {"drive.waveform=sine"}},
      {"base-r0.8", {"restitution.base_law=constant", "restitution.base=0.8"}},
      {"base-alpha", {"restitution.base_law=velocity_dependent"}}};
  for (const char* panel : {"C", "D"}) {
    for (const auto& [tag, sets] : variants) {
      EdSpec s;
      s.figure = f.name;
      s.preset = std::string("panels4-") + panel;
      s.stem = std::string(f.name) + "_" + panel + "_" + tag;
      s.sets = sets;
      for (const std::string& x : sets) s.variant += (s.variant.empty() ? "" : ", ") + x;
      s.cycles = p.cycles(f);
      p.ed.push_back(s);  // one seed: a variant is not a paper panel
    }
  }
}

// ------------------------------------------------------- extra work

/// --laws and --waveforms pick among the study's families.
std::vector<StudyFamily> chosen_families(const std::vector<StudyFamily>& all,
                                         const ReproduceOptions& opt) {
  auto check = [&](const char* flag, const std::vector<std::string>& names, auto name_of) {
    std::vector<std::string> allowed;
    for (const StudyFamily& f : all)
      if (std::find(allowed.begin(), allowed.end(), name_of(f)) == allowed.end())
        allowed.push_back(name_of(f));
    for (const std::string& name : names) {
      if (std::find(allowed.begin(), allowed.end(), name) != allowed.end()) continue;
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw std::invalid_argument(std::string(flag) + " = " + name + ": allowed " + list);
    }
  };
  auto law_of = [](const StudyFamily& f) { return std::string(to_string(f.law)); };
  auto wave_of = [](const StudyFamily& f) { return std::string(to_string(f.waveform)); };
  check("--laws", opt.study_laws, law_of);
  check("--waveforms", opt.study_waveforms, wave_of);
  auto picked = [](const std::vector<std::string>& names, const std::string& name) {
    return names.empty() || std::find(names.begin(), names.end(), name) != names.end();
  };
  std::vector<StudyFamily> kept;
  for (const StudyFamily& f : all)
    if (picked(opt.study_laws, law_of(f)) && picked(opt.study_waveforms, wave_of(f)))
      kept.push_back(f);
  return kept;
}

void run_fidelity(const FigureEntry& f, FigureContext& c) {
  const ReproduceOptions& opt = c.options;
  FidelityStudyOptions& so = c.results.study_options;
  so.out = opt.out;
  so.presets_dir = opt.presets_dir;
  so.jobs = c.jobs;
  so.progress = opt.progress;
  if (opt.cycles) {
    so.panel_cycles = so.calibration_cycles = *opt.cycles;
    so.snapshot_cycles = std::max(1000.0, *opt.cycles / 5.0);
    so.distribu_cycles = 3.0 * *opt.cycles;
  }
  so.families = chosen_families(so.families, opt);
  if (opt.study_no_scan) so.scan_scales.clear();
  if (!opt.study_scales.empty()) so.scan_scales = opt.study_scales;
  if (!opt.seeds.empty()) so.scan_seeds = opt.seeds;
  if (!opt.study_calibration_seeds.empty()) so.calibration_seeds = opt.study_calibration_seeds;
  if (!opt.study_validation_seeds.empty()) so.validation_seeds = opt.study_validation_seeds;
  c.results.study = run_fidelity_study(so);
  if (reproduce_writes_files())
    c.results.drawn[f.name] = figure_fidelity_study(*c.results.study, opt.out);
}

void run_ed_phase1(const FigureEntry& f, FigureContext& c) {
  const ReproduceOptions& opt = c.options;
  EdPhaseOptions eo;
  eo.out = opt.out;
  eo.presets_dir = opt.presets_dir;
  eo.jobs = c.jobs;
  eo.progress = opt.progress;
  if (opt.cycles) eo.cycles = *opt.cycles;
  if (!opt.seeds.empty()) eo.seeds = opt.seeds;
  eo.reuse = opt.study_merge;  // --merge: redraw an earlier run's points
  c.results.ed_phase = run_ed_phase(eo);
  if (reproduce_writes_files()) c.results.drawn[f.name] = figure_ed_phase(*c.results.ed_phase, opt.out);
}

/// Mean-field points at the event-driven runs' effective R (R_MF = R at the
/// drive as it acts; same mass ratio), and regime_axis.csv of both.
void run_regime_axis(const FigureEntry& f, FigureContext& c) {
  ReproductionResults& res = c.results;
  std::vector<MfSpec> specs;
  std::set<std::string> seen;
  for (const EdResult& r : res.ed) {
    if (!std::isfinite(r.R_effective) || r.spec.reference || r.config.species.size() != 2) continue;
    const double ratio = r.config.species[1].mass / r.config.species[0].mass;
    const std::string key = significant(r.R_effective, 4) + "/" + significant(ratio, 3);
    if (!seen.insert(key).second) continue;
    MfSpec s;
    s.figure = f.name;
    s.stem = "axis";
    s.preset = "mft_solut-B";
    // The mean-field convention's counts (mft_solut: 70/20), the run's mass ratio.
    s.sets = {"R_MF=" + significant(r.R_effective, 6), "species.1.mass=" + significant(ratio, 6)};
    s.variant = "m2/m1 = " + significant(ratio, 3);
    s.R = r.R_effective;
    s.mass_ratio = ratio;
    s.write_series = false;
    specs.push_back(s);
  }
  res.axis_mf.resize(specs.size());
  parallel_for(specs.size(), c.jobs,
               [&](std::size_t k) { res.axis_mf[k] = run_mf(specs[k], c.store, c.options); });
  std::vector<std::vector<double>> rows;
  auto code = [](const std::string& s) {
    return s == "symmetric"     ? 0.0
           : s == "bistable"    ? 1.0
           : s == "oscillating" ? 2.0
           : s == "asymmetric"  ? 3.0
                                : kReproNaN;
  };
  for (const EdResult& r : res.ed) {
    if (!r.regime_ok || r.config.species.size() != 2) continue;
    const double ratio = r.config.species[1].mass / r.config.species[0].mass;
    rows.push_back({0.0, r.R_effective, ratio, code(to_string(r.regime.regime)), r.regime.confidence});
  }
  for (const MfResult& m : res.axis_mf) {
    if (!m.error.empty()) continue;
    rows.push_back({1.0, m.R_MF, m.spec.mass_ratio, code(m.regime), m.converged ? 1.0 : 0.5});
  }
  repro_write_csv(c.options.out / "regime_axis.csv",
                  "model_0ed_1mf,R_effective_or_R_MF,m2_m1,regime_0sym_1bist_2osc_3asym,confidence",
                  rows);
}

// ---------------------------------------------------------------- draws

void draw_panels(const FigureEntry& f, ReproductionResults& res, const ReproduceOptions& opt) {
  std::vector<const EdResult*> runs;
  for (const char* letter : kPanelLetters) {
    const std::string stem = std::string(f.panels) + "-" + letter;
    for (const EdResult& r : res.ed)
      if (r.spec.figure == f.name && r.spec.stem == stem) runs.push_back(&r);
  }
  res.drawn[f.name] =
      figure_occupation(std::string("fig_") + f.name, std::string(f.name) + ": " + f.caption, runs, opt.out);
}

void draw_snapshot(const FigureEntry& f, ReproductionResults& res, const ReproduceOptions& opt) {
  for (const EdResult& r : res.ed)
    if (r.spec.stem == f.name)
      res.drawn[f.name] = figure_occupation(std::string("fig_") + f.name,
                                            std::string(f.name) + ": " + f.caption, {&r}, opt.out);
}

void draw_distribu(const FigureEntry& f, ReproductionResults& res, const ReproduceOptions& opt) {
  const EdResult* run = nullptr;
  const EdResult* ref = nullptr;
  for (const EdResult& r : res.ed) {
    if (r.spec.stem == f.name) run = &r;
    if (r.spec.stem == "distribu_reference") ref = &r;
  }
  if (run == nullptr) return;
  res.drawn[f.name] = figure_distribu(*run, opt.out);
  res.drawn["residence"] = figure_residence(*run, opt.out);
  res.drawn["velocities"] = figure_velocities(*run, opt.out);
  res.drawn["profiles"] = figure_profiles(*run, ref, opt.out);
  res.drawn["deltaE"] = figure_energy(*run, opt.out);
}

void draw_mean_field(const FigureEntry& f, ReproductionResults& res, const ReproduceOptions& opt) {
  std::vector<const MfResult*> m;
  for (const MfResult& x : res.mf)
    if (x.spec.figure == f.name) m.push_back(&x);
  res.drawn[f.name] = figure_mean_field(m, opt.out);
}

void draw_phase(const FigureEntry& f, ReproductionResults& res, const ReproduceOptions& opt) {
  for (const PhaseResult& p : res.phases)
    if (p.name == f.name) res.drawn[p.name] = figure_phase(p, opt.out);
}

// -------------------------------------------------------------- reports

void report_runs(const FigureEntry& f, std::ostringstream& md, const ReproductionResults& res) {
  report_ed_figure(md, res, f.name, heading(f));
}
void report_distribu_entry(const FigureEntry&, std::ostringstream& md, const ReproductionResults& res) {
  report_distribu(md, res);
}
void report_fidelity(const FigureEntry&, std::ostringstream& md, const ReproductionResults& res) {
  report_fidelity_study(md, res);
}
void report_ed_phase1(const FigureEntry&, std::ostringstream& md, const ReproductionResults& res) {
  report_ed_phase(md, res);
}
void report_mean_field_entry(const FigureEntry& f, std::ostringstream& md,
                             const ReproductionResults& res) {
  report_mean_field(md, res, f.name, heading(f));
}
void report_phase_entry(const FigureEntry& f, std::ostringstream& md, const ReproductionResults& res) {
  report_phase(md, res, f.name);
}
void report_axis(const FigureEntry&, std::ostringstream& md, const ReproductionResults& res) {
  report_regime_axis(md, res);
}

using S = FigureStage;

// panels4, panels4-freq, panels4dp: at the default drive a switching
// population stays ~1e4 cycles on a side (distribu's mean residence time),
// so a panel shows several switches, or a lock "longer than the run", only
// over ~1e5 cycles.
constexpr double kPanelCycles = 100000.0;

const FigureEntry kFigures[] = {
    {.name = "snapshot", .in_all = true, .cycles = 20000.0, .caption = "Lx = 34 sigma",
     .plan = plan_snapshot, .draw = draw_snapshot, .report = report_runs},
    {.name = "panels4", .in_all = true, .cycles = kPanelCycles, .panels = "panels4",
     .caption = "m2/m1 = 8, nu = 47 Hz; Lx = 160, 120, 80, 62 sigma", .plan = plan_panels,
     .draw = draw_panels, .report = report_runs},
    {.name = "panels4-freq", .in_all = true, .cycles = kPanelCycles, .panels = "panels4-freq",
     .caption = "Lx = 68 sigma; nu = 37, 47, 50, 52 Hz", .plan = plan_panels,
     .draw = draw_panels, .report = report_runs},
    {.name = "panels4dp", .in_all = true, .cycles = kPanelCycles, .panels = "panels4dp",
     .caption = "m2/m1 = 2; Lx = 240, 220, 200, 160 sigma", .plan = plan_panels,
     .draw = draw_panels, .report = report_runs},
    {.name = "distribu", .in_all = true, .cycles = 300000.0,
     .caption = "residence times, spectra, velocity distributions, profiles, dK",
     .plan = plan_distribu, .draw = draw_distribu, .report = report_distribu_entry},
    {.name = "mft_solut", .in_all = true, .mean_field = true, .panels = "mft_solut",
     .caption = "mean field, m2/m1 = 8, N1/N2 = 70/20", .plan = plan_panels,
     .draw = draw_mean_field, .report = report_mean_field_entry},
    {.name = "phase1", .in_all = true, .mean_field = true,
     .caption = "mean field, R against m2/m1", .plan = plan_phase, .draw = draw_phase,
     .report = report_phase_entry},
    {.name = "phase2", .in_all = true, .mean_field = true, .caption = "mean field, R against N2/N",
     .plan = plan_phase, .draw = draw_phase, .report = report_phase_entry},
    {.name = "drive-variants", .in_all = true, .cycles = 10000.0,
     .caption = "not in the paper: waveform and a dissipative base", .plan = plan_drive_variants,
     .report = report_runs},
    {.name = "regime-axis", .in_all = true,
     .stage = S::kAfter, .caption = "event-driven and mean-field regimes on one R axis",
     .run = run_regime_axis, .report = report_axis},
    {.name = "fidelity-study", .under_mpi = true,
     .stage = S::kFirst, .caption = "calibration on figpdv, validation on held-out seeds",
     .run = run_fidelity, .report = report_fidelity},
    {.name = "ed-phase1", .under_mpi = true,
     .stage = S::kAfter, .caption = "the event-driven regime map beside phase1",
     .run = run_ed_phase1, .report = report_ed_phase1},
};

}  // namespace

std::span<const FigureEntry> figure_table() { return kFigures; }

const FigureEntry* find_figure(std::string_view name) {
  for (const FigureEntry& f : kFigures)
    if (name == f.name) return &f;
  return nullptr;
}

const FigureEntry* figure_of_panel(std::string_view preset) {
  for (const FigureEntry& f : kFigures) {
    if (f.panels == nullptr) continue;
    const std::string_view p = f.panels;
    if (preset.size() == p.size() + 2 && preset.substr(0, p.size()) == p &&
        preset[p.size()] == '-' && preset.back() >= 'A' && preset.back() <= 'D')
      return &f;
  }
  return nullptr;
}

double FigurePlan::cycles(const FigureEntry& figure) const {
  return options.cycles ? *options.cycles : figure.cycles;
}

void FigurePlan::add_ed(const EdSpec& s) {
  if (options.seeds.empty()) {
    ed.push_back(s);
    return;
  }
  for (std::size_t k = 0; k < options.seeds.size(); ++k) {
    EdSpec t = s;
    t.sets.insert(t.sets.begin(), "seed=" + std::to_string(options.seeds[k]));
    if (k > 0) {
      t.stem += "_seed" + std::to_string(options.seeds[k]);
      t.pngs = 1;
    }
    ed.push_back(t);
  }
}

void FigurePlan::add_panel(const FigureEntry& figure, const std::string& preset) {
  if (figure.mean_field) {
    MfSpec m;
    m.figure = figure.name;
    m.stem = m.preset = preset;
    mf.push_back(m);
    return;
  }
  EdSpec s;
  s.figure = figure.name;
  s.stem = s.preset = preset;
  s.cycles = cycles(figure);
  add_ed(s);
}

}  // namespace gran
