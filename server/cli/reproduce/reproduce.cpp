// gransim reproduce: see server/cli/reproduce/reproduce.h. This file is the catalogue and
// the scheduling; the runners, figures and report live beside it
// (server/cli/reproduce/reproduce_runs.h, reproduce_figures.h, reproduce_report.h).
#include "server/cli/reproduce/reproduce.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <mutex>
#include <set>
#include <stdexcept>

#include "core/util/format.h"
#include "core/util/parallel.h"
#include "server/cli/reproduce/fidelity_study.h"
#include "server/cli/reproduce/reproduce_claims.h"
#include "server/cli/reproduce/ed_phase.h"
#include "server/cli/reproduce/reproduce_figures.h"
#include "server/cli/reproduce/reproduce_report.h"
#include "server/cli/reproduce/reproduce_runs.h"
#include "server/cli/reproduce/reproduce_sweep.h"
#include "server/cli/sweep_mpi.h"
#include "server/io/config_json.h"

namespace gran {

namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kPanels = {"A", "B", "C", "D"};

/// The figure a panel preset belongs to ("panels4-freq-C" -> "panels4-freq").
std::string figure_of_panel(const std::string& name) {
  for (const char* f : {"panels4-freq", "panels4dp", "panels4", "mft_solut"}) {
    const std::string p = std::string(f) + "-";
    if (name.size() == p.size() + 1 && name.compare(0, p.size(), p) == 0 && name.back() >= 'A' &&
        name.back() <= 'D')
      return f;
  }
  return "";
}

void run_pool(std::vector<std::function<void()>>& tasks, int jobs) {
  parallel_for(tasks.size(), jobs, [&](std::size_t k) { tasks[k](); });
}

std::string run_line(const EdResult& r) {
  return significant(r.cycles_done, 6) + " cycles, seed " + std::to_string(r.seed) + ", " +
         significant(static_cast<double>(r.events), 3) + " events, " + significant(r.wall, 3) + " s";
}

// The scorecard's input from the paper panels of this reproduction (every
// seed run), when every panel it judges and distribu are there.
std::optional<ScorecardInput> scorecard_input_of(const std::vector<EdResult>& ed) {
  ScorecardInput in;
  std::vector<DistribuRunParts> parts;
  std::vector<const ProfileRecord*> refs;
  double h = 0.0, m1 = 0.0, m2 = 0.0, r = 0.0;
  for (const EdResult& e : ed) {
    if (!e.spec.variant.empty()) continue;
    if (e.spec.reference) {
      if (e.error.empty()) refs.push_back(&e.reference_profiles);
      continue;
    }
    if (e.has_distribu) {
      parts.push_back({&e.distribu.record, &e.distribu.intervals, &e.distribu.com});
      h = e.config.barrier.height;
      m1 = e.config.species[0].mass;
      m2 = e.config.species[1].mass;
      r = e.config.restitution.r;
      continue;
    }
    if (e.features_ok) in.panels[e.spec.preset].push_back(e.features);
  }
  pool_distribu(in, parts, refs, h, m1, m2, r);
  for (const PanelClaim& c : panel_claims())
    if (!in.panels.count(c.preset)) return std::nullopt;
  if (!in.has_distribu) return std::nullopt;
  return in;
}

}  // namespace

std::vector<std::string> reproduce_all_figures() {
  return {"snapshot", "panels4", "panels4-freq", "panels4dp",      "distribu",
          "mft_solut", "phase1",  "phase2",       "drive-variants", "regime-axis"};
}

std::vector<std::string> reproduce_extra_figures() { return {"fidelity-study", "ed-phase1"}; }

double default_cycles(const std::string& figure) {
  if (figure == "distribu") return 300000.0;
  if (figure == "drive-variants") return 10000.0;
  if (figure == "snapshot") return 20000.0;
  // panels4, panels4-freq, panels4dp: at the default drive a switching
  // population stays ~1e4 cycles on a side (distribu's mean residence time),
  // so a panel shows several switches, or a lock "longer than the run", only
  // over ~1e5 cycles.
  return 100000.0;
}

ReproduceSummary run_reproduction(const ReproduceOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  if (opt.out.empty()) throw std::invalid_argument("--out: an output directory is required");
  if (opt.drive_scale && !(*opt.drive_scale > 0.0 && *opt.drive_scale <= 10.0))
    throw std::invalid_argument("--drive-scale = " + shortest(*opt.drive_scale) +
                                ": allowed a number in (0, 10]");
  if (BaseLaw law; !opt.base_law.empty() && !from_string(opt.base_law, law)) {
    std::string allowed;
    for (const Named<BaseLaw>& n : kBaseLawNames) allowed += (allowed.empty() ? "" : ", ") + std::string(n.name);
    throw std::invalid_argument("--base-law = " + opt.base_law + ": allowed " + allowed);
  }
  if (opt.cycles && !(*opt.cycles > 0.0))
    throw std::invalid_argument("--cycles = " + shortest(*opt.cycles) + ": allowed > 0");
  if (!(opt.window_cycles > 0.0))
    throw std::invalid_argument("window_cycles = " + shortest(opt.window_cycles) + ": allowed > 0");
  std::vector<std::string> all = reproduce_all_figures();
  for (const std::string& e : reproduce_extra_figures()) all.push_back(e);
  // Resolve the figure list: figures, or single panels.
  ReproductionResults res;
  std::vector<std::string>& figures = res.figures;
  std::vector<std::string>& single_panels = res.single_panels;
  for (const std::string& f : opt.figures) {
    if (std::find(all.begin(), all.end(), f) != all.end()) {
      if (std::find(figures.begin(), figures.end(), f) == figures.end()) figures.push_back(f);
    } else if (!figure_of_panel(f).empty()) {
      single_panels.push_back(f);
    } else {
      std::string list;
      for (const std::string& a : all) list += (list.empty() ? "" : ", ") + a;
      throw std::invalid_argument("--figure = '" + f + "': allowed " + list +
                                  ", or a panel such as panels4-C or mft_solut-B");
    }
  }
  if (figures.empty() && single_panels.empty())
    throw std::invalid_argument("no figure chosen: give --figure NAME or --all");
  std::sort(figures.begin(), figures.end(), [&](const std::string& a, const std::string& b) {
    return std::find(all.begin(), all.end(), a) < std::find(all.begin(), all.end(), b);
  });
  auto wants = [&](const std::string& f) {
    return std::find(figures.begin(), figures.end(), f) != figures.end();
  };
  // Under mpirun only the figures made of sweeps run (their runs go over
  // the ranks, server/cli/reproduce/reproduce_sweep.h); the others would run
  // on every rank at once.
  if (mpi_launched()) {
    for (const std::string& f : figures)
      if (f != "fidelity-study" && f != "ed-phase1")
        throw std::invalid_argument("--figure = " + f + ": under mpirun gransim reproduce runs "
                                    "fidelity-study and ed-phase1 (their runs are sweeps); run " +
                                    f + " without mpirun");
    if (!single_panels.empty())
      throw std::invalid_argument("--figure = " + single_panels.front() +
                                  ": under mpirun allowed fidelity-study, ed-phase1");
  }
  fs::create_directories(opt.out);
  const PresetStore store(opt.presets_dir.empty() ? default_presets_dir() : opt.presets_dir);
  const int jobs = thread_count(opt.jobs);
  res.jobs = jobs;
  res.seeds = opt.seeds;
  std::mutex log_mu;
  auto log = [&](const std::string& s) {
    if (!opt.progress) return;
    std::lock_guard<std::mutex> lock(log_mu);
    const double w = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "gransim reproduce: [%7.1f s] %s\n", w, s.c_str());
  };

  // The fidelity study runs first, alone: it uses every job itself.
  if (wants("fidelity-study")) {
    FidelityStudyOptions& so = res.study_options;
    so.out = opt.out;
    so.presets_dir = opt.presets_dir;
    so.jobs = jobs;
    so.progress = opt.progress;
    if (opt.cycles) {
      so.panel_cycles = so.calibration_cycles = *opt.cycles;
      so.snapshot_cycles = std::max(1000.0, *opt.cycles / 5.0);
      so.distribu_cycles = 3.0 * *opt.cycles;
    }
    // --laws and --waveforms pick among the study's families.
    auto check_names = [&](const char* flag, const std::vector<std::string>& names, auto name_of) {
      std::vector<std::string> allowed;
      for (const StudyFamily& f : so.families)
        if (std::find(allowed.begin(), allowed.end(), name_of(f)) == allowed.end())
          allowed.push_back(name_of(f));
      for (const std::string& name : names) {
        if (std::find(allowed.begin(), allowed.end(), name) != allowed.end()) continue;
        std::string list;
        for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
        throw std::invalid_argument(std::string(flag) + " = " + name + ": allowed " + list);
      }
    };
    check_names("--laws", opt.study_laws, [](const StudyFamily& f) { return std::string(to_string(f.law)); });
    check_names("--waveforms", opt.study_waveforms,
                [](const StudyFamily& f) { return std::string(to_string(f.waveform)); });
    std::vector<StudyFamily> kept;
    for (const StudyFamily& f : so.families) {
      const bool law = opt.study_laws.empty() ||
                       std::find(opt.study_laws.begin(), opt.study_laws.end(), to_string(f.law)) !=
                           opt.study_laws.end();
      const bool wave = opt.study_waveforms.empty() ||
                        std::find(opt.study_waveforms.begin(), opt.study_waveforms.end(),
                                  to_string(f.waveform)) != opt.study_waveforms.end();
      if (law && wave) kept.push_back(f);
    }
    so.families = kept;
    if (opt.study_no_scan) so.scan_scales.clear();
    if (!opt.study_scales.empty()) so.scan_scales = opt.study_scales;
    if (!opt.seeds.empty()) so.scan_seeds = opt.seeds;
    if (!opt.study_calibration_seeds.empty()) so.calibration_seeds = opt.study_calibration_seeds;
    if (!opt.study_validation_seeds.empty()) so.validation_seeds = opt.study_validation_seeds;
    res.study = run_fidelity_study(so);
    if (reproduce_writes_files())
      res.drawn["fidelity-study"] = figure_fidelity_study(*res.study, opt.out);
  }

  // Specs.
  std::vector<EdSpec> ed;
  std::vector<MfSpec> mf;
  auto cyc = [&](const std::string& fig) { return opt.cycles ? *opt.cycles : default_cycles(fig); };
  // A paper panel: once per seed of --seeds (the first keeps the plain stem).
  auto add_ed = [&](const EdSpec& s) {
    if (opt.seeds.empty()) {
      ed.push_back(s);
      return;
    }
    for (std::size_t k = 0; k < opt.seeds.size(); ++k) {
      EdSpec t = s;
      t.sets.insert(t.sets.begin(), "seed=" + std::to_string(opt.seeds[k]));
      if (k > 0) {
        t.stem += "_seed" + std::to_string(opt.seeds[k]);
        t.pngs = 1;
      }
      ed.push_back(t);
    }
  };
  auto add_panel = [&](const std::string& preset) {
    const std::string fig = figure_of_panel(preset);
    if (fig == "mft_solut") {
      MfSpec m;
      m.figure = fig;
      m.stem = m.preset = preset;
      mf.push_back(m);
    } else {
      EdSpec s;
      s.figure = fig;
      s.stem = s.preset = preset;
      s.cycles = cyc(fig);
      add_ed(s);
    }
  };
  for (const std::string& p : single_panels) add_panel(p);
  for (const std::string& f : figures) {
    if (f == "panels4" || f == "panels4-freq" || f == "panels4dp" || f == "mft_solut") {
      for (const std::string& p : kPanels) add_panel(f + "-" + p);
    } else if (f == "snapshot") {
      EdSpec s;
      s.figure = s.stem = s.preset = f;
      s.cycles = cyc(f);
      s.pngs = 4;
      add_ed(s);
    } else if (f == "distribu") {
      EdSpec s;
      s.figure = s.stem = s.preset = f;
      s.cycles = cyc(f);
      s.distribu = true;
      add_ed(s);
      EdSpec ref = s;
      ref.stem = "distribu_reference";
      ref.distribu = false;
      ref.reference = true;
      // As long as distribu: its profiles high up are as well sampled.
      ref.cycles = s.cycles;
      add_ed(ref);
    } else if (f == "drive-variants") {
      for (const std::string p : {"C", "D"}) {
        for (const auto& [tag, sets] : std::vector<std::pair<std::string, std::vector<std::string>>>{
                 {"triangle", {"drive.waveform=triangle"}},  // the printed reading's wave
                 {"sine", {"drive.waveform=sine"}},
                 {"base-r0.8", {"restitution.base_law=constant", "restitution.base=0.8"}},
                 {"base-alpha", {"restitution.base_law=velocity_dependent"}}}) {
          EdSpec s;
          s.figure = f;
          s.preset = "panels4-" + p;
          s.stem = "drive-variants_" + p + "_" + tag;
          s.sets = sets;
          for (const std::string& x : sets) s.variant += (s.variant.empty() ? "" : ", ") + x;
          s.cycles = cyc(f);
          ed.push_back(s);
        }
      }
    }
  }
  // Longest first: distribu, then the rest in order.
  std::stable_sort(ed.begin(), ed.end(), [](const EdSpec& a, const EdSpec& b) {
    return a.cycles * (a.distribu ? 2 : 1) > b.cycles * (b.distribu ? 2 : 1);
  });

  res.ed.resize(ed.size());
  res.mf.resize(mf.size());
  std::vector<std::string> phases;
  for (const std::string& f : figures)
    if (f == "phase1" || f == "phase2") phases.push_back(f);
  res.phases.resize(phases.size());
  std::vector<std::function<void()>> tasks;
  for (std::size_t k = 0; k < ed.size(); ++k) {
    tasks.push_back([&, k] {
      res.ed[k] = run_ed(ed[k], store, opt);
      const EdResult& r = res.ed[k];
      log(ed[k].stem + ": " + (r.regime_ok ? to_string(r.regime.regime) : "no label") + ", " +
          run_line(r) + (r.error.empty() ? "" : " ERROR " + r.error));
    });
  }
  for (std::size_t k = 0; k < phases.size(); ++k) {
    tasks.push_back([&, k] {
      res.phases[k] = run_phase(phases[k], store, opt, 1);
      log(phases[k] + ": " + std::to_string(res.phases[k].runs) + " runs, " +
          significant(res.phases[k].wall) + " s" +
          (res.phases[k].error.empty() ? "" : " ERROR " + res.phases[k].error));
    });
  }
  for (std::size_t k = 0; k < mf.size(); ++k) {
    tasks.push_back([&, k] {
      res.mf[k] = run_mf(mf[k], store, opt);
      log(mf[k].stem + ": " + res.mf[k].regime +
          (res.mf[k].error.empty() ? "" : " ERROR " + res.mf[k].error));
    });
  }
  run_pool(tasks, jobs);

  // Regime axis: mean-field points at the event-driven runs' effective R
  // (R_MF = R at the drive as it acts; same mass ratio).
  if (wants("regime-axis")) {
    std::vector<MfSpec> specs;
    std::set<std::string> seen;
    for (const EdResult& r : res.ed) {
      if (!std::isfinite(r.R_effective) || r.spec.reference || r.config.species.size() != 2) continue;
      const double ratio = r.config.species[1].mass / r.config.species[0].mass;
      const std::string key = significant(r.R_effective, 4) + "/" + significant(ratio, 3);
      if (!seen.insert(key).second) continue;
      MfSpec s;
      s.figure = "regime-axis";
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
    std::vector<std::function<void()>> t2;
    for (std::size_t k = 0; k < specs.size(); ++k)
      t2.push_back([&, k] { res.axis_mf[k] = run_mf(specs[k], store, opt); });
    run_pool(t2, jobs);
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
    repro_write_csv(opt.out / "regime_axis.csv",
                    "model_0ed_1mf,R_effective_or_R_MF,m2_m1,regime_0sym_1bist_2osc_3asym,confidence",
                    rows);
  }

  // The event-driven regime map beside the mean-field phase1 (not in --all).
  if (wants("ed-phase1")) {
    EdPhaseOptions eo;
    eo.out = opt.out;
    eo.presets_dir = opt.presets_dir;
    eo.jobs = jobs;
    eo.progress = opt.progress;
    if (opt.cycles) eo.cycles = *opt.cycles;
    if (!opt.seeds.empty()) eo.seeds = opt.seeds;
    eo.reuse = opt.study_merge;  // --merge: redraw an earlier run's points
    const EdPhaseResult ep = run_ed_phase(eo);
    if (reproduce_writes_files()) res.drawn["ed-phase1"] = figure_ed_phase(ep, opt.out);
    res.ed_phase = ep;
  }
  // The other ranks of an MPI job ran points; rank 0 writes the report.
  if (!reproduce_writes_files()) return res.summary;

  // Figures.
  auto runs_of = [&](const std::string& fig) {
    std::vector<const EdResult*> out;
    for (const std::string& p : kPanels) {
      for (const EdResult& r : res.ed)
        if (r.spec.figure == fig && r.spec.stem == fig + "-" + p) out.push_back(&r);
    }
    return out;
  };
  for (const std::string& f : {std::string("panels4"), std::string("panels4-freq"),
                               std::string("panels4dp")}) {
    if (!wants(f)) continue;
    const std::string title =
        f == "panels4"        ? "panels4: m_2/m_1 = 8, nu = 47 Hz; L_x = 160, 120, 80, 62 sigma"
        : f == "panels4-freq" ? "panels4-freq: L_x = 68 sigma; nu = 37, 47, 50, 52 Hz"
                              : "panels4dp: m_2/m_1 = 2; L_x = 240, 220, 200, 160 sigma";
    res.drawn[f] = figure_occupation("fig_" + f, title, runs_of(f), opt.out);
  }
  for (const EdResult& r : res.ed) {
    if (r.spec.stem == "snapshot")
      res.drawn["snapshot"] = figure_occupation("fig_snapshot", "snapshot: L_x = 34 sigma", {&r}, opt.out);
    if (r.spec.stem == "distribu") {
      const EdResult* ref = nullptr;
      for (const EdResult& q : res.ed)
        if (q.spec.stem == "distribu_reference") ref = &q;
      res.drawn["distribu"] = figure_distribu(r, opt.out);
      res.drawn["residence"] = figure_residence(r, opt.out);
      res.drawn["velocities"] = figure_velocities(r, opt.out);
      res.drawn["profiles"] = figure_profiles(r, ref, opt.out);
      res.drawn["deltaE"] = figure_energy(r, opt.out);
    }
  }
  if (wants("mft_solut")) {
    std::vector<const MfResult*> m;
    for (const MfResult& x : res.mf)
      if (x.spec.figure == "mft_solut") m.push_back(&x);
    res.drawn["mft_solut"] = figure_mean_field(m, opt.out);
  }
  for (const PhaseResult& p : res.phases) res.drawn[p.name] = figure_phase(p, opt.out);

  const std::optional<ScorecardInput> card = scorecard_input_of(res.ed);
  if (card) res.scorecard = score(*card);
  if (opt.write_claims) {
    if (!card) {
      throw std::invalid_argument("--write-claims: the scorecard needs every paper panel and "
                                  "distribu; run --all");
    }
    ClaimsSource source;
    source.command = opt.command_line;
    const fs::path presets = opt.presets_dir.empty() ? default_presets_dir() : opt.presets_dir;
    source.commit = source_commit(presets);
    source.seeds = opt.seeds;
    for (const EdResult& r : res.ed) {
      if (r.spec.variant.empty() && !r.spec.reference && r.error.empty())
        source.drives[r.spec.preset] = drive_json(r.config);
    }
    std::map<std::string, nlohmann::ordered_json> claims = preset_claims(*card, *res.scorecard);
    add_mean_field_claims(claims, res.mf, res.phases);
    write_claims(claims, source, presets, opt.out);
  }

  ReproduceSummary& sum = res.summary;
  for (const EdResult& r : res.ed) {
    sum.ed_cycles += r.cycles_done;
    sum.ed_events += r.events;
    sum.ed_cpu_seconds += r.wall;
    ++sum.runs;
    if (!r.error.empty()) ++sum.failed;
  }
  for (const MfResult& m : res.mf) {
    ++sum.runs;
    if (!m.error.empty()) ++sum.failed;
  }
  for (const PhaseResult& p : res.phases) {
    ++sum.runs;
    if (!p.error.empty()) ++sum.failed;
  }
  if (res.study) sum.runs += res.study->runs;
  if (res.ed_phase) sum.runs += res.ed_phase->runs;
  sum.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  sum.report = opt.out / "report.md";
  for (const auto& [key, out] : res.drawn)
    if (!out.why.empty()) sum.figure_warnings.push_back(key + ": " + out.why);
  repro_write_text(sum.report, reproduction_markdown(res, opt));
  return sum;
}

}  // namespace gran
