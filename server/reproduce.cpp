// gransim reproduce: see server/reproduce.h.
#include "server/reproduce.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

#include "core/control_parameter.h"
#include "core/krouskop_talbot.h"
#include "core/mean_field.h"
#include "core/mean_field_analysis.h"
#include "core/occupation_series.h"
#include "core/phase_diagram.h"
#include "core/regime.h"
#include "core/residence.h"
#include "core/simulation.h"
#include "core/spectrum.h"
#include "core/velocity_fit.h"
#include "server/analysis_json.h"
#include "server/config_json.h"
#include "server/json_path.h"
#include "server/mean_field_json.h"
#include "server/presets.h"
#include "server/renderer.h"

namespace gran {

namespace {

using ojson = nlohmann::ordered_json;
namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ------------------------------------------------------------------ helpers

ojson num(double v) {
  return std::isfinite(v) ? ojson(v) : ojson(nullptr);
}

std::string fmt(double v, int digits = 3) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot open " + path.string() + " for writing");
  f << text;
  if (!f) throw std::runtime_error("writing " + path.string() + " failed");
}

void write_json(const fs::path& path, const ojson& j) {
  write_text(path, j.dump(1) + "\n");
}

/// CSV with a header line and rows of numbers (NaN written empty).
void write_csv(const fs::path& path, const std::string& header,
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
  write_text(path, s.str());
}

void write_png(const fs::path& path, const Snapshot& snap) {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot open " + path.string() + " for writing");
  const std::string png = render_snapshot_png(snap, 800, 600);
  f.write(png.data(), static_cast<std::streamsize>(png.size()));
}

// --------------------------------------------------------- figure catalogue

const std::vector<std::string> kPanels = {"A", "B", "C", "D"};
const std::vector<double> kDriveScan = {1.0, 0.7, 0.5, 0.4, 0.35, 0.3, 0.25, 0.2};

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

/// Labels (core/regime.h strings) that count as agreeing with the paper.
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

// ------------------------------------------------------------- run specs

struct LeadLag {
  int switches = 0;
  int light_first = 0;
  double median_lag = kNaN;
};

struct EdSpec {
  std::string figure;  ///< the figure it belongs to
  std::string stem;    ///< output file stem
  std::string preset;
  std::vector<std::string> sets;  ///< --set style assignments
  double amplitude_scale = 1.0;   ///< on top of --drive-scale
  std::string variant;            ///< human label of the change from the preset
  double cycles = 0.0;
  int pngs = 1;            ///< snapshots evenly spread over the run (the last at the end)
  bool distribu = false;   ///< full/empty windows, residence, spectra...
  bool reference = false;  ///< the single-compartment reference of distribu
};

struct EdResult {
  EdSpec spec;
  SimConfig config;
  std::string paper;
  double R = kNaN;
  std::uint64_t seed = 0;
  std::uint64_t events = 0;
  double cycles_done = 0.0;
  double wall = 0.0;
  std::string error;
  bool regime_ok = false;
  SeriesRegime regime;
  std::string regime_error;
  std::vector<double> temperature;  ///< per species, whole box
  std::vector<double> vx_rms;       ///< per species, whole box
  double light_left_mean = kNaN, heavy_left_mean = kNaN;
  /// Net changes of the left counts summed over samples, per 1000 cycles
  /// (a lower bound of the barrier crossings): ~0 means a frozen population.
  double light_moves = kNaN, heavy_moves = kNaN;
  LeadLag lead;       ///< light first, heavy following
  ojson extra;        ///< distribu: residence, spectra, fits, profiles, dK
  Profiles profiles;  ///< reference: whole box profiles
};

struct MfSpec {
  std::string figure;
  std::string stem;
  std::string preset;
  std::vector<std::string> sets;
  std::string variant;
  double R = kNaN;
  bool write_series = true;
};

struct MfResult {
  MfSpec spec;
  std::string paper;
  double R_MF = kNaN;
  std::string regime;
  bool converged = false;
  double period = 0.0, amplitude = 0.0, t_end = 0.0;
  double wall = 0.0;
  std::string error;
};

struct PhaseResult {
  std::string name;
  std::string paper;
  int nx = 0, ny = 0, runs = 0;
  double wall = 0.0;
  std::string error;
  std::vector<std::string> statements;  ///< measured statements for the report
  std::vector<std::string> verdicts;
};

double rms_of(const Histogram& h) {
  double n = 0.0, s2 = 0.0;
  const double w = (h.hi - h.lo) / static_cast<double>(h.counts.size());
  for (std::size_t i = 0; i < h.counts.size(); ++i) {
    const double v = h.lo + (i + 0.5) * w;
    n += h.counts[i];
    s2 += h.counts[i] * v * v;
  }
  return n > 0 ? std::sqrt(s2 / n) : kNaN;
}

/// "Light first, heavy following": at each switch of the hardened heavy
/// signal (80 % / 20 % of the heavy grains on the left), the heavy left
/// fraction's last crossing of 1/2 is compared with the light fraction's
/// crossing of 1/2 in the same direction nearest to it in time (before or
/// after). Returns {switches, light first, median lag in cycles}.

LeadLag light_heavy_lag(const OccupationSeries& s) {
  LeadLag out;
  if (s.compartments != 2 || s.species != 2 || s.cycle.size() != s.size() || s.size() < 2)
    return out;
  const std::vector<double> fl = left_fraction(s, 0), fh = left_fraction(s, 1);
  std::vector<double> up, down;
  for (std::size_t j = 1; j < fl.size(); ++j) {
    if (fl[j - 1] < 0.5 && fl[j] >= 0.5) up.push_back(s.cycle[j]);
    if (fl[j - 1] > 0.5 && fl[j] <= 0.5) down.push_back(s.cycle[j]);
  }
  std::vector<double> lags;
  int state = 0, cross_i = -1;
  bool cross_up = false;
  for (std::size_t i = 1; i < fh.size(); ++i) {
    if (fh[i - 1] < 0.5 && fh[i] >= 0.5) cross_i = static_cast<int>(i), cross_up = true;
    if (fh[i - 1] > 0.5 && fh[i] <= 0.5) cross_i = static_cast<int>(i), cross_up = false;
    const int now = fh[i] >= 0.8 ? 1 : fh[i] <= 0.2 ? -1 : 0;
    if (now == 0 || now == state) continue;
    if (state != 0 && cross_i >= 0) {
      const std::vector<double>& a = cross_up ? up : down;
      const double tc = s.cycle[cross_i];
      const auto k = std::lower_bound(a.begin(), a.end(), tc) - a.begin();
      double best = kNaN;
      for (auto m : {k - 1, k}) {
        if (m < 0 || m >= static_cast<long>(a.size())) continue;
        if (!std::isfinite(best) || std::fabs(a[m] - tc) < std::fabs(best - tc)) best = a[m];
      }
      if (std::isfinite(best)) {
        lags.push_back(tc - best);
        if (tc - best > 0) ++out.light_first;
      }
    }
    state = now;
  }
  out.switches = static_cast<int>(lags.size());
  if (!lags.empty()) {
    std::sort(lags.begin(), lags.end());
    out.median_lag = lags[lags.size() / 2];
  }
  return out;
}

void add_into(Histogram& acc, const Histogram& cur, const Histogram& prev) {
  if (acc.counts.empty()) {
    acc.lo = cur.lo;
    acc.hi = cur.hi;
    acc.counts.assign(cur.counts.size(), 0.0);
  }
  for (std::size_t i = 0; i < cur.counts.size(); ++i)
    acc.counts[i] += cur.counts[i] - prev.counts[i];
  acc.underflow += cur.underflow - prev.underflow;
  acc.overflow += cur.overflow - prev.overflow;
}

/// Rescaled distribution and fit as JSON, plus the rows of its CSV.
ojson fit_json(const RescaledDistribution& d, const VelocityFit* f, const std::string& err) {
  ojson j{{"v_rms", d.v_rms}, {"samples", d.samples}};
  if (f) {
    j["fit"] = {{"A", f->law.A},     {"beta", f->law.beta},     {"lambda", f->law.lambda},
                {"A_err", f->A_err}, {"beta_err", f->beta_err}, {"lambda_err", f->lambda_err},
                {"chi2", f->chi2},   {"dof", f->dof},           {"converged", f->converged}};
  } else {
    j["fit"] = nullptr;
    j["fit_error"] = err;
  }
  return j;
}

RescaledDistribution combine(const RescaledDistribution& a, const RescaledDistribution& b) {
  RescaledDistribution c = a;
  c.u.insert(c.u.end(), b.u.begin(), b.u.end());
  c.counts.insert(c.counts.end(), b.counts.begin(), b.counts.end());
  c.density.insert(c.density.end(), b.density.begin(), b.density.end());
  c.error.insert(c.error.end(), b.error.begin(), b.error.end());
  c.samples = a.samples + b.samples;
  c.v_rms = kNaN;
  return c;
}

// ------------------------------------------------------------ ED execution

SimConfig build_config(const EdSpec& spec, const PresetStore& store, const ReproduceOptions& opt,
                       std::string& paper) {
  nlohmann::json doc = store.load(spec.preset);
  paper = doc.value("paper", std::string());
  for (const std::string& s : spec.sets) apply_assignment(doc, s);
  if (opt.seed) doc["seed"] = *opt.seed;
  const double scale = opt.drive_scale * spec.amplitude_scale;
  if (scale != 1.0) doc["drive"]["amplitude"] = doc["drive"]["amplitude"].get<double>() * scale;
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
    std::vector<double> row{s.t[i], s.cycle.empty() ? kNaN : s.cycle[i]};
    for (int a = 0; a < s.compartments; ++a)
      for (int mu = 0; mu < s.species; ++mu) row.push_back(s.count(i, a, mu));
    rows.push_back(row);
  }
  return rows;
}

std::string series_header(int compartments, int species) {
  std::string h = "t,cycle";
  for (int a = 0; a < compartments; ++a) {
    std::string side("c");
    side += std::to_string(a + 1);
    if (compartments == 2) side = a == 0 ? "left" : "right";
    for (int mu = 0; mu < species; ++mu) h += "," + side + "_" + std::to_string(mu + 1);
  }
  return h;
}

/// The distribu analyses on the finished run (see the header comment).
struct DistribuAcc {
  Histogram vx[2][2];                                ///< [full=0 / empty=1][species]
  std::vector<std::vector<double>> n_full, ke_full;  ///< [species][bin]
  double looks_full = 0.0;
  std::vector<FullCompartmentSample> kt;
  double windows_full = 0, windows_split = 0;
};

void distribu_window(DistribuAcc& acc, const Observables& prev, const Observables& cur,
                     const std::vector<OccupationSample>& window, double duration) {
  if (window.empty()) return;
  const WindowSplit split = split_window(window, prev.collisions, cur.collisions, duration);
  if (split.full < 0) {
    ++acc.windows_split;
    return;
  }
  ++acc.windows_full;
  const int full = split.full;
  for (int side = 0; side < 2; ++side) {
    const int c = side == 0 ? full : 1 - full;
    for (int mu = 0; mu < 2; ++mu) add_into(acc.vx[side][mu], cur.vx[c][mu], prev.vx[c][mu]);
  }
  const Profiles& pc = cur.profiles_by_compartment[full];
  const Profiles& pp = prev.profiles_by_compartment[full];
  const double sc = static_cast<double>(cur.samples), sp = static_cast<double>(prev.samples);
  if (acc.n_full.empty()) {
    acc.n_full.assign(2, std::vector<double>(pc.z.size(), 0.0));
    acc.ke_full = acc.n_full;
  }
  for (int mu = 0; mu < 2; ++mu) {
    for (std::size_t b = 0; b < pc.z.size(); ++b) {
      const double nc = pc.density[mu][b] * sc, np = pp.density[mu][b] * sp;
      acc.n_full[mu][b] += nc - np;
      acc.ke_full[mu][b] += pc.temperature[mu][b] * nc - pp.temperature[mu][b] * np;
    }
  }
  acc.looks_full += sc - sp;
  acc.kt.push_back(split.sample);
}

ojson distribu_analyses(const EdResult& r, const OccupationSeries& series, const DistribuAcc& acc,
                        const Observables& obs, const fs::path& dir) {
  ojson j;
  const std::string stem = r.spec.stem;
  const double n2 = r.config.species[1].count;
  // Centre-of-mass histogram.
  {
    const Histogram& h = obs.center_of_mass_x;
    double n = h.underflow + h.overflow;
    for (double c : h.counts) n += c;
    const double w = (h.hi - h.lo) / h.counts.size();
    std::vector<std::vector<double>> rows;
    for (std::size_t i = 0; i < h.counts.size(); ++i)
      rows.push_back({h.lo + (i + 0.5) * w, h.counts[i], n > 0 ? h.counts[i] / (n * w) : 0.0});
    write_csv(dir / (stem + "_com_x.csv"), "x_cm,count,density", rows);
    // Double peak: the largest bins on each side versus the middle.
    const std::size_t m = h.counts.size();
    double left = 0, right = 0, mid = 0;
    for (std::size_t i = 0; i < m; ++i) {
      if (i < m / 2)
        left = std::max(left, h.counts[i]);
      else
        right = std::max(right, h.counts[i]);
    }
    for (std::size_t i = m / 2 - m / 40; i < m / 2 + m / 40; ++i) mid += h.counts[i];
    mid /= 2.0 * (m / 40);
    j["com_x"] = {{"peak_left", left},
                  {"peak_right", right},
                  {"middle", mid},
                  {"double_peaked", mid < 0.5 * std::min(left, right)}};
  }
  // Residence times (clock: cycles).
  const HardenedSignal h = harden(series, 1, 0.8, true);
  const std::vector<ResidenceInterval> iv = residence_intervals(h);
  const ExponentialFit fit = fit_exponential(iv);
  const std::vector<double> times = complete_times(iv);
  {
    std::vector<std::vector<double>> rows;
    for (const ResidenceInterval& x : iv)
      rows.push_back({x.start, x.end, x.duration(), x.side == Side::kLeft ? 0.0 : 1.0,
                      x.censored_start || x.censored_end ? 1.0 : 0.0});
    write_csv(dir / (stem + "_residence_times.csv"),
              "start_cycle,end_cycle,duration_cycles,side_right,censored", rows);
    ojson res{{"threshold", 0.8},
              {"clock", "cycles"},
              {"complete", fit.complete},
              {"mean", num(fit.mean)},
              {"ci95", {num(fit.ci_lo), num(fit.ci_hi)}},
              {"std_error", num(fit.std_error)},
              {"sample_mean", num(fit.sample_mean)},
              {"cv", num(fit.cv)}};
    if (times.size() >= 2) {
      const Histogram hist = residence_histogram(times, 12);
      const std::vector<double> e =
          exponential_expected_counts(hist, static_cast<double>(times.size()), fit.mean);
      std::vector<std::vector<double>> hr;
      const double w = (hist.hi - hist.lo) / hist.counts.size();
      for (std::size_t i = 0; i < hist.counts.size(); ++i)
        hr.push_back({hist.lo + i * w, hist.lo + (i + 1) * w, hist.counts[i], e[i]});
      write_csv(dir / (stem + "_residence_hist.csv"), "lo_cycles,hi_cycles,count,exponential_fit",
                hr);
    }
    j["residence"] = res;
  }
  // Spectrum of the hardened N2 (left) against the synthetic dichotomic signal.
  if (h.first_decided < h.t.size() && h.t.size() - h.first_decided >= 64 &&
      std::isfinite(fit.mean)) {
    const std::vector<double> x = hardened_values(h, n2, 0.0);
    const std::vector<double> t(h.t.begin() + h.first_decided, h.t.end());
    const double dt = uniform_step(t);
    const Spectrum sp = welch_psd(x, dt);
    const Spectrum syn = welch_psd(synthetic_dichotomic(x.size(), dt, fit.mean, 0.0, n2, 1), dt);
    std::vector<std::vector<double>> rows;
    double ratio_sum = 0;
    int ratio_n = 0;
    for (std::size_t k = 0; k < sp.f.size(); ++k) {
      const double lor = telegraph_lorentzian(sp.f[k], n2, fit.mean);
      rows.push_back(
          {sp.f[k], sp.psd[k], syn.psd[k], lor, telegraph_sampled_psd(sp.f[k], n2, fit.mean, dt)});
      if (k >= 1 && k <= 32 && syn.psd[k] > 0 && sp.psd[k] > 0) {
        ratio_sum += std::log(sp.psd[k] / syn.psd[k]);
        ++ratio_n;
      }
    }
    write_csv(dir / (stem + "_spectrum.csv"),
              "f_per_cycle,psd_hardened,psd_synthetic,lorentzian,lorentzian_sampled", rows);
    j["spectrum"] = {{"segment", sp.segment},
                     {"segments", sp.segments},
                     {"mean_log_ratio_low_f", ratio_n ? num(ratio_sum / ratio_n) : ojson(nullptr)},
                     {"note", "mean of ln(P_hardened/P_synthetic) over the 32 lowest bins"}};
  } else {
    j["spectrum"] = nullptr;
  }
  // Velocity distributions, full/empty.
  {
    ojson vj;
    std::vector<std::vector<double>> rows;
    std::vector<RescaledDistribution> dists(4);
    bool ok[4] = {false, false, false, false};
    const char* side_name[2] = {"full", "empty"};
    for (int side = 0; side < 2; ++side) {
      for (int mu = 0; mu < 2; ++mu) {
        const Histogram& hh = acc.vx[side][mu];
        const std::string key = std::string(side_name[side]) + "_" + r.config.species[mu].name;
        double n = 0;
        for (double c : hh.counts) n += c;
        if (hh.counts.empty() || n < 100) {
          vj[key] = {{"v_rms", nullptr}, {"fit", nullptr}, {"fit_error", "too few samples"}};
          continue;
        }
        RescaledDistribution d = rescale_histogram(hh, hh.underflow + hh.overflow);
        dists[side * 2 + mu] = d;
        ok[side * 2 + mu] = true;
        try {
          const VelocityFit f = fit_velocity_law(d);
          vj[key] = fit_json(d, &f, "");
        } catch (const std::exception& e) {
          vj[key] = fit_json(d, nullptr, e.what());
        }
        for (std::size_t i = 0; i < d.u.size(); ++i)
          rows.push_back({double(side), double(mu), d.u[i], d.density[i], d.error[i], d.v_rms});
      }
    }
    if (ok[0] && ok[1]) {
      const RescaledDistribution both = combine(dists[0], dists[1]);
      try {
        const VelocityFit f = fit_velocity_law(both);
        vj["full_both"] = fit_json(both, &f, "");
      } catch (const std::exception& e) {
        vj["full_both"] = fit_json(both, nullptr, e.what());
      }
    }
    write_csv(dir / (stem + "_vx.csv"), "side_empty,species,u,density,error,v_rms", rows);
    j["velocity"] = vj;
  }
  // Profiles of the full compartment.
  {
    ojson pj;
    std::vector<std::vector<double>> rows;
    if (!acc.n_full.empty() && acc.looks_full > 0) {
      const Profiles& ref = obs.profiles_by_compartment[0];
      const double width = r.config.box.width / 2.0;
      const double z_bin = ref.z.size() > 1 ? ref.z[1] - ref.z[0] : 1.0;
      Profiles full;
      full.z = ref.z;
      full.density.assign(2, std::vector<double>(ref.z.size(), 0.0));
      full.temperature = full.density;
      for (int mu = 0; mu < 2; ++mu) {
        for (std::size_t b = 0; b < ref.z.size(); ++b) {
          full.density[mu][b] = acc.n_full[mu][b] / acc.looks_full;
          full.temperature[mu][b] =
              acc.n_full[mu][b] > 0 ? acc.ke_full[mu][b] / acc.n_full[mu][b] : 0.0;
        }
      }
      (void)width;
      (void)z_bin;
      j["profiles_full"] = {
          {"z", full.z}, {"density", full.density}, {"temperature", full.temperature}};
    }
    j["profiles_note"] = "number per unit area (cm^-2) and <m v^2/2> (erg) per z bin of one sigma";
  }
  // dK1, dK2 against N~.
  {
    std::vector<std::vector<double>> rows;
    ojson kj = ojson::array();
    try {
      const std::vector<KTBin> bins =
          bin_by_light_count(acc.kt, r.config.species[0].mass, r.config.species[1].mass,
                             r.config.restitution.r, KTConvention::kPrinted);
      for (const KTBin& b : bins) {
        // N~ = 0 has no light temperature: only the printed bin's dE22 exists there.
        const std::optional<KTBalance> pc = per_collision_balance(
            b, r.config.species[0].mass, r.config.species[1].mass, r.config.restitution.r);
        rows.push_back({double(b.light), double(b.samples), b.duration, b.T1, b.T2, b.M11, b.M12,
                        b.M22, b.balance.dK1, b.balance.dK2, pc ? pc->dK1 : kNaN,
                        pc ? pc->dK2 : kNaN});
        kj.push_back(ojson(kt_bin_json(b, pc)));
      }
    } catch (const std::exception& e) {
      kj = {{"error", e.what()}};
    }
    write_csv(dir / (stem + "_dK.csv"),
              "N_light_full,windows,seconds,T1,T2,M11_per_s,M12_per_s,M22_per_s,dK1_printed,"
              "dK2_printed,dK1_per_collision_erg,dK2_per_collision_erg",
              rows);
    j["dK"] = kj;
  }
  j["windows_full"] = acc.windows_full;
  j["windows_split"] = acc.windows_split;
  return j;
}

EdResult run_ed(const EdSpec& spec, const PresetStore& store, const ReproduceOptions& opt) {
  EdResult r;
  r.spec = spec;
  const auto start = std::chrono::steady_clock::now();
  try {
    r.config = build_config(spec, store, opt, r.paper);
    r.seed = r.config.seed;
    r.R = control_parameter_R(r.config);
    Simulation sim(r.config);
    const double nu = r.config.drive.frequency;
    const double window = spec.distribu ? opt.window_cycles : std::max(1.0, spec.cycles / 200.0);
    const double discard = spec.distribu ? std::min(1000.0, 0.05 * spec.cycles) : 0.0;
    std::vector<OccupationSample> all;
    DistribuAcc acc;
    Observables prev = sim.observables();
    int png_done = 0;
    for (double c = 0.0; c < spec.cycles;) {
      const double c_next = std::min(spec.cycles, c + window);
      try {
        sim.advance(c_next / nu);
      } catch (const StalledError& e) {
        r.error = std::string("stalled at cycle ") + fmt(sim.cycle(), 6) + ": " + e.what();
        break;
      }
      std::vector<OccupationSample> w = sim.take_samples();
      if (spec.distribu) {
        Observables cur = sim.observables();
        if (c >= discard) distribu_window(acc, prev, cur, w, (c_next - c) / nu);
        prev = std::move(cur);
      }
      all.insert(all.end(), std::make_move_iterator(w.begin()), std::make_move_iterator(w.end()));
      c = c_next;
      if (spec.pngs > 1 && png_done < spec.pngs - 1 &&
          c >= spec.cycles * (png_done + 1) / spec.pngs) {
        ++png_done;
        write_png(opt.out / (spec.stem + "_" + std::to_string(png_done) + ".png"), sim.snapshot());
      }
    }
    r.events = sim.events();
    r.cycles_done = sim.cycle();
    write_png(opt.out / (spec.stem + ".png"), sim.snapshot());
    const Observables obs = sim.observables();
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
    const OccupationSeries series = series_from_samples(all);
    write_csv(opt.out / (spec.stem + "_series.csv"),
              series_header(series.compartments, series.species), series_rows(series));
    if (series.compartments == 2 && series.size() > 0) {
      const std::vector<double> fl = left_fraction(series, 0), fh = left_fraction(series, 1);
      double sl = 0, sh = 0;
      for (std::size_t i = 0; i < fl.size(); ++i) sl += fl[i], sh += fh[i];
      r.light_left_mean = sl / fl.size();
      r.heavy_left_mean = sh / fh.size();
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
      r.lead = light_heavy_lag(series);
      try {
        r.regime = classify_regime(series, -1, {}, true);
        r.regime_ok = true;
      } catch (const std::exception& e) {
        r.regime_error = e.what();
      }
    }
    if (spec.distribu && series.compartments == 2)
      r.extra = distribu_analyses(r, series, acc, obs, opt.out);
    if (spec.reference) r.profiles = obs.profiles;
  } catch (const std::exception& e) {
    if (r.error.empty()) r.error = e.what();
  }
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ojson j{{"figure", spec.figure},
          {"stem", spec.stem},
          {"preset", spec.preset},
          {"variant", spec.variant},
          {"sets", spec.sets},
          {"drive_scale", opt.drive_scale * spec.amplitude_scale},
          {"paper", r.paper},
          {"seed", r.seed},
          {"cycles", r.cycles_done},
          {"events", r.events},
          {"wall_seconds", r.wall},
          {"R", num(r.R)},
          {"drive",
           {{"waveform", to_string(r.config.drive.waveform)},
            {"amplitude_cm", r.config.drive.amplitude},
            {"frequency_hz", r.config.drive.frequency}}},
          {"temperature_erg", r.temperature},
          {"vx_rms_cm_s", r.vx_rms},
          {"left_fraction_mean", {num(r.light_left_mean), num(r.heavy_left_mean)}},
          {"left_count_changes_per_1000_cycles", {num(r.light_moves), num(r.heavy_moves)}},
          {"light_first",
           {{"heavy_switches", r.lead.switches},
            {"light_crossed_first", r.lead.light_first},
            {"median_lag_cycles", num(r.lead.median_lag)}}},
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
  if (!r.extra.is_null()) j["analyses"] = r.extra;
  if (spec.reference) {
    j["profiles"] = {{"z", r.profiles.z},
                     {"density", r.profiles.density},
                     {"temperature", r.profiles.temperature}};
  }
  try {
    write_json(opt.out / (spec.stem + ".json"), j);
  } catch (const std::exception& e) {
    if (r.error.empty()) r.error = e.what();
  }
  return r;
}

// ------------------------------------------------------------ MF execution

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
    std::vector<std::vector<double>> rows;
    const int K = model.compartments(), S = model.species();
    const RegimeResult rr = classify_run(model, o, [&](double t, const double* y) {
      std::vector<double> row{t};
      for (int a = 0; a < K; ++a)
        for (int mu = 0; mu < S; ++mu) row.push_back(model.n(y, a, mu));
      for (int a = 0; a < K; ++a)
        for (int mu = 0; mu < S; ++mu) row.push_back(model.T(y, a, mu));
      rows.push_back(row);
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
            std::string side("c");
            side += std::to_string(a + 1);
            if (a == 0) side = "left";
            if (a == K - 1) side = "right";
            header.append(",").append(q).append("_").append(side).append("_");
            header.append(std::to_string(mu + 1));
          }
      write_csv(opt.out / (spec.stem + "_series.csv"), header, rows);
      ojson j{{"figure", spec.figure},
              {"preset", spec.preset},
              {"sets", spec.sets},
              {"paper", r.paper},
              {"summary", regime_summary_json(model, rr)}};
      write_json(opt.out / (spec.stem + ".json"), j);
    }
  } catch (const std::exception& e) {
    r.error = e.what();
  }
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

// --------------------------------------------------------- phase execution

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
    const PhaseDiagram d = compute_phase_diagram(sweep);
    r.nx = sweep.nx;
    r.ny = sweep.ny;
    r.runs = d.runs;
    write_json(opt.out / (name + ".json"), phase_diagram_json(d));
    std::vector<std::vector<double>> grid;
    auto code = [](Regime g) {
      return g == Regime::kSymmetric ? 0.0 : g == Regime::kOscillating ? 1.0 : 2.0;
    };
    for (const GridPoint& g : d.grid)
      grid.push_back({g.x, g.R, code(g.regime), g.converged ? 1.0 : 0.0, g.period, g.amplitude,
                      g.lead_re, g.lead_im});
    write_csv(opt.out / (name + "_grid.csv"),
              "x,R_MF,regime_0sym_1osc_2asym,converged,period,amplitude,lead_re,lead_im", grid);
    std::vector<std::vector<double>> lines;
    for (const TransitionPoint& t : d.transitions)
      lines.push_back({t.x, t.R, t.R_lo, t.R_hi, code(t.below), code(t.above), t.period_near,
                       t.amplitude_near});
    write_csv(opt.out / (name + "_lines.csv"),
              "x,R_MF,R_lo,R_hi,below_0sym_1osc_2asym,above,period_near,amplitude_near", lines);
    std::vector<std::vector<double>> stab;
    for (const StabilityPoint& s : d.stability)
      stab.push_back({s.x, s.R, s.kind == "hopf" ? 1.0 : 0.0, s.omega, s.loses ? 1.0 : 0.0});
    write_csv(opt.out / (name + "_stability.csv"), "x,R_MF,hopf1_pitchfork0,omega,loses", stab);
    // Statements: which x columns have an oscillating band.
    std::vector<double> osc_x;
    for (std::size_t ix = 0; ix < d.xs.size(); ++ix) {
      bool osc = false;
      for (std::size_t iy = 0; iy < d.Rs.size(); ++iy)
        osc = osc || d.grid[iy * d.xs.size() + ix].regime == Regime::kOscillating;
      if (osc) osc_x.push_back(d.xs[ix]);
    }
    const std::string xn = sweep.axis == SweepAxis::kMassRatio ? "m2/m1" : "N2/N";
    if (osc_x.empty()) {
      r.statements.push_back("no oscillating grid point for " + xn + " in [" + fmt(d.xs.front()) +
                             ", " + fmt(d.xs.back()) + "]");
    } else {
      r.statements.push_back("oscillating band for " + xn + " in [" + fmt(osc_x.front()) + ", " +
                             fmt(osc_x.back()) + "] (" + std::to_string(osc_x.size()) + " of " +
                             std::to_string(d.xs.size()) + " columns)");
    }
    const bool first_clean = osc_x.empty() || osc_x.front() > d.xs.front();
    if (sweep.axis == SweepAxis::kMassRatio) {
      r.verdicts.push_back(first_clean ? "agrees: no oscillation at the smallest mass ratio"
                                       : "differs: oscillation already at the smallest mass ratio");
      const bool band3 = !osc_x.empty() && osc_x.front() <= 4.0 && osc_x.back() >= 6.0;
      r.verdicts.push_back(band3 ? "agrees: oscillatory band from m2/m1 ~ " + fmt(osc_x.front(), 2)
                                 : "differs: no band reaching from m2/m1 <~ 4 to >= 6");
    } else {
      const bool island =
          !osc_x.empty() && osc_x.front() > d.xs.front() && osc_x.back() < d.xs.back();
      r.verdicts.push_back(island ? "agrees: island of oscillation inside (" +
                                        fmt(d.xs.front(), 2) + ", " + fmt(d.xs.back(), 2) + ")"
                                  : "differs: oscillation not confined to an island");
    }
  } catch (const std::exception& e) {
    r.error = e.what();
  }
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

// ------------------------------------------------------------ task pool

void run_pool(std::vector<std::function<void()>>& tasks, int jobs) {
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (;;) {
      const std::size_t k = next.fetch_add(1);
      if (k >= tasks.size()) return;
      tasks[k]();
    }
  };
  std::vector<std::thread> pool;
  const int n = std::max(1, std::min<int>(jobs, static_cast<int>(tasks.size())));
  for (int i = 1; i < n; ++i) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
}

// ------------------------------------------------------------ report

std::string regime_cell(const EdResult& r) {
  if (!r.error.empty() && !r.regime_ok) return "error: " + r.error;
  if (!r.regime_ok) return "n/a (" + r.regime_error + ")";
  std::string s = std::string("**") + to_string(r.regime.regime) + "** (conf " +
                  fmt(r.regime.confidence, 2) + "; mean x " + fmt(r.regime.mean, 2) + ", std " +
                  fmt(r.regime.std_dev, 2) + ", decided " + fmt(r.regime.decided_fraction, 2) +
                  ", switches " + std::to_string(r.regime.switches) + "; heavy moves/1e3 cycles " +
                  fmt(r.heavy_moves, 3) + ")";
  if (r.lead.switches > 0)
    s += "; light crossed 1/2 first at " + std::to_string(r.lead.light_first) + " of " +
         std::to_string(r.lead.switches) + " heavy switches, median lead " +
         fmt(r.lead.median_lag, 3) + " cycles";
  if (r.heavy_moves < 1.0 && std::fabs(r.regime.mean) < 0.8)
    s += " **frozen: heavy grains no longer cross**";
  if (!r.error.empty()) s += "; " + r.error;
  return s;
}

std::string verdict(const EdResult& r) {
  const std::set<std::string> e = expected_labels(r.spec.preset);
  if (e.empty() || !r.regime_ok || r.spec.variant != "") return "";
  return e.count(to_string(r.regime.regime)) ? "agrees" : "differs";
}

std::string temps_cell(const EdResult& r) {
  std::string s;
  for (std::size_t mu = 0; mu < r.temperature.size(); ++mu) {
    if (mu) s += " / ";
    s += fmt(r.temperature[mu], 3);
  }
  s += " erg; v_x^rms ";
  for (std::size_t mu = 0; mu < r.vx_rms.size(); ++mu) {
    if (mu) s += " / ";
    s += fmt(r.vx_rms[mu], 3);
  }
  return s + " cm/s";
}

std::string run_cell(const EdResult& r) {
  return fmt(r.cycles_done, 6) + " cycles, seed " + std::to_string(r.seed) + ", " +
         fmt(static_cast<double>(r.events), 3) + " events, " + fmt(r.wall, 3) + " s";
}

}  // namespace

// ================================================================ public

std::vector<std::string> reproduce_all_figures() {
  return {"snapshot", "panels4", "panels4-freq", "panels4dp",      "distribu",   "mft_solut",
          "phase1",   "phase2",  "drive-scan",   "drive-variants", "regime-axis"};
}

double default_cycles(const std::string& figure) {
  if (figure == "distribu") return 100000.0;
  if (figure == "snapshot") return 5000.0;
  if (figure == "drive-scan" || figure == "drive-variants") return 5000.0;
  return 10000.0;  // panels4, panels4-freq, panels4dp
}

ReproduceSummary run_reproduction(const ReproduceOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  if (opt.out.empty()) throw std::invalid_argument("--out: an output directory is required");
  if (!(opt.drive_scale > 0.0) || !std::isfinite(opt.drive_scale))
    throw std::invalid_argument("--drive-scale = " + fmt(opt.drive_scale) +
                                ": allowed a finite number > 0");
  if (opt.cycles && !(*opt.cycles > 0.0))
    throw std::invalid_argument("--cycles = " + fmt(*opt.cycles) + ": allowed > 0");
  if (!(opt.window_cycles > 0.0))
    throw std::invalid_argument("window_cycles = " + fmt(opt.window_cycles) + ": allowed > 0");
  const std::vector<std::string> all = reproduce_all_figures();
  // Resolve the figure list: figures, or single panels.
  std::vector<std::string> figures;        // whole figures, in catalogue order
  std::vector<std::string> single_panels;  // e.g. panels4-C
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
  fs::create_directories(opt.out);
  const PresetStore store(opt.presets_dir.empty() ? default_presets_dir() : opt.presets_dir);
  const int jobs = opt.jobs > 0 ? opt.jobs : std::max(1u, std::thread::hardware_concurrency());

  // Specs.
  std::vector<EdSpec> ed;
  std::vector<MfSpec> mf;
  auto cyc = [&](const std::string& fig) { return opt.cycles ? *opt.cycles : default_cycles(fig); };
  auto add_panel = [&](const std::string& preset) {
    const std::string fig = figure_of_panel(preset);
    if (fig == "mft_solut") {
      mf.push_back({fig, preset, preset, {}, "", kNaN, true});
    } else {
      EdSpec s;
      s.figure = fig;
      s.stem = preset;
      s.preset = preset;
      s.cycles = cyc(fig);
      ed.push_back(s);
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
      ed.push_back(s);
    } else if (f == "distribu") {
      EdSpec s;
      s.figure = s.stem = s.preset = f;
      s.cycles = cyc(f);
      s.distribu = true;
      ed.push_back(s);
      EdSpec ref = s;
      ref.stem = "distribu_reference";
      ref.distribu = false;
      ref.reference = true;
      ref.variant = "compartments = 1, width Lx/2";
      ref.cycles = std::min(s.cycles, 20000.0);
      ed.push_back(ref);
    } else if (f == "drive-scan") {
      for (const std::string& p : kPanels) {
        for (double F : kDriveScan) {
          if (F == 1.0 && opt.drive_scale == 1.0 &&
              std::find(figures.begin(), figures.end(), "panels4") != figures.end())
            continue;  // the same run as panels4
          EdSpec s;
          s.figure = f;
          s.preset = "panels4-" + p;
          s.stem = "drive-scan_" + p + "_F" + fmt(F, 3);
          s.amplitude_scale = F;
          s.variant = "amplitude x " + fmt(F, 3);
          s.cycles = cyc(f);
          ed.push_back(s);
        }
      }
    } else if (f == "drive-variants") {
      for (const std::string p : {"C", "D"}) {
        for (const auto& [tag, set] : std::vector<std::pair<std::string, std::string>>{
                 {"sawtooth", "drive.waveform=sawtooth"},
                 {"sine", "drive.waveform=sine"},
                 {"base-r0.8", "restitution.base=0.8"}}) {
          EdSpec s;
          s.figure = f;
          s.preset = "panels4-" + p;
          s.stem = "drive-variants_" + p + "_" + tag;
          s.sets = {set};
          s.variant = set;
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

  std::vector<EdResult> ed_res(ed.size());
  std::vector<MfResult> mf_res(mf.size());
  std::vector<PhaseResult> ph_res;
  std::vector<std::string> phases;
  for (const std::string& f : figures)
    if (f == "phase1" || f == "phase2") phases.push_back(f);
  ph_res.resize(phases.size());
  std::mutex log_mu;
  auto log = [&](const std::string& s) {
    if (!opt.progress) return;
    std::lock_guard<std::mutex> lock(log_mu);
    const double w = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "gransim reproduce: [%7.1f s] %s\n", w, s.c_str());
  };
  std::vector<std::function<void()>> tasks;
  for (std::size_t k = 0; k < ed.size(); ++k) {
    tasks.push_back([&, k] {
      ed_res[k] = run_ed(ed[k], store, opt);
      const EdResult& r = ed_res[k];
      log(ed[k].stem + ": " + (r.regime_ok ? to_string(r.regime.regime) : "no label") + ", " +
          run_cell(r) + (r.error.empty() ? "" : " ERROR " + r.error));
    });
  }
  for (std::size_t k = 0; k < phases.size(); ++k) {
    tasks.push_back([&, k] {
      ph_res[k] = run_phase(phases[k], store, opt, 1);
      log(phases[k] + ": " + std::to_string(ph_res[k].runs) + " runs, " + fmt(ph_res[k].wall) +
          " s" + (ph_res[k].error.empty() ? "" : " ERROR " + ph_res[k].error));
    });
  }
  for (std::size_t k = 0; k < mf.size(); ++k) {
    tasks.push_back([&, k] {
      mf_res[k] = run_mf(mf[k], store, opt);
      log(mf[k].stem + ": " + mf_res[k].regime +
          (mf_res[k].error.empty() ? "" : " ERROR " + mf_res[k].error));
    });
  }
  run_pool(tasks, jobs);

  // Regime axis: mean-field points at the event-driven R's (same counts and masses).
  const bool axis = std::find(figures.begin(), figures.end(), "regime-axis") != figures.end();
  std::vector<MfResult> axis_mf;
  if (axis) {
    std::vector<MfSpec> specs;
    std::set<std::string> seen;
    for (const EdResult& r : ed_res) {
      if (!std::isfinite(r.R) || r.spec.reference || r.config.species.size() != 2) continue;
      const double ratio = r.config.species[1].mass / r.config.species[0].mass;
      const std::string key = fmt(r.R, 4) + "/" + fmt(ratio, 3);
      if (!seen.insert(key).second) continue;
      MfSpec s;
      s.figure = "regime-axis";
      s.stem = "axis";
      s.preset = "mft_solut-B";
      // The mean-field convention's counts (mft_solut: 70/20), the run's mass ratio.
      s.sets = {"R_MF=" + fmt(r.R, 6), "species.1.mass=" + fmt(ratio, 6)};
      s.variant = "m2/m1 = " + fmt(ratio, 3);
      s.R = r.R;
      s.write_series = false;
      specs.push_back(s);
    }
    axis_mf.resize(specs.size());
    std::vector<std::function<void()>> t2;
    for (std::size_t k = 0; k < specs.size(); ++k)
      t2.push_back([&, k] { axis_mf[k] = run_mf(specs[k], store, opt); });
    run_pool(t2, jobs);
    std::vector<std::vector<double>> rows;
    ojson aj = ojson::array();
    auto code = [](const std::string& s) {
      return s == "symmetric"     ? 0.0
             : s == "bistable"    ? 1.0
             : s == "oscillating" ? 2.0
             : s == "asymmetric"  ? 3.0
                                  : kNaN;
    };
    for (const EdResult& r : ed_res) {
      if (!r.regime_ok) continue;
      const double ratio = r.config.species[1].mass / r.config.species[0].mass;
      rows.push_back({0.0, r.R, ratio, code(to_string(r.regime.regime)), r.regime.confidence});
      aj.push_back({{"model", "event-driven"},
                    {"run", r.spec.stem},
                    {"R", r.R},
                    {"m2_m1", ratio},
                    {"regime", to_string(r.regime.regime)},
                    {"confidence", r.regime.confidence}});
    }
    for (const MfResult& m : axis_mf) {
      if (!m.error.empty()) continue;
      const double ratio = std::stod(m.spec.variant.substr(m.spec.variant.find('=') + 1));
      rows.push_back({1.0, m.R_MF, ratio, code(m.regime), m.converged ? 1.0 : 0.5});
      aj.push_back({{"model", "mean-field"},
                    {"R", m.R_MF},
                    {"m2_m1", ratio},
                    {"regime", m.regime},
                    {"converged", m.converged},
                    {"period_tau_s", m.period}});
    }
    write_csv(opt.out / "regime_axis.csv",
              "model_0ed_1mf,R,m2_m1,regime_0sym_1bist_2osc_3asym,confidence", rows);
    write_json(opt.out / "regime_axis.json", aj);
  }

  // ---------------------------------------------------------------- report
  ReproduceSummary sum;
  std::ostringstream md;
  md << "# Reproduction report\n\n";
  md << "Generated by `gransim reproduce`";
  if (opt.cycles) md << " --cycles " << fmt(*opt.cycles, 8);
  if (opt.drive_scale != 1.0) md << " --drive-scale " << fmt(opt.drive_scale, 6);
  md << " (" << jobs
     << " jobs). Regime labels are those of `core/regime.h` (symmetric, bistable, "
        "asymmetric, oscillating) on the heavy species' left fraction, first 10 % of samples "
        "dropped; the mean-field labels are those of `core/mean_field_analysis.h`.";
  if (opt.drive_scale != 1.0)
    md << " **The drive amplitude of every event-driven run is multiplied by "
       << fmt(opt.drive_scale, 4) << " (R divided by " << fmt(opt.drive_scale * opt.drive_scale, 4)
       << "): these are not the printed parameters.**";
  md << "\n\n";
  auto ed_table = [&](const std::string& fig, const std::string& title) {
    bool any = false;
    for (const EdResult& r : ed_res) any = any || (r.spec.figure == fig && !r.spec.reference);
    if (!any) return;
    md << "## " << title << "\n\n";
    md << "| run | R | paper | measured regime | verdict | T light / heavy; v_x^rms light / heavy "
          "| run |\n";
    md << "| --- | --- | --- | --- | --- | --- | --- |\n";
    for (const EdResult& r : ed_res) {
      if (r.spec.figure != fig || r.spec.reference) continue;
      md << "| " << r.spec.stem << (r.spec.variant.empty() ? "" : " (" + r.spec.variant + ")")
         << " | " << fmt(r.R, 3) << " | "
         << (r.spec.variant.empty() ? r.paper : "(not a paper panel)") << " | " << regime_cell(r)
         << " | " << verdict(r) << " | " << temps_cell(r) << " | " << run_cell(r) << " |\n";
    }
    md << "\n";
  };
  for (const std::string& f : figures) {
    if (f == "snapshot") ed_table("snapshot", "snapshot");
    if (f == "panels4")
      ed_table("panels4", "panels4 (m2/m1 = 8, nu = 47 Hz, Lx = 160, 120, 80, 62 sigma)");
    if (f == "panels4-freq")
      ed_table("panels4-freq", "panels4-freq (Lx = 68 sigma, nu = 37, 47, 50, 52 Hz)");
    if (f == "panels4dp") ed_table("panels4dp", "panels4dp (m2/m1 = 2)");
    if (f == "drive-scan")
      ed_table("drive-scan",
               "drive-scan (not in the paper: panels4 with the amplitude times F, R / F^2)");
    if (f == "drive-variants")
      ed_table("drive-variants",
               "drive-variants (not in the paper: waveform and base restitution)");
    if (f == "distribu") {
      for (const EdResult& r : ed_res) {
        if (r.spec.figure != "distribu" || r.spec.reference) continue;
        md << "## distribu and its analyses (figresidence, figpdv, figprofili, figdeltaE)\n\n";
        md << "Run: " << run_cell(r) << ", R = " << fmt(r.R, 3) << ". " << temps_cell(r) << ".";
        if (!r.error.empty()) md << " **" << r.error << "**";
        md << "\n\n| quantity | paper | measured |\n| --- | --- | --- |\n";
        md << "| regime of N2 | plateaus for thousands of cycles, stochastic switching | "
           << regime_cell(r) << " |\n";
        const ojson& x = r.extra;
        if (x.is_object()) {
          const ojson& res = x["residence"];
          md << "| mean residence time (80 % of heavy) | about 6e3 T, exponential | ";
          if (res["mean"].is_number())
            md << fmt(res["mean"].get<double>(), 3) << " T (95 % CI "
               << fmt(res["ci95"][0].is_number() ? res["ci95"][0].get<double>() : kNaN, 3) << " - "
               << fmt(res["ci95"][1].is_number() ? res["ci95"][1].get<double>() : kNaN, 3) << "), "
               << res["complete"].get<int>() << " complete intervals, cv "
               << fmt(res["cv"].is_number() ? res["cv"].get<double>() : kNaN, 2)
               << " (1 for exponential)";
          else
            md << "no complete residence interval (" << res["complete"].get<int>() << ")";
          md << " |\n";
          md << "| spectrum of hardened N2 | no peak, close to the synthetic dichotomic signal | ";
          if (x["spectrum"].is_object() && x["spectrum"]["mean_log_ratio_low_f"].is_number())
            md << "mean ln(P/P_synthetic) over the 32 lowest bins "
               << fmt(x["spectrum"]["mean_log_ratio_low_f"].get<double>(), 2) << "; peak ratio "
               << fmt(r.regime_ok ? r.regime.peak_ratio : kNaN, 2);
          else
            md << "not computable (too few switches)";
          md << " |\n";
          md << "| centre-of-mass x histogram | double-peaked | "
             << (x["com_x"]["double_peaked"].get<bool>() ? "double-peaked" : "not double-peaked")
             << " (peaks " << fmt(x["com_x"]["peak_left"].get<double>()) << ", "
             << fmt(x["com_x"]["peak_right"].get<double>()) << ", middle "
             << fmt(x["com_x"]["middle"].get<double>()) << ") |\n";
          const ojson& v = x["velocity"];
          auto vcell = [&](const std::string& key) {
            if (!v.contains(key)) return std::string("n/a");
            const ojson& e = v[key];
            std::string s = e["v_rms"].is_number()
                                ? "v_rms " + fmt(e["v_rms"].get<double>(), 4) + " cm/s"
                                : std::string("rescaled per species");
            if (e["fit"].is_object())
              s += ", A " + fmt(e["fit"]["A"].get<double>(), 3) + ", beta " +
                   fmt(e["fit"]["beta"].get<double>(), 3) + ", lambda " +
                   fmt(e["fit"]["lambda"].get<double>(), 3);
            return s;
          };
          md << "| full, light | v_rms 38.29 cm/s; A 0.9, beta 1.38, lambda 1.14 (both species) | "
             << vcell("full_light") << " |\n";
          md << "| full, heavy | v_rms 22.12 cm/s | " << vcell("full_heavy") << " |\n";
          md << "| full, both species | A 0.9, beta 1.38, lambda 1.14 | " << vcell("full_both")
             << " |\n";
          md << "| empty, light | v_rms 59.44 cm/s; A 0.8, beta 1.1, lambda 1.35 | "
             << vcell("empty_light") << " |\n";
          md << "| empty, heavy | v_rms 32.40 cm/s; A 1.03, beta 1.6, lambda 0.98 | "
             << vcell("empty_heavy") << " |\n";
          // Profiles.
          const EdResult* ref = nullptr;
          for (const EdResult& q : ed_res)
            if (q.spec.reference) ref = &q;
          if (x.contains("profiles_full")) {
            const ojson& pf = x["profiles_full"];
            const std::vector<double> z = pf["z"].get<std::vector<double>>();
            const auto n = pf["density"].get<std::vector<std::vector<double>>>();
            const auto T = pf["temperature"].get<std::vector<std::vector<double>>>();
            const double hb = r.config.barrier.height;
            // Heavy hotter at base, crossover, peaks, light fraction above h.
            int base_bin = -1;
            for (std::size_t b = 0; b < z.size(); ++b)
              if (n[0][b] > 0 && n[1][b] > 0) {
                base_bin = int(b);
                break;
              }
            double cross = kNaN;
            bool seen_heavy = false;
            for (std::size_t b = 0; b < z.size(); ++b) {
              if (n[0][b] <= 0 || n[1][b] <= 0) continue;
              if (T[1][b] > T[0][b])
                seen_heavy = true;
              else if (seen_heavy && T[0][b] > T[1][b]) {
                cross = z[b];
                break;
              }
            }
            auto peak = [&](int mu) {
              return z[std::max_element(n[mu].begin(), n[mu].end()) - n[mu].begin()];
            };
            double above0 = 0, above1 = 0, refa0 = 0, refa1 = 0;
            for (std::size_t b = 0; b < z.size(); ++b)
              if (z[b] > hb) above0 += n[0][b], above1 += n[1][b];
            std::vector<std::vector<double>> rows;
            for (std::size_t b = 0; b < z.size(); ++b) {
              std::vector<double> row{z[b], n[0][b], n[1][b], T[0][b], T[1][b]};
              if (ref && ref->profiles.z.size() == z.size()) {
                row.insert(row.end(),
                           {ref->profiles.density[0][b], ref->profiles.density[1][b],
                            ref->profiles.temperature[0][b], ref->profiles.temperature[1][b]});
                if (z[b] > hb)
                  refa0 += ref->profiles.density[0][b], refa1 += ref->profiles.density[1][b];
              }
              rows.push_back(row);
            }
            write_csv(opt.out / "distribu_profiles.csv",
                      "z_cm,n1_full,n2_full,T1_full,T2_full,n1_ref,n2_ref,T1_ref,T2_ref", rows);
            md << "| T2(z) > T1(z) near the base | yes | "
               << (base_bin >= 0 ? (T[1][base_bin] > T[0][base_bin] ? "yes" : "no") : "n/a")
               << (base_bin >= 0
                       ? " (" + fmt(T[1][base_bin]) + " vs " + fmt(T[0][base_bin]) + " erg)"
                       : "")
               << " |\n";
            md << "| light hotter high up | yes | crossover at z = " << fmt(cross, 3) << " cm |\n";
            md << "| density peak of light above heavy | yes | light at z = " << fmt(peak(0), 3)
               << " cm, heavy at z = " << fmt(peak(1), 3) << " cm |\n";
            md << "| above the barrier mostly light | yes | light fraction above h: "
               << fmt(above0 / (above0 + above1), 3) << " |\n";
            if (ref)
              md << "| reference (1 compartment) lower n(z) high up | yes | n_full/n_ref above h: "
                    "light "
                 << fmt(above0 / refa0, 3) << ", heavy " << fmt(above1 / refa1, 3)
                 << " (reference: " << run_cell(*ref) << ") |\n";
          }
          // dK.
          const ojson& dk = x["dK"];
          if (dk.is_array() && !dk.empty()) {
            for (const char* key : {"dK1", "dK1_per_collision_erg"}) {
              double lo_n = 1e9, hi_n = -1, lo_k = kNaN, hi_k = kNaN;
              int gain = 0, total = 0, windows = 0;
              for (const ojson& b : dk) {
                if (!b[key].is_number() || b["N_light_full"].get<int>() == 0) continue;
                const int nn = b["N_light_full"].get<int>();
                const double k1 = b[key].get<double>();
                ++total;
                windows += b["windows"].get<int>();
                if (k1 > 0) ++gain;
                if (nn < lo_n) lo_n = nn, lo_k = k1;
                if (nn > hi_n) hi_n = nn, hi_k = k1;
              }
              const bool printed = std::string(key) == "dK1";
              md << "| dK1 > 0 (light gain), larger at small N~ ("
                 << (printed ? "eq. f21 as printed, cm^2/s^2" : "per-collision derivation, erg")
                 << ") | yes | dK1 > 0 in " << gain << " of " << total << " N~ bins (" << windows
                 << " windows); dK1(N~=" << fmt(lo_n) << ") = " << fmt(lo_k)
                 << ", dK1(N~=" << fmt(hi_n) << ") = " << fmt(hi_k) << " |\n";
            }
          }
        }
        md << "\n";
      }
    }
    if (f == "mft_solut") {
      md << "## mft_solut (mean field, m2/m1 = 8, N1/N2 = 70/20)\n\n";
      md << "| panel | R_MF | paper | measured | verdict |\n| --- | --- | --- | --- | --- |\n";
      const std::map<std::string, std::string> want = {{"mft_solut-A", "symmetric"},
                                                       {"mft_solut-B", "oscillating"},
                                                       {"mft_solut-C", "oscillating"},
                                                       {"mft_solut-D", "asymmetric"}};
      double pB = kNaN, pC = kNaN;
      for (const MfResult& m : mf_res) {
        if (m.spec.stem == "mft_solut-B") pB = m.period;
        if (m.spec.stem == "mft_solut-C") pC = m.period;
      }
      for (const MfResult& m : mf_res) {
        md << "| " << m.spec.stem << " | " << fmt(m.R_MF) << " | " << m.paper << " | ";
        if (!m.error.empty()) {
          md << "error: " << m.error << " | |\n";
          continue;
        }
        md << "**" << m.regime << "**" << (m.converged ? "" : " (not converged)");
        if (m.regime == "oscillating")
          md << ", period " << fmt(m.period, 4) << " tau_s, amplitude " << fmt(m.amplitude, 3);
        md << " | "
           << (want.count(m.spec.stem) && want.at(m.spec.stem) == m.regime ? "agrees" : "differs");
        if (m.spec.stem == "mft_solut-C" && std::isfinite(pB) && std::isfinite(pC))
          md << (pC > pB ? " (period longer than B's)" : " (period NOT longer than B's)");
        md << " |\n";
      }
      md << "\n";
    }
    if (f == "phase1" || f == "phase2") {
      for (const PhaseResult& p : ph_res) {
        if (p.name != f) continue;
        md << "## " << f << " (mean field, " << p.nx << " x " << p.ny << " grid, " << p.runs
           << " runs, " << fmt(p.wall) << " s)\n\n";
        md << "Paper: " << p.paper << "\n\n";
        if (!p.error.empty()) md << "error: " << p.error << "\n\n";
        for (const std::string& s : p.statements) md << "- measured: " << s << "\n";
        for (const std::string& s : p.verdicts) md << "- " << s << "\n";
        md << "\n";
      }
    }
    if (f == "regime-axis") {
      md << "## Event-driven and mean-field regimes on one R axis\n\n";
      md << "Mean-field points: the mft_solut convention (N1/N2 = 70/20, docs/mean-field.md) with "
            "the event-driven run's mass ratio, at R_MF = R; see regime_axis.csv.\n\n";
      md << "| R | m2/m1 | event-driven runs | mean field |\n| --- | --- | --- | --- |\n";
      std::map<std::pair<double, double>, std::string> edl, mfl;
      for (const EdResult& r : ed_res) {
        if (!r.regime_ok || r.spec.reference) continue;
        const double ratio =
            std::round(100 * r.config.species[1].mass / r.config.species[0].mass) / 100;
        std::string& s = edl[{std::round(r.R * 1000) / 1000, ratio}];
        s += (s.empty() ? "" : ", ") + std::string(to_string(r.regime.regime)) + " (" +
             r.spec.stem + ")";
      }
      for (const MfResult& m : axis_mf) {
        const double ratio =
            std::round(100 * std::stod(m.spec.variant.substr(m.spec.variant.find('=') + 1))) / 100;
        mfl[{std::round(m.spec.R * 1000) / 1000, ratio}] =
            m.error.empty()
                ? m.regime +
                      (m.regime == "oscillating" ? " (period " + fmt(m.period, 3) + " tau_s)" : "")
                : "error: " + m.error;
      }
      for (const auto& [key, s] : edl)
        md << "| " << fmt(key.first, 4) << " | " << fmt(key.second, 3) << " | " << s << " | "
           << (mfl.count(key) ? mfl[key] : "") << " |\n";
      md << "\n";
    }
  }
  // Single panels.
  if (!single_panels.empty()) {
    md << "## Single panels\n\n| run | R | paper | measured | verdict | temperatures | run |\n| "
          "--- | --- | --- | --- | --- | --- | --- |\n";
    for (const EdResult& r : ed_res) {
      if (std::find(single_panels.begin(), single_panels.end(), r.spec.stem) == single_panels.end())
        continue;
      md << "| " << r.spec.stem << " | " << fmt(r.R, 3) << " | " << r.paper << " | "
         << regime_cell(r) << " | " << verdict(r) << " | " << temps_cell(r) << " | " << run_cell(r)
         << " |\n";
    }
    for (const MfResult& m : mf_res) {
      if (std::find(single_panels.begin(), single_panels.end(), m.spec.stem) == single_panels.end())
        continue;
      md << "| " << m.spec.stem << " | R_MF " << fmt(m.R_MF) << " | " << m.paper << " | **"
         << m.regime << "**"
         << (m.regime == "oscillating" ? ", period " + fmt(m.period, 4) + " tau_s" : "")
         << (m.error.empty() ? "" : " error: " + m.error) << " | | | " << fmt(m.wall) << " s |\n";
    }
    md << "\n";
  }
  for (const EdResult& r : ed_res) {
    sum.ed_cycles += r.cycles_done;
    sum.ed_events += r.events;
    sum.ed_cpu_seconds += r.wall;
    ++sum.runs;
    if (!r.error.empty()) ++sum.failed;
  }
  for (const MfResult& m : mf_res) {
    ++sum.runs;
    if (!m.error.empty()) ++sum.failed;
  }
  for (const PhaseResult& p : ph_res) {
    ++sum.runs;
    if (!p.error.empty()) ++sum.failed;
  }
  sum.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  md << "## Timing\n\n"
     << sum.runs << " runs (" << sum.failed << " failed) in " << fmt(sum.wall_seconds, 4)
     << " s wall on " << jobs << " jobs; event-driven: " << fmt(sum.ed_cycles, 4) << " cycles, "
     << fmt(static_cast<double>(sum.ed_events), 4) << " events, "
     << fmt(sum.ed_cycles / std::max(sum.wall_seconds, 1e-9), 4) << " cycles/s and "
     << fmt(sum.ed_events / std::max(sum.wall_seconds, 1e-9), 4) << " events/s overall ("
     << fmt(sum.ed_events / std::max(sum.ed_cpu_seconds, 1e-9), 4)
     << " events/s per run thread).\n";
  sum.report = opt.out / "report.md";
  write_text(sum.report, md.str());
  return sum;
}

}  // namespace gran
