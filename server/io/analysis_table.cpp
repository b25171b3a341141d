// The analyses: see server/io/analysis_table.h.
#include "server/io/analysis_table.h"

#include <cmath>
#include <cstdint>
#include <string>

#include "core/analysis/regime.h"
#include "core/analysis/residence.h"
#include "core/analysis/spectrum.h"
#include "server/io/analysis_json.h"

namespace gran {

namespace {

// ------------------------------------------------ parameters read once

/// species (1-based, default the last: the heavy one), threshold, clock.
SeriesPick read_pick(const ParamSource& p, const OccupationSeries& s, const SeriesContext& c) {
  SeriesPick pick;
  const int S = s.species;
  pick.species = static_cast<int>(p.integer("species", S, 1, S)) - 1;
  pick.threshold = p.real(
      "threshold", 0.8, [](double x) { return x > 0.5 && x <= 1.0; }, "a number in (0.5, 1]");
  pick.cycles = p.choice("clock", c.default_clock, {"cycle", "t"}) == "cycle";
  return pick;
}

double read_confidence(const ParamSource& p) {
  return p.real(
      "confidence", 0.95, [](double x) { return x > 0.0 && x < 1.0; }, "a number in (0, 1)");
}

Censoring read_censoring(const ParamSource& p) {
  return p.choice("censoring", "last", {"last", "drop"}) == "last" ? Censoring::kLastRightCensored
                                                                   : Censoring::kDropCensored;
}

SeriesRegimeOptions read_regime(const ParamSource& p) {
  SeriesRegimeOptions o;
  o.discard = p.real(
      "discard", o.discard, [](double x) { return x >= 0.0 && x < 1.0; }, "a number in [0, 1)");
  o.segments = static_cast<int>(p.integer("segments", o.segments, 1, 1000000));
  return o;
}

// ------------------------------------------------------------- series

std::size_t residence_samples(const ParamSource&) { return 2; }
std::size_t spectrum_samples(const ParamSource&) { return 16; }
std::size_t regime_samples(const ParamSource& p) {
  // classify_regime needs 32 samples after the discard.
  const double discard = read_regime(p).discard;
  return static_cast<std::size_t>(std::ceil(32.0 / (1.0 - discard) - 1e-9));
}

std::function<nlohmann::json()> prepare_residence(const OccupationSeries& s, const ParamSource& p,
                                                  const SeriesContext& c) {
  const SeriesPick pick = read_pick(p, s, c);
  const double confidence = read_confidence(p);
  const Censoring censoring = read_censoring(p);
  const int bins = static_cast<int>(p.integer("bins", 20, 1, 100000));
  const double discard = p.real(
      "discard", 0.0, [](double x) { return x >= 0.0 && x < 1.0; }, "a number in [0, 1)");
  return [&s, pick, confidence, censoring, bins, discard] {
    return residence_json(s, pick, confidence, censoring, bins, discard);
  };
}

std::function<nlohmann::json()> prepare_spectrum(const OccupationSeries& s, const ParamSource& p,
                                                 const SeriesContext& c) {
  const SeriesPick pick = read_pick(p, s, c);
  SpectrumRequest r;
  r.welch.segment = static_cast<std::size_t>(p.integer("segment", 0, 0, 1LL << 40));
  if (r.welch.segment != 0 && r.welch.segment < 8)
    p.refuse("segment", "allowed 0 (automatic) or an integer >= 8");
  r.welch.overlap = p.real(
      "overlap", 0.5, [](double x) { return x >= 0.0 && x < 1.0; }, "a number in [0, 1)");
  r.welch.window =
      p.choice("window", "hann", {"hann", "rectangular"}) == "hann" ? Window::kHann : Window::kRectangular;
  r.seed = static_cast<std::uint64_t>(p.integer("seed", 1, 0, 1LL << 62));
  r.confidence = read_confidence(p);
  r.censoring = read_censoring(p);
  r.deterministic = c.deterministic;
  return [&s, pick, r] { return spectrum_json(s, pick, r); };
}

std::function<nlohmann::json()> prepare_regime(const OccupationSeries& s, const ParamSource& p,
                                               const SeriesContext& c) {
  const SeriesPick pick = read_pick(p, s, c);
  const SeriesRegimeOptions o = read_regime(p);
  return [&s, pick, o] { return regime_json(s, pick, o); };
}

const AnalysisParam kSpecies{"species", "species, 1-based (default: the last, the heavy one)"};
const AnalysisParam kThreshold{"threshold", "hardening threshold in (0.5, 1] (default 0.8)"};
const AnalysisParam kClock{"clock",
                           "cycle | t: the time axis in driving periods or seconds (default cycle "
                           "on the server, t in gransim analyze)"};
const AnalysisParam kConfidence{"confidence", "confidence of the intervals, in (0, 1) (default 0.95)"};
const AnalysisParam kCensoring{"censoring",
                               "last | drop: the right-censored last interval in the likelihood "
                               "(default) or complete intervals only"};

// clang-format off: one entry a few lines, as a table reads
const AnalysisEntry kAnalyses[] = {
    {"residence", "residence times of the hardened signal, exponential ML fit and its interval",
     "series",
     {kSpecies, kThreshold, kClock, kConfidence, kCensoring,
      {"bins", "histogram bins, 1 to 100000 (default 20)"},
      {"discard", "leading fraction dropped as transient, in [0, 1) (default 0; the regime's 0.1 "
                  "gives the regime's switches)"}},
     residence_samples, prepare_residence},
    {"spectrum", "Welch PSD of the hardened signal beside the synthetic dichotomic signal's and the Lorentzian",
     "series",
     {kSpecies, kThreshold, kClock,
      {"segment", "Welch segment length: 0 (automatic, default) or >= 8"},
      {"overlap", "segment overlap in [0, 1) (default 0.5)"},
      {"window", "hann | rectangular (default hann)"},
      {"seed", "seed of the synthetic dichotomic signal (default 1)"}, kConfidence, kCensoring},
     spectrum_samples, prepare_spectrum},
    {"regime", "symmetric | bistable | asymmetric | oscillating, with a confidence", "series",
     {kSpecies, kThreshold, kClock,
      {"discard", "leading fraction dropped as transient, in [0, 1) (default 0.1)"},
      {"segments", "Welch segments, 1 to 1000000 (default 4)"}},
     regime_samples, prepare_regime},
    {"velocity", "v_x distributions per compartment and species, rescaled, with the paper's law fitted",
     "observables", {{"min_count", "least counts of a fitted bin, >= 0 (default 5)"}}},
    {"profiles", "density and temperature profiles n(z), T(z) of the full compartment and the box",
     "observables",
     {{"above", "height in cm above which the claims' averages are taken (default: the barrier's)"},
      {"reference", "id of a single-compartment edmd session to compare with"}}},
    {"energy", "dK1, dK2 of eq. f21 against the light count N~ of the full compartment",
     "windows",
     {{"mu", "reduced_mass (default) | mass_fraction: eq. f21's mu"},
      {"count", "per_participant (default) | per_collision: the weights of dK"}}},
};
// clang-format on

}  // namespace

std::vector<std::string> AnalysisEntry::param_names() const {
  std::vector<std::string> out;
  for (const AnalysisParam& p : params) out.emplace_back(p.name);
  return out;
}

std::span<const AnalysisEntry> analysis_table() { return kAnalyses; }

const AnalysisEntry* find_analysis(std::string_view name) {
  for (const AnalysisEntry& a : kAnalyses)
    if (name == a.name) return &a;
  return nullptr;
}

nlohmann::json analysis_kinds_json() {
  nlohmann::json out = nlohmann::json::array();
  for (const AnalysisEntry& a : kAnalyses) {
    nlohmann::json params = nlohmann::json::array();
    for (const AnalysisParam& p : a.params) params.push_back({{"name", p.name}, {"help", p.help}});
    out.push_back({{"name", a.name}, {"summary", a.summary}, {"reads", a.reads}, {"params", params}});
  }
  return out;
}

}  // namespace gran
