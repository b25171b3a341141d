// gransim analyze (residence | spectrum | regime | velocity-fit) --input FILE
// [--threshold 0.8] [--out FILE] [...]: the analyses of core/ on a time series
// (gransim run / meanfield NDJSON or CSV, server/timeseries_io.h) or on
// velocity samples, printed as JSON. docs/analysis.md documents every field.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/occupation_series.h"
#include "core/regime.h"
#include "core/residence.h"
#include "core/spectrum.h"
#include "core/velocity_fit.h"
#include "server/cli.h"
#include "server/timeseries_io.h"

namespace gran {

namespace {

const char* kUsage =
    "usage: gransim analyze ANALYSIS --input FILE [options]\n"
    "\n"
    "ANALYSIS is one of:\n"
    "  residence     residence times of the hardened signal, exponential ML fit and CI\n"
    "  spectrum      Welch PSD of the hardened signal, synthetic dichotomic signal, Lorentzian\n"
    "  regime        symmetric | bistable | asymmetric | oscillating, with a confidence\n"
    "  velocity-fit  v_x rescaled by v_rms, fit of A/(exp(b|u|^l)+exp(-b|u|^l))\n"
    "\n"
    "input: residence, spectrum, regime read gransim run/meanfield NDJSON or CSV\n"
    "  (t,left_1,left_2,right_1,right_2); velocity-fit reads one v_x a line, a\n"
    "  JSON histogram {\"lo\":..,\"hi\":..,\"counts\":[..]}, or a gransim run file\n"
    "  (its summary's histograms.vx). FILE '-' is stdin.\n"
    "\n"
    "options:\n"
    "  --input FILE        the input (required)\n"
    "  --out FILE          write the JSON there instead of stdout\n"
    "  --threshold Q       hardening threshold in (0.5, 1] (default 0.8)\n"
    "  --species I         species, 1-based (default: the last, the heavy one)\n"
    "  --clock t|cycle     time column: t (default) or the cycle count (gransim run only)\n"
    "  --confidence C      residence: confidence of the interval (default 0.95)\n"
    "  --censoring last|drop  residence: right-censored last interval in the likelihood\n"
    "                      (default) or complete intervals only\n"
    "  --bins N            residence histogram bins (default 20); velocity bins (default 60)\n"
    "  --segment L         spectrum: Welch segment length (default: power of 2 <= n/8)\n"
    "  --overlap F         spectrum: segment overlap in [0, 1) (default 0.5)\n"
    "  --window hann|rectangular  spectrum window (default hann)\n"
    "  --seed S            spectrum: seed of the synthetic dichotomic signal (default 1)\n"
    "  --discard F         regime: leading fraction dropped as transient (default 0.1)\n"
    "  --segments K        regime: Welch segments (default 4)\n"
    "  --u-max U           velocity-fit: histogram range [-U, U] in v/v_rms (default 6)\n"
    "  --min-count N       velocity-fit: least counts of a fitted bin (default 5)\n"
    "  --compartment C     velocity-fit of a gransim run file: compartment, 1-based\n"
    "                      (default: every compartment); --species likewise\n";

// JSON number, or null for NaN and infinities (JSON has neither).
nlohmann::json num(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json();
}

nlohmann::json nums(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(num(x));
  return a;
}

struct Args {
  std::string analysis;
  std::map<std::string, std::string> opt;

  bool has(const std::string& k) const { return opt.count(k) > 0; }
  std::string str(const std::string& k, const std::string& def) const {
    auto it = opt.find(k);
    return it == opt.end() ? def : it->second;
  }
  double real(const std::string& k, double def) const {
    auto it = opt.find(k);
    if (it == opt.end()) return def;
    char* end = nullptr;
    const double x = std::strtod(it->second.c_str(), &end);
    if (it->second.empty() || *end != '\0' || !std::isfinite(x))
      throw UsageError{"--" + k + " = '" + it->second + "': expected a number"};
    return x;
  }
  long integer(const std::string& k, long def, long lo, long hi) const {
    auto it = opt.find(k);
    if (it == opt.end()) return def;
    char* end = nullptr;
    const long x = std::strtol(it->second.c_str(), &end, 10);
    if (it->second.empty() || *end != '\0' || x < lo || x > hi)
      throw UsageError{"--" + k + " = '" + it->second + "': expected an integer in [" +
                       std::to_string(lo) + ", " + std::to_string(hi) + "]"};
    return x;
  }
};

Args parse(const std::vector<std::string>& argv) {
  static const std::map<std::string, std::vector<std::string>> kAllowed = {
      {"residence",
       {"input", "out", "threshold", "species", "clock", "confidence", "censoring", "bins"}},
      {"spectrum",
       {"input", "out", "threshold", "species", "clock", "segment", "overlap", "window", "seed",
        "confidence", "censoring"}},
      {"regime", {"input", "out", "threshold", "species", "clock", "discard", "segments"}},
      {"velocity-fit", {"input", "out", "bins", "u-max", "min-count", "compartment", "species"}},
  };
  Args a;
  if (argv.empty()) throw UsageError{std::string("missing ANALYSIS\n\n") + kUsage};
  a.analysis = argv[0];
  auto allowed = kAllowed.find(a.analysis);
  if (allowed == kAllowed.end())
    throw UsageError{"unknown analysis '" + a.analysis +
                     "' (allowed: residence, spectrum, regime, velocity-fit)\n\n" + kUsage};
  for (std::size_t i = 1; i < argv.size(); ++i) {
    const std::string& s = argv[i];
    if (s.rfind("--", 0) != 0) throw UsageError{"unexpected argument '" + s + "'"};
    const std::string key = s.substr(2);
    bool ok = false;
    for (const std::string& k : allowed->second) ok = ok || k == key;
    if (!ok) throw UsageError{"option --" + key + " is not one of analyze " + a.analysis + "'s"};
    if (i + 1 >= argv.size()) throw UsageError{"option --" + key + " needs a value"};
    a.opt[key] = argv[++i];
  }
  if (!a.has("input")) throw UsageError{"--input FILE is required"};
  return a;
}

struct SeriesChoice {
  OccupationSeries series;
  int species = 0;  // 0-based
  bool cycles = false;
  double threshold = 0.8;
};

SeriesChoice load_series(const Args& a) {
  SeriesChoice c;
  c.series = read_occupation_series_file(a.str("input", ""));
  if (c.series.compartments != 2)
    throw UsageError{"the series has " + std::to_string(c.series.compartments) +
                     " compartments; analyze needs 2 (left and right)"};
  c.species = static_cast<int>(a.integer("species", c.series.species, 1, c.series.species)) - 1;
  const std::string clock = a.str("clock", "t");
  if (clock != "t" && clock != "cycle")
    throw UsageError{"--clock = '" + clock + "': allowed t, cycle"};
  c.cycles = clock == "cycle";
  c.threshold = a.real("threshold", 0.8);
  if (!(c.threshold > 0.5 && c.threshold <= 1.0))
    throw UsageError{"--threshold = " + a.str("threshold", "") + ": must be in (0.5, 1]"};
  return c;
}

Censoring censoring_of(const Args& a) {
  const std::string s = a.str("censoring", "last");
  if (s == "last") return Censoring::kLastRightCensored;
  if (s == "drop") return Censoring::kDropCensored;
  throw UsageError{"--censoring = '" + s + "': allowed last, drop"};
}

double confidence_of(const Args& a) {
  const double c = a.real("confidence", 0.95);
  if (!(c > 0.0 && c < 1.0))
    throw UsageError{"--confidence = " + a.str("confidence", "") + ": must be in (0, 1)"};
  return c;
}

nlohmann::json fit_json(const ExponentialFit& f) {
  return {{"model", "exponential"},
          {"method", "maximum likelihood"},
          {"censoring", to_string(f.censoring)},
          {"complete", f.complete},
          {"exposure", num(f.exposure)},
          {"mean", num(f.mean)},
          {"std_error", num(f.std_error)},
          {"confidence", f.confidence},
          {"ci", {num(f.ci_lo), num(f.ci_hi)}},
          {"sample_mean", num(f.sample_mean)},
          {"cv", num(f.cv)}};
}

nlohmann::json series_json(const SeriesChoice& c) {
  return {{"samples", c.series.size()},
          {"species", c.species + 1},
          {"clock", c.cycles ? "cycle" : "t"},
          {"threshold", c.threshold}};
}

nlohmann::json run_residence(const Args& a) {
  const SeriesChoice c = load_series(a);
  const HardenedSignal h = harden(c.series, c.species, c.threshold, c.cycles);
  const auto iv = residence_intervals(h);
  const ExponentialFit fit = fit_exponential(iv, confidence_of(a), censoring_of(a));
  const std::vector<double> times = complete_times(iv);
  const int bins = static_cast<int>(a.integer("bins", 20, 1, 100000));
  const Histogram hist = residence_histogram(times, bins);
  nlohmann::json j = series_json(c);
  j["analysis"] = "residence";
  j["times"] = nums(times);
  j["mean"] = num(fit.mean);
  j["ci"] = {num(fit.ci_lo), num(fit.ci_hi)};
  j["fit"] = fit_json(fit);
  j["switches"] = iv.empty() ? 0 : static_cast<int>(iv.size()) - 1;
  // The share of samples at or beyond the threshold: residence times mean
  // plateaus only when it is large (see docs/analysis.md).
  std::size_t decided = 0;
  for (Side s : h.instant) decided += s != Side::kUndecided;
  j["decided_fraction"] = h.instant.empty() ? 0.0 : static_cast<double>(decided) / h.instant.size();
  nlohmann::json cens = nlohmann::json::object();
  if (!iv.empty()) {
    cens["first"] = {{"side", to_string(iv.front().side)}, {"duration", iv.front().duration()}};
    if (iv.size() >= 2)
      cens["last"] = {{"side", to_string(iv.back().side)}, {"duration", iv.back().duration()}};
  }
  j["censored"] = cens;
  j["histogram"] = {
      {"lo", hist.lo},
      {"hi", hist.hi},
      {"counts", nums(hist.counts)},
      {"expected", std::isfinite(fit.mean) ? nums(exponential_expected_counts(
                                                 hist, static_cast<double>(times.size()), fit.mean))
                                           : nlohmann::json()}};
  return j;
}

nlohmann::json run_spectrum(const Args& a) {
  const SeriesChoice c = load_series(a);
  const HardenedSignal h = harden(c.series, c.species, c.threshold, c.cycles);
  if (h.first_decided >= h.t.size())
    throw std::runtime_error("the series is never decided (no sample has at least " +
                             std::to_string(c.threshold) + " of species " +
                             std::to_string(c.species + 1) + " on one side): no hardened signal");
  // The high level: the mean total count of the species.
  double total = 0.0;
  for (std::size_t i = 0; i < c.series.size(); ++i)
    total += c.series.count(i, 0, c.species) + c.series.count(i, 1, c.species);
  total /= static_cast<double>(c.series.size());
  const std::vector<double> x = hardened_values(h, total, 0.0);
  const std::vector<double> t(h.t.begin() + h.first_decided, h.t.end());
  const double dt = uniform_step(t);
  WelchOptions w;
  w.segment = static_cast<std::size_t>(a.integer("segment", 0, 0, 1L << 40));
  w.overlap = a.real("overlap", 0.5);
  const std::string win = a.str("window", "hann");
  if (win == "hann") {
    w.window = Window::kHann;
  } else if (win == "rectangular") {
    w.window = Window::kRectangular;
  } else {
    throw UsageError{"--window = '" + win + "': allowed hann, rectangular"};
  }
  const Spectrum sp = welch_psd(x, dt, w);
  const ExponentialFit fit =
      fit_exponential(residence_intervals(h), confidence_of(a), censoring_of(a));
  nlohmann::json j = series_json(c);
  j["analysis"] = "spectrum";
  j["signal"] = {{"what", "hardened occupation of the species in the left compartment"},
                 {"high", total},
                 {"low", 0.0},
                 {"samples", x.size()}};
  j["normalisation"] = "one-sided PSD, sum(psd) * df = mean square of the (mean-removed) signal";
  j["dt"] = dt;
  j["df"] = sp.df;
  j["segment"] = sp.segment;
  j["segments"] = sp.segments;
  j["window"] = to_string(w.window);
  j["overlap"] = w.overlap;
  j["f"] = nums(sp.f);
  j["psd"] = nums(sp.psd);
  j["total_power"] = total_power(sp);
  j["mean_residence"] = num(fit.mean);
  if (std::isfinite(fit.mean)) {
    const std::uint64_t seed = static_cast<std::uint64_t>(a.integer("seed", 1, 0, 1L << 62));
    const Spectrum syn =
        welch_psd(synthetic_dichotomic(x.size(), dt, fit.mean, 0.0, total, seed), dt, w);
    std::vector<double> lor(sp.f.size()), lor_dt(sp.f.size());
    for (std::size_t k = 0; k < sp.f.size(); ++k) {
      lor[k] = telegraph_lorentzian(sp.f[k], total, fit.mean);
      lor_dt[k] = telegraph_sampled_psd(sp.f[k], total, fit.mean, dt);
    }
    j["synthetic"] = {{"seed", seed}, {"mean_residence", fit.mean}, {"psd", nums(syn.psd)}};
    j["lorentzian"] = {{"formula", "Delta^2 tau_c / (1 + (2 pi f tau_c)^2), tau_c = mean/2"},
                       {"delta", total},
                       {"tau_c", fit.mean / 2},
                       {"psd", nums(lor)},
                       {"psd_sampled", nums(lor_dt)}};
  } else {
    j["synthetic"] = nullptr;
    j["lorentzian"] = nullptr;
  }
  return j;
}

nlohmann::json run_regime(const Args& a) {
  const SeriesChoice c = load_series(a);
  SeriesRegimeOptions o;
  o.threshold = c.threshold;
  o.discard = a.real("discard", o.discard);
  o.segments = static_cast<int>(a.integer("segments", o.segments, 1, 1000000));
  const SeriesRegime r = classify_regime(c.series, c.species, o, c.cycles);
  nlohmann::json j = series_json(c);
  j["analysis"] = "regime";
  j["regime"] = to_string(r.regime);
  j["confidence"] = r.confidence;
  j["reason"] = r.reason;
  j["features"] = {{"samples_analysed", r.samples},
                   {"discard", o.discard},
                   {"mean_x", r.mean},
                   {"std_x", r.std_dev},
                   {"decided_fraction", r.decided_fraction},
                   {"switches", r.switches},
                   {"residence_cv", num(r.residence_cv)},
                   {"peak_ratio", num(r.peak_ratio)},
                   {"peak_ratio_whole", num(r.peak_ratio_whole)},
                   {"peak_frequency", r.peak_frequency}};
  return j;
}

nlohmann::json velocity_json(const RescaledDistribution& d, const Args& a) {
  const VelocityFit f = fit_velocity_law(d, VelocityLaw{}, a.real("min-count", 5.0));
  std::vector<double> model(d.u.size());
  for (std::size_t k = 0; k < d.u.size(); ++k) model[k] = f.law(d.u[k]);
  nlohmann::json cov = nlohmann::json::array();
  for (const auto& row : f.covariance) cov.push_back({num(row[0]), num(row[1]), num(row[2])});
  nlohmann::json j;
  j["samples"] = d.samples;
  j["v_rms"] = d.v_rms;
  j["fit"] = {
      {"A", f.law.A},
      {"beta", f.law.beta},
      {"lambda", f.law.lambda},
      {"errors", {{"A", num(f.A_err)}, {"beta", num(f.beta_err)}, {"lambda", num(f.lambda_err)}}},
      {"covariance", cov},
      {"chi2", f.chi2},
      {"dof", f.dof},
      {"chi2_per_dof", f.dof > 0 ? num(f.chi2 / f.dof) : nlohmann::json()},
      {"bins_used", f.bins_used},
      {"converged", f.converged},
      {"status", f.status}};
  j["histogram"] = {{"du", d.du},
                    {"u", nums(d.u)},
                    {"density", nums(d.density)},
                    {"error", nums(d.error)},
                    {"model", nums(model)}};
  return j;
}

nlohmann::json run_velocity_fit(const Args& a) {
  const VelocityInput in = read_velocity_input_file(a.str("input", ""));
  const char* law = "f(u) = A / (exp(beta |u|^lambda) + exp(-beta |u|^lambda)), u = v_x / v_rms";
  if (in.kind != VelocityInput::Kind::kRun && (a.has("compartment") || a.has("species")))
    throw UsageError{"--compartment and --species select histograms of a gransim run file only"};
  if (in.kind != VelocityInput::Kind::kSamples && (a.has("bins") || a.has("u-max")))
    throw UsageError{"--bins and --u-max apply to velocity samples, not to histograms"};
  if (in.kind == VelocityInput::Kind::kRun) {
    // Every (compartment, species) histogram of the run, or the selected ones.
    const long K = static_cast<long>(in.vx.size());
    const long c_sel = a.integer("compartment", 0, 1, K);
    nlohmann::json fits = nlohmann::json::array();
    for (long c = 1; c <= K; ++c) {
      if (c_sel && c != c_sel) continue;
      const long S = static_cast<long>(in.vx[c - 1].size());
      const long s_sel = a.integer("species", 0, 1, S);
      for (long m = 1; m <= S; ++m) {
        if (s_sel && m != s_sel) continue;
        nlohmann::json one;
        one["compartment"] = c;
        one["species"] = m;
        try {
          one.update(velocity_json(
              rescale_histogram(in.vx[c - 1][m - 1], in.vx_outside[c - 1][m - 1]), a));
        } catch (const std::invalid_argument& e) {
          one["error"] = e.what();  // e.g. an empty compartment: reported, not fatal
        }
        fits.push_back(one);
      }
    }
    return {{"analysis", "velocity-fit"}, {"input", "run"}, {"law", law}, {"fits", fits}};
  }
  RescaledDistribution d;
  if (in.kind == VelocityInput::Kind::kHistogram) {
    d = rescale_histogram(in.histogram, in.outside);
  } else {
    d = rescale_samples(in.samples, static_cast<int>(a.integer("bins", 60, 2, 100000)),
                        a.real("u-max", 6.0));
  }
  nlohmann::json j = velocity_json(d, a);
  j["analysis"] = "velocity-fit";
  j["input"] = in.kind == VelocityInput::Kind::kHistogram ? "histogram" : "samples";
  j["law"] = law;
  return j;
}

}  // namespace

int analyze_main(const std::vector<std::string>& argv) {
  for (const std::string& s : argv)
    if (s == "--help" || s == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
  const Args a = parse(argv);
  nlohmann::json out;
  if (a.analysis == "residence") out = run_residence(a);
  if (a.analysis == "spectrum") out = run_spectrum(a);
  if (a.analysis == "regime") out = run_regime(a);
  if (a.analysis == "velocity-fit") out = run_velocity_fit(a);
  const std::string text = out.dump(2) + "\n";
  if (a.has("out")) {
    std::ofstream f(a.str("out", ""));
    if (!f) throw std::runtime_error("cannot open " + a.str("out", "") + " for writing");
    f << text;
    if (!f) throw std::runtime_error("cannot write " + a.str("out", ""));
  } else {
    std::fputs(text.c_str(), stdout);
  }
  return 0;
}

}  // namespace gran
