// gransim analyze (residence | spectrum | regime | velocity-fit) --input FILE
// [--threshold 0.8] [--out FILE] [...]: the analyses of core/ on a time series
// (gransim run / meanfield NDJSON or CSV, server/io/timeseries_io.h) or on
// velocity samples, printed as JSON. docs/analysis.md documents every field.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/analysis/occupation_series.h"
#include "core/analysis/regime.h"
#include "core/analysis/residence.h"
#include "core/analysis/spectrum.h"
#include "core/analysis/velocity_fit.h"
#include "server/io/analysis_json.h"
#include "server/cli/cli.h"
#include "server/io/timeseries_io.h"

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
    "  (its summary's observables.vx). FILE '-' is stdin.\n"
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
  if (const std::string why = two_compartments_problem("analyze", c.series.compartments);
      !why.empty())
    throw UsageError{why};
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

SeriesPick pick_of(const SeriesChoice& c) {
  SeriesPick p;
  p.species = c.species;
  p.cycles = c.cycles;
  p.threshold = c.threshold;
  return p;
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

nlohmann::json run_residence(const Args& a) {
  const SeriesChoice c = load_series(a);
  const double confidence = confidence_of(a);
  const Censoring censoring = censoring_of(a);
  const int bins = static_cast<int>(a.integer("bins", 20, 1, 100000));
  return residence_json(c.series, pick_of(c), confidence, censoring, bins);
}

nlohmann::json run_spectrum(const Args& a) {
  const SeriesChoice c = load_series(a);
  SpectrumRequest r;
  r.welch.segment = static_cast<std::size_t>(a.integer("segment", 0, 0, 1L << 40));
  r.welch.overlap = a.real("overlap", 0.5);
  const std::string win = a.str("window", "hann");
  if (win == "hann") {
    r.welch.window = Window::kHann;
  } else if (win == "rectangular") {
    r.welch.window = Window::kRectangular;
  } else {
    throw UsageError{"--window = '" + win + "': allowed hann, rectangular"};
  }
  r.confidence = confidence_of(a);
  r.censoring = censoring_of(a);
  r.seed = static_cast<std::uint64_t>(a.integer("seed", 1, 0, 1L << 62));
  return spectrum_json(c.series, pick_of(c), r);
}

nlohmann::json run_regime(const Args& a) {
  const SeriesChoice c = load_series(a);
  SeriesRegimeOptions o;
  o.discard = a.real("discard", o.discard);
  o.segments = static_cast<int>(a.integer("segments", o.segments, 1, 1000000));
  return regime_json(c.series, pick_of(c), o);
}

nlohmann::json velocity_json(const RescaledDistribution& d, const Args& a,
                             const std::vector<Histogram>& blocks = {}, double looks = 0.0) {
  return velocity_fit_json(d, a.real("min-count", 5.0), blocks, looks);
}

nlohmann::json run_velocity_fit(const Args& a) {
  const VelocityInput in = read_velocity_input_file(a.str("input", ""));
  const char* law = kVelocityLawText;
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
              rescale_histogram(in.vx[c - 1][m - 1], in.vx_outside[c - 1][m - 1]), a,
              in.vx_blocks[c - 1][m - 1], in.vx_block_looks));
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
