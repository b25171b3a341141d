// gransim reproduce's report: see server/cli/reproduce/reproduce_report.h.
#include "server/cli/reproduce/reproduce_report.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "core/analysis/control_parameter.h"
#include "core/util/format.h"
#include "server/cli/reproduce/figure_table.h"
#include "server/cli/reproduce/reproduce_claims.h"

namespace gran {

namespace {


/// Labels (core/analysis/regime.h strings) that count as agreeing with the paper.
std::set<std::string> expected_labels(const std::string& preset) {
  if (preset == "panels4-A" || preset == "panels4-B") return {"symmetric"};
  if (preset == "panels4-C") return {"bistable", "oscillating"};
  if (preset == "panels4-D") return {"asymmetric"};
  if (preset == "panels4-freq-C") return {"bistable", "oscillating"};
  if (preset.rfind("panels4-freq-", 0) == 0) return {"bistable", "oscillating", "asymmetric"};
  if (preset.rfind("panels4dp-", 0) == 0) return {"symmetric", "asymmetric", "bistable"};
  if (preset == "snapshot") return {"asymmetric", "bistable"};
  if (preset == "distribu") return {"bistable"};
  return {};
}

std::string regime_cell(const EdResult& r) {
  if (!r.error.empty() && !r.regime_ok) return "error: " + r.error;
  if (!r.regime_ok) return "n/a (" + r.regime_error + ")";
  std::string s = std::string("**") + to_string(r.regime.regime) + "** (conf " +
                  significant(r.regime.confidence, 2) + "; mean x " + significant(r.regime.mean, 2) + ", std " +
                  significant(r.regime.std_dev, 2) + ", decided " + significant(r.regime.decided_fraction, 2) +
                  ", switches " + std::to_string(r.regime.switches) + "; heavy moves/1e3 cycles " +
                  significant(r.heavy_moves, 3) + ")";
  const LightFirst& lead = r.features.lead;
  if (r.features_ok && lead.switches > 0)
    s += "; light crossed 1/2 first at " + std::to_string(lead.light_first) + " of " +
         std::to_string(lead.switches) + " heavy switches, median lead " +
         significant(lead.median_lead, 3) + " cycles";
  if (r.heavy_moves < 1.0 && std::fabs(r.regime.mean) < 0.8)
    s += " **frozen: heavy grains no longer cross**";
  if (!r.error.empty()) s += "; " + r.error;
  return s;
}

std::string verdict(const EdResult& r) {
  const std::set<std::string> e = expected_labels(r.spec.preset);
  if (e.empty() || !r.regime_ok || !r.spec.variant.empty()) return "";
  return e.count(to_string(r.regime.regime)) ? "agrees" : "differs";
}

std::string temps_cell(const EdResult& r) {
  std::string s;
  for (std::size_t mu = 0; mu < r.temperature.size(); ++mu) {
    if (mu) s += " / ";
    s += significant(r.temperature[mu], 3);
  }
  s += " erg; v_x^rms ";
  for (std::size_t mu = 0; mu < r.vx_rms.size(); ++mu) {
    if (mu) s += " / ";
    s += significant(r.vx_rms[mu], 3);
  }
  return s + " cm/s";
}

std::string run_cell(const EdResult& r) {
  return significant(r.cycles_done, 6) + " cycles, seed " + std::to_string(r.seed) + ", " +
         significant(static_cast<double>(r.events), 3) + " events, " + significant(r.wall, 3) + " s";
}

std::string drive_cell(const SimConfig& c) {
  return std::string(to_string(c.drive.waveform)) + ", A = " + shortest(c.drive.amplitude) +
         " cm printed, drive.scale " + shortest(c.drive.scale) + " (half stroke " +
         shortest(c.drive.effective_amplitude()) + " cm), base law " +
         to_string(c.restitution.base_law);
}

void figure_line(std::ostringstream& md, const ReproductionResults& res, const std::string& key,
                 const std::string& caption) {
  const auto it = res.drawn.find(key);
  if (it == res.drawn.end()) return;
  if (!it->second.png.empty()) {
    md << "![" << caption << "](" << it->second.png << ")\n\n";
  } else {
    md << "(" << caption << ": not drawn, " << it->second.why << ")\n\n";
  }
}

const EdResult* find_run(const ReproductionResults& res, const std::string& stem) {
  for (const EdResult& r : res.ed)
    if (r.spec.stem == stem) return &r;
  return nullptr;
}

void velocity_row(std::ostringstream& md, const std::string& what, const std::string& paper,
                  const VelocityStats& v) {
  md << "| " << what << " | " << paper << " | ";
  md << (std::isfinite(v.v_rms) ? "v_rms " + significant(v.v_rms, 4) + " cm/s"
         : v.fitted             ? std::string("each species rescaled by its own v_rms")
                                : std::string("too few samples"));
  if (v.fitted)
    md << ", A " << significant(v.fit.law.A) << ", beta " << significant(v.fit.law.beta) << ", lambda "
       << significant(v.fit.law.lambda);
  md << " |\n";
}

void distribu_section(std::ostringstream& md, const ReproductionResults& res, const EdResult& r) {
  md << "## distribu and its analyses (figresidence, figpdv, figprofili, figdeltaE)\n\n";
  md << "Run: " << run_cell(r) << ", R = " << significant(r.R, 3) << " (caption's formula at the printed A; "
     << significant(effective_control_parameter_R(r.config), 3) << " at the drive as it acts); "
     << drive_cell(r.config) << ". "
     << temps_cell(r) << ".";
  if (!r.error.empty()) md << " **" << r.error << "**";
  md << "\n\n";
  figure_line(md, res, "distribu", "distribu: occupation numbers and centre of mass");
  figure_line(md, res, "residence", "figresidence");
  figure_line(md, res, "velocities", "figpdv");
  figure_line(md, res, "profiles", "figprofili");
  figure_line(md, res, "deltaE", "figdeltaE");
  if (!r.has_distribu) return;
  const DistribuResult& d = r.distribu;
  const ResidenceStats& rs = d.residence;
  md << "| quantity | paper | measured |\n| --- | --- | --- |\n";
  md << "| regime of N2 | plateaus for thousands of cycles, stochastic switching | "
     << regime_cell(r) << " |\n";
  md << "| mean residence time (80 % of heavy) | about " << paper_residence_text()
     << " T, exponential | ";
  if (std::isfinite(rs.fit.mean))
    md << significant(rs.fit.mean, 3) << " T (95 % CI " << significant(rs.fit.ci_lo, 3) << " - "
       << significant(rs.fit.ci_hi, 3) << "), " << rs.fit.complete << " complete intervals, median "
       << significant(rs.median, 3) << ", cv " << significant(rs.fit.cv, 2) << " (1 for exponential), chi-square p "
       << significant(rs.gof_p, 2);
  else
    md << "no complete residence interval";
  md << " |\n";
  md << "| spectrum of hardened N2 | no peak, close to the synthetic dichotomic signal | ";
  if (d.spectrum.ok)
    md << "mean ln(P/P_synthetic) over the 32 lowest bins " << significant(d.spectrum.mean_log_ratio_low_f, 2)
       << "; peak ratio " << significant(r.regime_ok ? r.regime.peak_ratio : kReproNaN, 2);
  else
    md << "not computable (" << d.spectrum.why << ")";
  md << " |\n";
  md << "| centre-of-mass x histogram | double-peaked | "
     << (d.com_ok ? (d.com_shape.double_peaked ? "double-peaked" : "not double-peaked")
                  : std::string("n/a"))
     << " (peaks " << significant(d.com_shape.peak_left) << ", " << significant(d.com_shape.peak_right)
     << ", middle " << significant(d.com_shape.middle) << ") |\n";
  const VelocityMeasures& v = d.velocities;
  const PaperVelocities paper;
  const auto rms = [&](int side, int species) {
    return "v_rms " + shortest(paper.rms[side][species]) + " cm/s";
  };
  velocity_row(md, "full, light", rms(kFull, 0), v.side[kFull][0]);
  velocity_row(md, "full, heavy", rms(kFull, 1), v.side[kFull][1]);
  velocity_row(md, "full, both species", paper_law_text(paper.full_both), v.full_both);
  velocity_row(md, "empty, light", rms(kEmpty, 0) + "; " + paper_law_text(paper.empty[0]),
               v.side[kEmpty][0]);
  velocity_row(md, "empty, heavy", rms(kEmpty, 1) + "; " + paper_law_text(paper.empty[1]),
               v.side[kEmpty][1]);
  const EdResult* ref = find_run(res, "distribu_reference");
  const ProfileEstimate reference =
      ref ? ref->reference_profiles.estimate() : ProfileEstimate{};
  if (!d.full_profiles.mean.z.empty()) {
    try {
      const ProfileClaims c = profile_claims(
          d.full_profiles.mean, reference.mean.z.empty() ? nullptr : &reference.mean,
          r.config.barrier.height);
      auto yn = [](bool b) { return std::string(b ? "yes" : "no"); };
      md << "| T2 > T1 near the base (z < h/2, density-weighted) | yes | "
         << yn(c.heavy_hotter_near_base()) << " (" << significant(c.temperature_base[1]) << " vs "
         << significant(c.temperature_base[0]) << " erg) |\n";
      md << "| light hotter high up (z > h) | yes | " << yn(c.light_hotter_high_up()) << " ("
         << significant(c.temperature_above[0]) << " vs " << significant(c.temperature_above[1])
         << " erg; first bin with T1 > T2 at z = " << significant(c.temperature_crossover_z)
         << " cm) |\n";
      auto slope = [&](int mu) {
        return significant(c.log_slope[mu], 2) + " +- " + significant(c.log_slope_error[mu], 1) +
               " per cm (" + (c.log_slope[mu] < 0.0 ? "decays" : "rises") + ")";
      };
      md << "| T(z) above h | light: slower exponential decay than heavy | d ln T/dz light "
         << slope(0) << ", heavy " << slope(1) << "; " << d.full_profiles.dropped
         << " species-bins with fewer than " << significant(d.full_profiles.min_passages)
         << " passages dropped |\n";
      md << "| density peak of light above heavy | yes | " << yn(c.light_peak_above_heavy())
         << " (light at z = " << significant(c.density_peak_z[0]) << " cm, heavy at "
         << significant(c.density_peak_z[1]) << " cm) |\n";
      md << "| above the barrier mostly light | yes | light fraction " << significant(c.light_fraction_above)
         << " |\n";
      if (!c.density_ratio_above.empty())
        md << "| reference (1 compartment) lower n(z), T(z) high up | yes | "
           << yn(c.reference_lower_high_up()) << " (full/reference above h: n "
           << significant(c.density_ratio_above[0]) << " / " << significant(c.density_ratio_above[1]) << ", T "
           << significant(c.temperature_ratio_above[0]) << " / " << significant(c.temperature_ratio_above[1])
           << "; reference " << run_cell(*ref) << ") |\n";
    } catch (const std::exception& e) {
      md << "| profiles | | " << e.what() << " |\n";
    }
  }
  const EnergyClaims& e = d.energy;
  const KTReading literal{KTMu::kMassFraction, KTCount::kPerCollision};
  md << "| dK1 > 0 (light gain), larger at small N~ | yes | dK1 > 0 in " << e.positive() << " of "
     << e.qualifying << " N~ bins with at least 10 windows, rank correlation with N~ "
     << significant(e.spearman(), 2)
     << " (eq. f21 with the reduced mass, like pairs per participant); read literally "
        "(mass fraction, per collision): "
     << e.positive(literal) << " of " << e.qualifying << ", " << significant(e.spearman(literal), 2)
     << " |\n\n";
}

}  // namespace

void report_ed_figure(std::ostringstream& md, const ReproductionResults& res,
                      const std::string& fig, const std::string& title) {
  bool any = false;
  for (const EdResult& r : res.ed) any = any || (r.spec.figure == fig && !r.spec.reference);
  if (!any) return;
  md << "## " << title << "\n\n";
  figure_line(md, res, fig, fig);
  md << "| run | R caption / effective | paper | measured regime | verdict | T light / heavy; "
        "v_x^rms light / heavy | run |\n";
  md << "| --- | --- | --- | --- | --- | --- | --- |\n";
  for (const EdResult& r : res.ed) {
    if (r.spec.figure != fig || r.spec.reference) continue;
    md << "| " << r.spec.stem << (r.spec.variant.empty() ? "" : " (" + r.spec.variant + ")")
       << " | " << significant(r.R, 3) << " / " << significant(effective_control_parameter_R(r.config), 3)
       << " | " << (r.spec.variant.empty() ? r.paper : "(not a paper panel)") << " | " << regime_cell(r)
       << " | " << verdict(r) << " | " << temps_cell(r) << " | " << run_cell(r) << " |\n";
  }
  md << "\n";
}

void report_distribu(std::ostringstream& md, const ReproductionResults& res) {
  if (const EdResult* r = find_run(res, "distribu")) distribu_section(md, res, *r);
}

void report_fidelity_study(std::ostringstream& md, const ReproductionResults& res) {
  if (!res.study) return;
  figure_line(md, res, "fidelity-study",
              "the fidelity study: calibration cost and the scan's score against drive.scale");
  md << fidelity_study_markdown(*res.study, res.study_options) << "\n";
}

void report_ed_phase(std::ostringstream& md, const ReproductionResults& res) {
  if (!res.ed_phase) return;
  md << ed_phase_markdown(*res.ed_phase);
  figure_line(md, res, "ed-phase1", "ed-phase1 beside the mean-field phase1");
}

void report_mean_field(std::ostringstream& md, const ReproductionResults& res,
                       const std::string& fig, const std::string& title) {
  md << "## " << title << "\n\n";
  figure_line(md, res, fig, fig);
  md << "| panel | R_MF | paper | measured | verdict |\n| --- | --- | --- | --- | --- |\n";
  double pB = kReproNaN, pC = kReproNaN;
  for (const MfResult& m : res.mf) {
    if (m.spec.stem == fig + "-B") pB = m.period;
    if (m.spec.stem == fig + "-C") pC = m.period;
  }
  for (const MfResult& m : res.mf) {
    if (m.spec.figure != fig) continue;
    md << "| " << m.spec.stem << " | " << significant(m.R_MF) << " | " << m.paper << " | ";
    if (!m.error.empty()) {
      md << "error: " << m.error << " | |\n";
      continue;
    }
    md << "**" << m.regime << "**" << (m.converged ? "" : " (not converged)");
    if (m.regime == "oscillating")
      md << ", period " << significant(m.period, 4) << " tau_s, amplitude " << significant(m.amplitude, 3);
    md << " | " << (paper_mean_field_regime(m.spec.stem) == m.regime ? "agrees" : "differs");
    if (m.spec.stem == fig + "-C" && std::isfinite(pB) && std::isfinite(pC))
      md << (pC > pB ? " (period longer than B's)" : " (period NOT longer than B's)");
    md << " |\n";
  }
  md << "\n";
}

void report_phase(std::ostringstream& md, const ReproductionResults& res, const std::string& f) {
  for (const PhaseResult& p : res.phases) {
    if (p.name != f) continue;
    md << "## " << f << " (mean field, " << p.nx << " x " << p.ny << " grid, " << p.runs
       << " runs, " << significant(p.wall) << " s)\n\n";
    figure_line(md, res, f, f);
    md << "Paper: " << p.paper << "\n\n";
    if (!p.error.empty()) md << "error: " << p.error << "\n\n";
    for (const std::string& s : p.statements) md << "- measured: " << s << "\n";
    for (const std::string& s : p.verdicts) md << "- " << s << "\n";
    md << "\n";
  }
}

void report_regime_axis(std::ostringstream& md, const ReproductionResults& res) {
  md << "## Event-driven and mean-field regimes on one R axis\n\n";
  md << "Mean-field points: the mft_solut convention (N1/N2 = 70/20, docs/mean-field.md) with "
        "the event-driven run's mass ratio, at R_MF = the run's R at the drive as it acts "
        "(the caption's R in brackets); see regime_axis.csv.\n\n";
  md << "| R effective (caption) | m2/m1 | event-driven runs | mean field |\n| --- | --- | --- | --- |\n";
  std::map<std::pair<double, double>, std::string> edl, mfl;
  std::map<std::pair<double, double>, double> caption_R;
  for (const EdResult& r : res.ed) {
    if (!r.regime_ok || r.spec.reference || r.config.species.size() != 2) continue;
    const double ratio =
        std::round(100 * r.config.species[1].mass / r.config.species[0].mass) / 100;
    const std::pair<double, double> key{std::round(r.R_effective * 1000) / 1000, ratio};
    caption_R[key] = r.R;
    std::string& s = edl[key];
    s += (s.empty() ? "" : ", ") + std::string(to_string(r.regime.regime)) + " (" +
         r.spec.stem + ")";
  }
  for (const MfResult& m : res.axis_mf) {
    const double ratio = std::round(100 * m.spec.mass_ratio) / 100;
    mfl[{std::round(m.spec.R * 1000) / 1000, ratio}] =
        m.error.empty()
            ? m.regime +
                  (m.regime == "oscillating" ? " (period " + significant(m.period, 3) + " tau_s)" : "")
            : "error: " + m.error;
  }
  for (const auto& [key, s] : edl)
    md << "| " << significant(key.first, 4) << " (" << significant(caption_R[key], 3) << ") | "
       << significant(key.second, 3) << " | " << s << " | "
       << (mfl.count(key) ? mfl[key] : "") << " |\n";
  md << "\n";
}

std::string reproduction_markdown(const ReproductionResults& res, const ReproduceOptions& opt) {
  std::ostringstream md;
  md << "# Reproduction report\n\n";
  md << "Generated by `gransim reproduce`";
  if (opt.cycles) md << " --cycles " << significant(*opt.cycles, 8);
  if (opt.drive_scale) md << " --drive-scale " << significant(*opt.drive_scale, 6);
  if (!opt.base_law.empty()) md << " --base-law " << opt.base_law;
  if (opt.printed) md << " --printed";
  md << " (" << res.jobs
     << " jobs). Regime labels are those of `core/analysis/regime.h` (symmetric, bistable, "
        "asymmetric, oscillating) on the heavy species' left fraction, first 10 % of samples "
        "dropped; the mean-field labels are those of `core/meanfield/mean_field_analysis.h`.";
  const SimConfig* first = nullptr;
  for (const EdResult& r : res.ed)
    if (r.spec.variant.empty() && r.error.empty()) {
      first = &r.config;
      break;
    }
  if (first) md << " Drive of the paper runs: " << drive_cell(*first) << ".";
  if (opt.drive_scale || !opt.base_law.empty() || opt.printed)
    md << " **The drive is set by the command line, not by the presets.**";
  md << "\n\n";
  if (res.scorecard) {
    std::string seeds;
    for (std::uint64_t s : res.seeds) seeds += (seeds.empty() ? "" : ", ") + std::to_string(s);
    md << "## Scorecard at this drive\n\n"
       << "The twelve items of `core/analysis/scorecard.h` (docs/reproduction.md) on these runs"
       << (seeds.empty() ? " (one seed per panel, the presets')" : " (seeds " + seeds + ")")
       << ": " << score_total(*res.scorecard) << " of the " << scored_items(*res.scorecard)
       << " scored (item 9 is the calibration's target).\n\n"
       << "| item | claim | passes | measured |\n| --- | --- | --- | --- |\n";
    for (const ScoreItem& i : *res.scorecard)
      md << "| " << i.number << " | " << i.claim << " | "
         << (!i.scored ? (i.pass ? "yes (not scored)" : "no (not scored)") : i.pass ? "yes" : "**no**") << " | "
         << i.measured << " |\n";
    md << "\n";
  }
  for (const std::string& f : res.figures) {
    const FigureEntry* entry = find_figure(f);
    if (entry != nullptr && entry->report != nullptr) entry->report(*entry, md, res);
  }
  if (!res.single_panels.empty()) {
    md << "## Single panels\n\n| run | R | paper | measured | verdict | temperatures | run |\n| "
          "--- | --- | --- | --- | --- | --- | --- |\n";
    for (const EdResult& r : res.ed) {
      if (std::find(res.single_panels.begin(), res.single_panels.end(), r.spec.stem) ==
          res.single_panels.end())
        continue;
      md << "| " << r.spec.stem << " | " << significant(r.R, 3) << " | " << r.paper << " | "
         << regime_cell(r) << " | " << verdict(r) << " | " << temps_cell(r) << " | " << run_cell(r)
         << " |\n";
    }
    for (const MfResult& m : res.mf) {
      if (std::find(res.single_panels.begin(), res.single_panels.end(), m.spec.stem) ==
          res.single_panels.end())
        continue;
      md << "| " << m.spec.stem << " | R_MF " << significant(m.R_MF) << " | " << m.paper << " | **"
         << m.regime << "**"
         << (m.regime == "oscillating" ? ", period " + significant(m.period, 4) + " tau_s" : "")
         << (m.error.empty() ? "" : " error: " + m.error) << " | | | " << significant(m.wall) << " s |\n";
    }
    md << "\n";
  }
  const ReproduceSummary& sum = res.summary;
  md << "## Timing\n\n"
     << sum.runs << " runs (" << sum.failed << " failed) in " << significant(sum.wall_seconds, 4)
     << " s wall on " << res.jobs << " jobs; event-driven: " << significant(sum.ed_cycles, 4)
     << " cycles, " << significant(static_cast<double>(sum.ed_events), 4) << " events, "
     << significant(sum.ed_cycles / std::max(sum.wall_seconds, 1e-9), 4) << " cycles/s and "
     << significant(sum.ed_events / std::max(sum.wall_seconds, 1e-9), 4) << " events/s overall ("
     << significant(sum.ed_events / std::max(sum.ed_cpu_seconds, 1e-9), 4)
     << " events/s per run thread).\n";
  return md.str();
}

}  // namespace gran
