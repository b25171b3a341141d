// gransim reproduce: see server/cli/reproduce/reproduce.h. This file resolves the
// figures asked for, plans and runs their runs, draws them and writes the
// report, all by iterating the figure table (server/cli/reproduce/figure_table.h);
// the runners, figures and report live beside it (reproduce_runs.h,
// reproduce_figures.h, reproduce_report.h).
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
#include "server/cli/reproduce/figure_table.h"
#include "server/cli/reproduce/reproduce_claims.h"
#include "server/cli/reproduce/reproduce_figures.h"
#include "server/cli/reproduce/reproduce_report.h"
#include "server/cli/reproduce/reproduce_runs.h"
#include "server/cli/reproduce/reproduce_sweep.h"
#include "server/cli/sweep_mpi.h"
#include "server/io/config_json.h"

namespace gran {

namespace {

namespace fs = std::filesystem;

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

/// The options a reproduction checks before it runs anything.
void check_options(const ReproduceOptions& opt) {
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
}

/// Resolve: the figures asked for (in table order) and the single panels.
void resolve_figures(const ReproduceOptions& opt, ReproductionResults& res) {
  std::vector<std::string>& figures = res.figures;
  for (const std::string& f : opt.figures) {
    if (find_figure(f) != nullptr) {
      if (std::find(figures.begin(), figures.end(), f) == figures.end()) figures.push_back(f);
    } else if (figure_of_panel(f) != nullptr) {
      res.single_panels.push_back(f);
    } else {
      std::string list;
      for (const FigureEntry& e : figure_table()) list += (list.empty() ? "" : ", ") + std::string(e.name);
      throw std::invalid_argument("--figure = '" + f + "': allowed " + list +
                                  ", or a panel such as panels4-C or mft_solut-B");
    }
  }
  if (figures.empty() && res.single_panels.empty())
    throw std::invalid_argument("no figure chosen: give --figure NAME or --all");
  const auto rank = [](const std::string& name) { return find_figure(name) - figure_table().data(); };
  std::sort(figures.begin(), figures.end(),
            [&](const std::string& a, const std::string& b) { return rank(a) < rank(b); });
  // Under mpirun only the figures made of sweeps run (their runs go over
  // the ranks, server/cli/reproduce/reproduce_sweep.h); the others would run
  // on every rank at once.
  if (!mpi_launched()) return;
  std::string allowed;
  for (const FigureEntry& e : figure_table())
    if (e.under_mpi) allowed += (allowed.empty() ? "" : ", ") + std::string(e.name);
  for (const std::string& f : figures)
    if (!find_figure(f)->under_mpi)
      throw std::invalid_argument("--figure = " + f + ": under mpirun gransim reproduce runs " +
                                  allowed + " (their runs are sweeps); run " + f + " without mpirun");
  if (!res.single_panels.empty())
    throw std::invalid_argument("--figure = " + res.single_panels.front() + ": under mpirun allowed " +
                                allowed);
}

/// Run: the pooled runs of every figure's plan, on `jobs` threads.
void run_pooled(const ReproduceOptions& opt, const PresetStore& store, int jobs,
                const std::function<void(const std::string&)>& log, ReproductionResults& res) {
  std::vector<EdSpec> ed;
  std::vector<MfSpec> mf;
  std::vector<std::string> phases;
  FigurePlan plan{opt, ed, mf, phases};
  for (const std::string& p : res.single_panels) plan.add_panel(*figure_of_panel(p), p);
  for (const std::string& f : res.figures) {
    const FigureEntry& e = *find_figure(f);
    if (e.plan != nullptr) e.plan(e, plan);
  }
  // Longest first: distribu, then the rest in order.
  std::stable_sort(ed.begin(), ed.end(), [](const EdSpec& a, const EdSpec& b) {
    return a.cycles * (a.distribu ? 2 : 1) > b.cycles * (b.distribu ? 2 : 1);
  });
  res.ed.resize(ed.size());
  res.mf.resize(mf.size());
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
}

/// The figures' kFirst or kAfter work.
void run_stage(FigureStage stage, FigureContext& context) {
  for (const std::string& f : context.results.figures) {
    const FigureEntry& e = *find_figure(f);
    if (e.stage == stage && e.run != nullptr) e.run(e, context);
  }
}

/// The scorecard and, with --write-claims, the presets' claims.
void score_and_claim(const ReproduceOptions& opt, ReproductionResults& res) {
  const std::optional<ScorecardInput> card = scorecard_input_of(res.ed);
  if (card) res.scorecard = score(*card);
  if (!opt.write_claims) return;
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

/// Summarise: the counts and times of every run.
void summarise(ReproductionResults& res, std::chrono::steady_clock::time_point t0,
               const ReproduceOptions& opt) {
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
}

}  // namespace

std::vector<std::string> reproduce_all_figures() {
  std::vector<std::string> out;
  for (const FigureEntry& e : figure_table())
    if (e.in_all) out.push_back(e.name);
  return out;
}

std::vector<std::string> reproduce_extra_figures() {
  std::vector<std::string> out;
  for (const FigureEntry& e : figure_table())
    if (!e.in_all) out.push_back(e.name);
  return out;
}

double default_cycles(const std::string& figure) {
  const FigureEntry* e = find_figure(figure);
  if (e == nullptr) e = figure_of_panel(figure);
  return e != nullptr ? e->cycles : 0.0;
}

ReproduceSummary run_reproduction(const ReproduceOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  check_options(opt);
  ReproductionResults res;
  resolve_figures(opt, res);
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
  FigureContext context{opt, store, jobs, res};
  run_stage(FigureStage::kFirst, context);  // alone: it uses every job itself
  run_pooled(opt, store, jobs, log, res);
  run_stage(FigureStage::kAfter, context);
  // The other ranks of an MPI job ran points; rank 0 writes the report.
  if (!reproduce_writes_files()) return res.summary;
  for (const std::string& f : res.figures) {
    const FigureEntry& e = *find_figure(f);
    if (e.draw != nullptr) e.draw(e, res, opt);
  }
  score_and_claim(opt, res);
  summarise(res, t0, opt);
  repro_write_text(res.summary.report, reproduction_markdown(res, opt));
  return res.summary;
}

}  // namespace gran
