// gransim reproduce's runners: see server/cli/reproduce/reproduce_runs.h.
#include "server/cli/reproduce/reproduce_runs.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/analysis/control_parameter.h"
#include "core/meanfield/mean_field.h"
#include "core/analysis/recorded_run.h"
#include "core/edmd/simulation.h"
#include "server/io/analysis_json.h"
#include "server/io/atomic_file.h"
#include "server/io/columns.h"
#include "server/io/config_json.h"
#include "server/io/json_path.h"
#include "server/io/mean_field_json.h"
#include "server/cli/reproduce/plots.h"

namespace gran {

namespace {

using ojson = nlohmann::ordered_json;
namespace fs = std::filesystem;


/// The disks and the barrier at the end of a run (or at a window), drawn by
/// gnuplot as DIR/STEM.png beside its script: the species in the figures'
/// colours, the base at its current height.
void write_snapshot(const fs::path& dir, const std::string& stem, const Snapshot& snap) {
  PlotPanel panel;
  panel.title = "t = " + std::to_string(snap.t) + " s";
  panel.xlabel = "x (cm)";
  panel.ylabel = "z (cm)";
  panel.xrange = {{0.0, snap.box_width}};
  panel.yrange = {{snap.base_z, snap.box_height}};
  panel.equal_axes = true;
  panel.key = "top right";
  for (std::size_t k = 0; k < snap.species_names.size(); ++k) {
    PlotSeries disks;
    disks.title = snap.species_names[k];
    disks.style = PlotStyle::kCircles;
    disks.color = kSpeciesColours[k % std::size(kSpeciesColours)];
    for (const DiskView& d : snap.disks) {
      if (d.species != k) continue;
      disks.x.push_back(d.x);
      disks.y.push_back(d.z);
      disks.yerr.push_back(d.radius);
    }
    panel.series.push_back(std::move(disks));
  }
  int n = 0;
  for (const BarrierView& b : snap.barriers) {
    const double half = std::max(0.5 * b.thickness, 0.004 * snap.box_width);  // visible when thin
    panel.commands.push_back("set object " + std::to_string(++n) + " rect from " +
                             std::to_string(b.x - half) + "," + std::to_string(snap.base_z) +
                             " to " + std::to_string(b.x + half) + "," + std::to_string(b.height) +
                             " fc rgb '#444444' fs solid noborder front");
  }
  Figure figure;
  figure.width = 800;
  figure.height = 900;
  figure.panels.push_back(std::move(panel));
  const std::string why = draw_figure(figure, dir, stem);
  if (!why.empty()) std::cerr << "gransim reproduce: " << stem << ".png not drawn: " << why << "\n";
}

double rms_of(const Histogram& h) {
  double n = 0.0, s2 = 0.0;
  const double w = (h.hi - h.lo) / static_cast<double>(h.counts.size());
  for (std::size_t i = 0; i < h.counts.size(); ++i) {
    const double v = h.lo + (static_cast<double>(i) + 0.5) * w;
    n += h.counts[i];
    s2 += h.counts[i] * v * v;
  }
  return n > 0 ? std::sqrt(s2 / n) : kReproNaN;
}

SimConfig build_config(const EdSpec& spec, const PresetStore& store, const ReproduceOptions& opt,
                       std::string& paper) {
  nlohmann::json doc = store.load(spec.preset);
  paper = doc.value("paper", std::string());
  if (opt.seed) doc["seed"] = *opt.seed;
  if (opt.printed) {
    doc["drive"]["waveform"] = "triangle";
    doc["drive"]["scale"] = 1.0;
    doc["restitution"]["base_law"] = "elastic";
    if (doc.contains("caption") && doc["caption"].contains("amplitude_printed"))
      doc["drive"]["amplitude"] = doc["caption"]["amplitude_printed"];
  }
  if (opt.drive_scale) doc["drive"]["scale"] = *opt.drive_scale;
  if (!opt.base_law.empty()) doc["restitution"]["base_law"] = opt.base_law;
  for (const std::string& s : spec.sets) apply_assignment(doc, s);
  if (spec.reference) {
    doc["compartments"] = 1;
    doc["box"]["width"] = doc["box"]["width"].get<double>() / 2.0;
  }
  return sim_config_from_json(doc);
}

std::vector<std::vector<double>> series_rows(const OccupationSeries& s) {
  std::vector<std::vector<double>> rows;
  rows.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    std::vector<double> row{s.t[i], s.cycle.empty() ? kReproNaN : s.cycle[i]};
    for (int a = 0; a < s.compartments; ++a)
      for (int mu = 0; mu < s.species; ++mu) row.push_back(s.count(i, a, mu));
    rows.push_back(row);
  }
  return rows;
}

std::string series_header(int compartments, int species) {
  std::string h = "t,cycle";
  // The one column schema (server/io/columns.h), species by number: the
  // series of a run carries no names.
  for (int a = 0; a < compartments; ++a) {
    for (int mu = 0; mu < species; ++mu) {
      h += ',';
      h += count_column(a, compartments, std::to_string(mu + 1));
    }
  }
  return h;
}

SpectrumComparison compare_spectrum(const HardenedSignal& h, double n2, double theta) {
  SpectrumComparison s;
  if (h.first_decided >= h.t.size() || h.t.size() - h.first_decided < 64) {
    s.why = "fewer than 64 samples after the first decided one";
    return s;
  }
  if (!std::isfinite(theta)) {
    s.why = "no complete residence time";
    return s;
  }
  const std::vector<double> x = hardened_values(h, n2, 0.0);
  const std::vector<double> t(h.t.begin() + static_cast<long>(h.first_decided), h.t.end());
  const double dt = uniform_step(t);
  s.hardened = welch_psd(x, dt);
  s.synthetic = welch_psd(synthetic_dichotomic(x.size(), dt, theta, 0.0, n2, 1), dt);
  double sum = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < s.hardened.f.size(); ++k) {
    s.lorentzian.push_back(telegraph_sampled_psd(s.hardened.f[k], n2, theta, dt));
    if (k >= 1 && k <= 32 && s.synthetic.psd[k] > 0 && s.hardened.psd[k] > 0) {
      sum += std::log(s.hardened.psd[k] / s.synthetic.psd[k]);
      ++n;
    }
  }
  if (n > 0) s.mean_log_ratio_low_f = sum / n;
  s.ok = true;
  return s;
}

ojson velocity_json(const VelocityStats& v) {
  ojson j{{"v_rms", json_number<ojson>(v.v_rms)}, {"samples", v.samples}};
  if (v.fitted) {
    const VelocityFit& f = v.fit;
    j["fit"] = {{"A", f.law.A},     {"beta", f.law.beta},     {"lambda", f.law.lambda},
                {"A_err", f.A_err}, {"beta_err", f.beta_err}, {"lambda_err", f.lambda_err},
                {"chi2", f.chi2},   {"dof", f.dof},           {"converged", f.converged}};
  } else {
    j["fit"] = nullptr;
    j["fit_error"] = v.fit_error;
  }
  return j;
}

// The distribu measures of one run, with their CSV files.
DistribuResult measure_distribu(const EdResult& r, const FullEmptyRecord& record,
                                const Observables& obs, const fs::path& dir) {
  DistribuResult d;
  const std::string& stem = r.spec.stem;
  const double n2 = r.config.species[1].count;
  d.com = obs.center_of_mass_x;
  if (d.com.counts.size() >= 40) {
    d.com_shape = centre_of_mass_shape(d.com);
    d.com_ok = true;
  }
  {
    const Histogram& h = d.com;
    double n = h.underflow + h.overflow;
    for (double c : h.counts) n += c;
    const double w = (h.hi - h.lo) / static_cast<double>(h.counts.size());
    std::vector<std::vector<double>> rows;
    for (std::size_t i = 0; i < h.counts.size(); ++i)
      rows.push_back({h.lo + (static_cast<double>(i) + 0.5) * w, h.counts[i],
                      n > 0 ? h.counts[i] / (n * w) : 0.0});
    repro_write_csv(dir / (stem + "_com_x.csv"), "x_cm,count,density", rows);
  }
  const HardenedSignal h = harden(r.series, 1, 0.8, true);
  d.intervals = residence_intervals(h);
  d.residence = pooled_residence({d.intervals});
  {
    std::vector<std::vector<double>> rows;
    for (const ResidenceInterval& x : d.intervals)
      rows.push_back({x.start, x.end, x.duration(), x.side == Side::kLeft ? 0.0 : 1.0,
                      x.censored_start || x.censored_end ? 1.0 : 0.0});
    repro_write_csv(dir / (stem + "_residence_times.csv"),
                    "start_cycle,end_cycle,duration_cycles,side_right,censored", rows);
  }
  d.spectrum = compare_spectrum(h, n2, d.residence.fit.mean);
  if (d.spectrum.ok) {
    std::vector<std::vector<double>> rows;
    for (std::size_t k = 0; k < d.spectrum.hardened.f.size(); ++k)
      rows.push_back({d.spectrum.hardened.f[k], d.spectrum.hardened.psd[k],
                      d.spectrum.synthetic.psd[k], d.spectrum.lorentzian[k]});
    repro_write_csv(dir / (stem + "_spectrum.csv"),
                    "f_per_cycle,psd_hardened,psd_synthetic,lorentzian_sampled", rows);
  }
  d.velocities = velocity_measures(record);
  {
    std::vector<std::vector<double>> rows;
    for (int side = 0; side < 2; ++side)
      for (int mu = 0; mu < 2; ++mu) {
        const VelocityStats& v = d.velocities.side[side][mu];
        const RescaledDistribution& dist = v.distribution;
        for (std::size_t i = 0; i < dist.u.size(); ++i)
          rows.push_back({double(side), double(mu), dist.u[i], dist.density[i], dist.error[i], v.v_rms});
      }
    repro_write_csv(dir / (stem + "_vx.csv"), "side_empty,species,u,density,error,v_rms", rows);
  }
  d.full_profiles = record.full.estimate();
  d.energy = energy_claims(record.windows, r.config.species[0].mass, r.config.species[1].mass,
                           r.config.restitution.r);
  {
    // dK1, dK2 in each reading (core/analysis/krouskop_talbot.h), the default first.
    std::string header = "N_light_full,windows,seconds,T1,T2,M11_per_s,M12_per_s,M22_per_s";
    for (const KTReading& k : kKTReadings) {
      std::string name = to_string(k);
      std::replace(name.begin(), name.end(), '/', '_');
      header += ",dK1_" + name + ",dK2_" + name;
    }
    std::vector<std::vector<double>> rows;
    for (const KTBin& b : d.energy.bins) {
      std::vector<double> row{double(b.light), double(b.samples), b.duration, b.T1, b.T2,
                              b.M11, b.M12, b.M22};
      for (const KTReading& k : kKTReadings) {
        row.push_back(b.balance(k).dK1);
        row.push_back(b.balance(k).dK2);
      }
      rows.push_back(row);
    }
    repro_write_csv(dir / (stem + "_dK.csv"), header, rows);
  }
  d.windows_full = record.windows_full;
  d.windows_split = record.windows_split;
  d.record = record;
  return d;
}

// A ProfileEstimate: z, density, temperature, their errors and passages
// (NaN, a dropped bin, as null).
ojson profile_estimate_json(const ProfileEstimate& e) {
  auto rows = [](const std::vector<std::vector<double>>& v) {
    ojson a = ojson::array();
    for (const std::vector<double>& row : v) {
      ojson r = ojson::array();
      for (double x : row) r.push_back(json_number<ojson>(x));
      a.push_back(r);
    }
    return a;
  };
  return {{"z", e.mean.z},
          {"density", rows(e.mean.density)},
          {"density_error", rows(e.density_error)},
          {"temperature", rows(e.mean.temperature)},
          {"temperature_error", rows(e.temperature_error)},
          {"passages", rows(e.passages)},
          {"blocks", e.blocks},
          {"min_passages", e.min_passages}};
}

ojson distribu_json(const DistribuResult& d) {
  const ResidenceStats& r = d.residence;
  ojson v;
  const char* side[2] = {"full", "empty"};
  const char* sp[2] = {"light", "heavy"};
  for (int s = 0; s < 2; ++s)
    for (int mu = 0; mu < 2; ++mu)
      v[std::string(side[s]) + "_" + sp[mu]] = velocity_json(d.velocities.side[s][mu]);
  v["full_both"] = velocity_json(d.velocities.full_both);
  ojson dk = ojson::array();
  for (const KTBin& b : d.energy.bins) dk.push_back(ojson(kt_bin_json(b, {})));
  return {{"com_x",
           {{"peak_left", d.com_shape.peak_left},
            {"peak_right", d.com_shape.peak_right},
            {"middle", d.com_shape.middle},
            {"double_peaked", d.com_shape.double_peaked}}},
          {"residence",
           {{"threshold", 0.8},
            {"clock", "cycles"},
            {"complete", r.fit.complete},
            {"mean", json_number<ojson>(r.fit.mean)},
            {"ci95", {json_number<ojson>(r.fit.ci_lo), json_number<ojson>(r.fit.ci_hi)}},
            {"median", json_number<ojson>(r.median)},
            {"cv", json_number<ojson>(r.fit.cv)},
            {"chi2_p", json_number<ojson>(r.gof_p)},
            {"chi2_bins", r.gof_bins}}},
          {"spectrum",
           d.spectrum.ok ? ojson{{"segment", d.spectrum.hardened.segment},
                                 {"segments", d.spectrum.hardened.segments},
                                 {"mean_log_ratio_low_f", json_number<ojson>(d.spectrum.mean_log_ratio_low_f)}}
                         : ojson{{"error", d.spectrum.why}}},
          {"velocity", v},
          {"profiles_full", profile_estimate_json(d.full_profiles)},
          {"dK", dk},
          {"windows_full", d.windows_full},
          {"windows_split", d.windows_split}};
}

}  // namespace

void repro_write_text(const fs::path& path, const std::string& text) {
  write_file_atomically(path, text);
}

void repro_write_csv(const fs::path& path, const std::string& header,
                     const std::vector<std::vector<double>>& rows) {
  std::ostringstream s;
  s.precision(10);
  s << header << '\n';
  for (const auto& row : rows) {
    for (std::size_t k = 0; k < row.size(); ++k) {
      if (k) s << ',';
      if (std::isfinite(row[k])) s << row[k];
    }
    s << '\n';
  }
  repro_write_text(path, s.str());
}

EdResult run_ed(const EdSpec& spec, const PresetStore& store, const ReproduceOptions& opt) {
  EdResult r;
  r.spec = spec;
  const auto start = std::chrono::steady_clock::now();
  try {
    r.config = build_config(spec, store, opt, r.paper);
    r.seed = r.config.seed;
    r.R = control_parameter_R(r.config);
    r.R_effective = effective_control_parameter_R(r.config);
    RecordOptions ro;
    ro.cycles = spec.cycles;
    // distribu and its reference alike: windows of --window cycles, the first
    // 5 % (at most 1000 cycles) dropped as the transient.
    const bool profiled = spec.distribu || spec.reference;
    ro.window_cycles = profiled ? opt.window_cycles : std::max(1.0, spec.cycles / 200.0);
    ro.full_empty = spec.distribu;
    ro.box_profiles = spec.reference;
    ro.discard_cycles = profiled ? std::min(1000.0, 0.05 * spec.cycles) : 0.0;
    int png_done = 0;
    ro.on_window = [&](const Simulation& sim) {
      if (spec.pngs > 1 && png_done < spec.pngs - 1 &&
          sim.cycle() >= spec.cycles * (png_done + 1) / spec.pngs) {
        ++png_done;
        write_snapshot(opt.out, spec.stem + "_" + std::to_string(png_done), sim.snapshot());
      }
    };
    RecordedRun run = record_run(r.config, ro);
    write_snapshot(opt.out, spec.stem, run.snapshot);
    r.error = run.error;
    r.events = run.events;
    r.cycles_done = run.cycles;
    r.series = std::move(run.series);
    const Observables& obs = run.observables;
    r.temperature = obs.temperature;
    for (std::size_t mu = 0; mu < r.config.species.size(); ++mu) {
      Histogram sum;
      for (const auto& comp : obs.vx) {
        if (sum.counts.empty())
          sum = comp[mu];
        else
          for (std::size_t i = 0; i < sum.counts.size(); ++i) sum.counts[i] += comp[mu].counts[i];
      }
      r.vx_rms.push_back(rms_of(sum));
    }
    const OccupationSeries& series = r.series;
    repro_write_csv(opt.out / (spec.stem + "_series.csv"),
                    series_header(series.compartments, series.species), series_rows(series));
    if (series.compartments == 2 && series.size() > 0) {
      const std::vector<double> fl = left_fraction(series, 0), fh = left_fraction(series, 1);
      double sl = 0, sh = 0;
      for (std::size_t i = 0; i < fl.size(); ++i) sl += fl[i], sh += fh[i];
      r.light_left_mean = sl / static_cast<double>(fl.size());
      r.heavy_left_mean = sh / static_cast<double>(fh.size());
      double ml = 0, mh = 0;
      for (std::size_t i = 1; i < series.size(); ++i) {
        ml += std::fabs(series.count(i, 0, 0) - series.count(i - 1, 0, 0));
        mh += std::fabs(series.count(i, 0, 1) - series.count(i - 1, 0, 1));
      }
      const double span = series.cycle.back() - series.cycle.front();
      if (span > 0) {
        r.light_moves = 1000.0 * ml / span;
        r.heavy_moves = 1000.0 * mh / span;
      }
      try {
        r.regime = classify_regime(series, -1, {}, true);
        r.regime_ok = true;
      } catch (const std::exception& e) {
        r.regime_error = e.what();
      }
      if (series.species == 2) {
        try {
          r.features = panel_features(series, spec.distribu ? 0.05 : 0.25);
          r.features_ok = true;
        } catch (const std::exception&) {
          r.features_ok = false;
        }
      }
    }
    if (spec.distribu && series.compartments == 2 && series.species == 2) {
      r.distribu = measure_distribu(r, run.full_empty, obs, opt.out);
      r.has_distribu = true;
    }
    r.reference_profiles = std::move(run.box_profiles);
  } catch (const std::exception& e) {
    if (r.error.empty()) r.error = e.what();
  }
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ojson j{{"figure", spec.figure},
          {"stem", spec.stem},
          {"preset", spec.preset},
          {"variant", spec.variant},
          {"sets", spec.sets},
          {"paper", r.paper},
          {"seed", r.seed},
          {"cycles", r.cycles_done},
          {"events", r.events},
          {"wall_seconds", r.wall},
          {"R", json_number<ojson>(r.R)},
          {"R_effective", json_number<ojson>(r.R_effective)},
          {"drive", ojson(drive_json(r.config))},
          {"temperature_erg", r.temperature},
          {"vx_rms_cm_s", r.vx_rms},
          {"left_fraction_mean", {json_number<ojson>(r.light_left_mean), json_number<ojson>(r.heavy_left_mean)}},
          {"left_count_changes_per_1000_cycles", {json_number<ojson>(r.light_moves), json_number<ojson>(r.heavy_moves)}},
          {"light_first",
           {{"heavy_switches", r.features.lead.switches},
            {"light_crossed_first", r.features.lead.light_first},
            {"median_lead_cycles", json_number<ojson>(r.features.lead.median_lead)}}},
          {"error", r.error.empty() ? ojson(nullptr) : ojson(r.error)}};
  if (r.regime_ok) {
    j["regime"] = {
        {"label", to_string(r.regime.regime)}, {"confidence", r.regime.confidence},
        {"reason", r.regime.reason},           {"mean_x", r.regime.mean},
        {"std_x", r.regime.std_dev},           {"decided_fraction", r.regime.decided_fraction},
        {"switches", r.regime.switches},       {"peak_ratio", r.regime.peak_ratio}};
  } else {
    j["regime"] = {{"label", nullptr}, {"error", r.regime_error}};
  }
  if (r.has_distribu) j["analyses"] = distribu_json(r.distribu);
  if (spec.reference) j["profiles"] = profile_estimate_json(r.reference_profiles.estimate());
  try {
    repro_write_text(opt.out / (spec.stem + ".json"), j.dump(1) + "\n");
  } catch (const std::exception& e) {
    if (r.error.empty()) r.error = e.what();
  }
  return r;
}

MfResult run_mf(const MfSpec& spec, const PresetStore& store, const ReproduceOptions& opt) {
  MfResult r;
  r.spec = spec;
  const auto start = std::chrono::steady_clock::now();
  try {
    nlohmann::json doc = store.load(spec.preset);
    r.paper = doc.value("paper", std::string());
    for (const std::string& s : spec.sets) apply_assignment(doc, s);
    const MeanFieldParams p = mean_field_params_from_json(doc);
    const MeanFieldModel model(p);
    r.R_MF = p.control_parameter();
    RegimeOptions o;
    o.t_max = p.t_end;
    o.output_interval = spec.write_series ? p.output_interval : 0.0;
    const int K = model.compartments(), S = model.species();
    r.compartments = K;
    r.species = S;
    const RegimeResult rr = classify_run(model, o, [&](double t, const double* y) {
      std::vector<double> row{t};
      for (int a = 0; a < K; ++a)
        for (int mu = 0; mu < S; ++mu) row.push_back(model.n(y, a, mu));
      for (int a = 0; a < K; ++a)
        for (int mu = 0; mu < S; ++mu) row.push_back(model.T(y, a, mu));
      r.rows.push_back(row);
    });
    r.regime = to_string(rr.regime);
    r.converged = rr.converged;
    r.period = rr.period;
    r.amplitude = rr.amplitude;
    r.t_end = rr.t_end;
    if (spec.write_series) {
      std::string header = "t_tau_s";
      for (const char* q : {"n", "T"})
        for (int a = 0; a < K; ++a)
          for (int mu = 0; mu < S; ++mu) {
            std::string side("c");  // (not "c" + ...: GCC 12 warns a false -Wrestrict)
            side += std::to_string(a + 1);
            if (a == 0) side = "left";
            if (a == K - 1) side = "right";
            header.append(",").append(q).append("_").append(side).append("_");
            header.append(std::to_string(mu + 1));
          }
      repro_write_csv(opt.out / (spec.stem + "_series.csv"), header, r.rows);
      ojson j{{"figure", spec.figure},
              {"preset", spec.preset},
              {"sets", spec.sets},
              {"paper", r.paper},
              {"summary", regime_summary_json(model, rr)}};
      repro_write_text(opt.out / (spec.stem + ".json"), j.dump(1) + "\n");
    }
  } catch (const std::exception& e) {
    r.error = e.what();
  }
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

PhaseResult run_phase(const std::string& name, const PresetStore& store,
                      const ReproduceOptions& opt, int threads) {
  PhaseResult r;
  r.name = name;
  const auto start = std::chrono::steady_clock::now();
  try {
    const nlohmann::json doc = store.load(name);
    r.paper = doc.value("paper", std::string());
    PhaseSweep sweep = phase_sweep_from_json(doc);
    sweep.nx = opt.phase_nx > 0 ? opt.phase_nx : 20;
    sweep.ny = opt.phase_ny > 0 ? opt.phase_ny : 20;
    sweep.threads = threads;
    r.diagram = compute_phase_diagram(sweep);
    const PhaseDiagram& d = r.diagram;
    r.nx = sweep.nx;
    r.ny = sweep.ny;
    r.runs = d.runs;
    r.mass_ratio_axis = sweep.axis == SweepAxis::kMassRatio;
    repro_write_text(opt.out / (name + ".json"), phase_diagram_json(d).dump(1) + "\n");
    std::vector<std::vector<double>> grid;
    auto code = [](Regime g) {
      return g == Regime::kSymmetric ? 0.0 : g == Regime::kOscillating ? 1.0 : 2.0;
    };
    for (const GridPoint& g : d.grid)
      grid.push_back({g.x, g.R, code(g.regime), g.converged ? 1.0 : 0.0, g.period, g.amplitude,
                      g.lead_re, g.lead_im});
    repro_write_csv(opt.out / (name + "_grid.csv"),
                    "x,R_MF,regime_0sym_1osc_2asym,converged,period,amplitude,lead_re,lead_im",
                    grid);
    std::vector<std::vector<double>> lines;
    for (const TransitionPoint& t : d.transitions)
      lines.push_back({t.x, t.R, t.R_lo, t.R_hi, code(t.below), code(t.above), t.period_near,
                       t.amplitude_near});
    repro_write_csv(opt.out / (name + "_lines.csv"),
                    "x,R_MF,R_lo,R_hi,below_0sym_1osc_2asym,above,period_near,amplitude_near",
                    lines);
    std::vector<std::vector<double>> stab;
    for (const StabilityPoint& s : d.stability)
      stab.push_back({s.x, s.R, s.kind == "hopf" ? 1.0 : 0.0, s.omega, s.loses ? 1.0 : 0.0});
    repro_write_csv(opt.out / (name + "_stability.csv"), "x,R_MF,hopf1_pitchfork0,omega,loses",
                    stab);
    std::vector<double> osc_x;
    for (std::size_t ix = 0; ix < d.xs.size(); ++ix) {
      bool osc = false;
      for (std::size_t iy = 0; iy < d.Rs.size(); ++iy)
        osc = osc || d.grid[iy * d.xs.size() + ix].regime == Regime::kOscillating;
      if (osc) osc_x.push_back(d.xs[ix]);
    }
    const std::string xn = r.mass_ratio_axis ? "m2/m1" : "N2/N";
    if (osc_x.empty()) {
      r.statements.push_back("no oscillating grid point for " + xn + " in [" +
                             significant(d.xs.front()) + ", " + significant(d.xs.back()) + "]");
    } else {
      r.statements.push_back("oscillating band for " + xn + " in [" + significant(osc_x.front()) +
                             ", " + significant(osc_x.back()) + "] (" +
                             std::to_string(osc_x.size()) + " of " +
                             std::to_string(d.xs.size()) + " columns)");
    }
    const bool first_clean = osc_x.empty() || osc_x.front() > d.xs.front();
    if (r.mass_ratio_axis) {
      r.verdicts.push_back(first_clean ? "agrees: no oscillation at the smallest mass ratio"
                                       : "differs: oscillation already at the smallest mass ratio");
      const bool band3 = !osc_x.empty() && osc_x.front() <= 4.0 && osc_x.back() >= 6.0;
      r.verdicts.push_back(band3 ? "agrees: oscillatory band from m2/m1 ~ " +
                                       significant(osc_x.front(), 2)
                                 : "differs: no band reaching from m2/m1 <~ 4 to >= 6");
    } else {
      const bool island =
          !osc_x.empty() && osc_x.front() > d.xs.front() && osc_x.back() < d.xs.back();
      r.verdicts.push_back(island ? "agrees: island of oscillation inside (" +
                                        significant(d.xs.front(), 2) + ", " +
                                        significant(d.xs.back(), 2) + ")"
                                  : "differs: oscillation not confined to an island");
    }
  } catch (const std::exception& e) {
    r.error = e.what();
  }
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace gran
