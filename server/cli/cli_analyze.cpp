// gransim analyze (residence | spectrum | regime | velocity-fit) --input FILE
// [--threshold 0.8] [--out FILE] [...]: the analyses of core/ on a time series
// (gransim run / meanfield NDJSON or CSV, server/io/timeseries_io.h) or on
// velocity samples, printed as JSON. docs/analysis.md documents every field.
#include <algorithm>
#include <cmath>
#include <functional>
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
#include "server/io/analysis_table.h"
#include "server/cli/cli.h"
#include "server/io/timeseries_io.h"

namespace gran {

namespace {

/// "--min-count" of the parameter "min_count".
std::string cli_flag(std::string name) {
  for (char& c : name)
    if (c == '_') c = '-';
  return "--" + name;
}

/// The usage text: the series analyses and their options from the table
/// (server/io/analysis_table.h), then velocity-fit, gransim analyze's own.
std::string usage() {
  std::string u =
      "usage: gransim analyze ANALYSIS --input FILE [options]\n"
      "\n"
      "ANALYSIS is one of:\n";
  auto pad = [](const std::string& s, std::size_t w) { return s.size() < w ? s + std::string(w - s.size(), ' ') : s + " "; };
  for (const AnalysisEntry& e : analysis_table())
    if (e.on_series()) u += "  " + pad(e.name, 14) + e.summary + "\n";
  u += "  " + pad("velocity-fit", 14) + "v_x rescaled by v_rms, fit of A/(exp(b|u|^l)+exp(-b|u|^l))\n";
  u += "\n"
       "input: the series analyses read gransim run/meanfield NDJSON, granserve's\n"
       "  CSV and NDJSON downloads as they are, or any CSV with t and side_species\n"
       "  counts (t,left_light,left_heavy,right_light,right_heavy or\n"
       "  t,left_1,left_2,right_1,right_2); velocity-fit reads one v_x a line, a\n"
       "  JSON histogram {\"lo\":..,\"hi\":..,\"counts\":[..]}, or a gransim run file\n"
       "  (its summary's observables.vx). FILE '-' is stdin.\n"
       "\n"
       "options of every analysis:\n"
       "  --input FILE        the input (required)\n"
       "  --out FILE          write the JSON there instead of stdout\n";
  std::vector<std::string> seen;
  for (const AnalysisEntry& e : analysis_table()) {
    if (!e.on_series()) continue;
    std::string head = "\noptions of " + std::string(e.name) + " (GET .../analysis/" + e.name + "):\n";
    u += head;
    for (const AnalysisParam& p : e.params) u += "  " + pad(cli_flag(p.name) + " V", 20) + p.help + "\n";
  }
  u += "\noptions of velocity-fit:\n"
       "  --bins N            velocity bins of samples (default 60)\n"
       "  --u-max U           histogram range [-U, U] in v/v_rms of samples (default 6)\n"
       "  --min-count N       least counts of a fitted bin (default 5)\n"
       "  --compartment C     of a gransim run file: compartment, 1-based\n"
       "                      (default: every compartment); --species likewise\n";
  return u;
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

/// The options `analysis` takes (as flag names without the dashes).
std::vector<std::string> allowed_options(const std::string& analysis) {
  std::vector<std::string> out = {"input", "out"};
  if (analysis == "velocity-fit") {
    for (const char* k : {"bins", "u-max", "min-count", "compartment", "species"}) out.push_back(k);
    return out;
  }
  for (const AnalysisParam& p : find_analysis(analysis)->params) out.push_back(cli_flag(p.name).substr(2));
  return out;
}

Args parse(const std::vector<std::string>& argv) {
  std::vector<std::string> names;
  for (const AnalysisEntry& e : analysis_table())
    if (e.on_series()) names.push_back(e.name);
  names.push_back("velocity-fit");
  Args a;
  if (argv.empty()) throw UsageError{std::string("missing ANALYSIS\n\n") + usage()};
  a.analysis = argv[0];
  if (std::find(names.begin(), names.end(), a.analysis) == names.end()) {
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
    throw UsageError{"unknown analysis '" + a.analysis + "' (allowed: " + list + ")\n\n" + usage()};
  }
  const std::vector<std::string> allowed = allowed_options(a.analysis);
  for (std::size_t i = 1; i < argv.size(); ++i) {
    const std::string& s = argv[i];
    if (s.rfind("--", 0) != 0) throw UsageError{"unexpected argument '" + s + "'"};
    const std::string key = s.substr(2);
    bool ok = false;
    for (const std::string& k : allowed) ok = ok || k == key;
    if (!ok) throw UsageError{"option --" + key + " is not one of analyze " + a.analysis + "'s"};
    if (i + 1 >= argv.size()) throw UsageError{"option --" + key + " needs a value"};
    a.opt[key] = argv[++i];
  }
  if (!a.has("input")) throw UsageError{"--input FILE is required"};
  return a;
}

/// An analysis' parameters from the command line (server/io/analysis_table.h):
/// --name with '_' as '-'; a bad value is a UsageError naming the flag.
class ArgParams : public ParamSource {
 public:
  explicit ArgParams(const Args& a) : a_(a) {}
  bool has(const std::string& name) const override { return a_.has(key(name)); }
  double real(const std::string& name, double fallback, const std::function<bool(double)>& ok,
              const std::string& allowed) const override {
    const double x = a_.real(key(name), fallback);
    if (has(name) && !ok(x)) refuse(name, "allowed " + allowed);
    return x;
  }
  long long integer(const std::string& name, long long fallback, long long lo,
                    long long hi) const override {
    return a_.integer(key(name), fallback, lo, hi);
  }
  std::string choice(const std::string& name, const std::string& fallback,
                     const std::vector<std::string>& options) const override {
    std::string v = a_.str(key(name), fallback);
    std::string list;
    for (const std::string& o : options) {
      if (v == o) return v;
      list += (list.empty() ? "" : ", ") + o;
    }
    refuse(name, "allowed " + list);
  }
  [[noreturn]] void refuse(const std::string& name, const std::string& message) const override {
    throw UsageError{cli_flag(name) + " = '" + a_.str(key(name), "") + "': " + message};
  }

 private:
  static std::string key(const std::string& name) { return cli_flag(name).substr(2); }
  const Args& a_;
};

nlohmann::json run_series_analysis(const AnalysisEntry& entry, const Args& a) {
  const OccupationSeries series = read_occupation_series_file(a.str("input", ""));
  if (const std::string why = two_compartments_problem("analyze", series.compartments); !why.empty())
    throw UsageError{why};
  SeriesContext context;
  context.default_clock = "t";
  const ArgParams params(a);
  const std::function<nlohmann::json()> work = entry.prepare(series, params, context);
  if (series.size() < entry.min_samples(params))
    throw UsageError{"analyze " + std::string(entry.name) + ": the series has " +
                     std::to_string(series.size()) + " samples, " + entry.name + " needs " +
                     std::to_string(entry.min_samples(params))};
  return work();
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
      std::fputs(usage().c_str(), stdout);
      return 0;
    }
  const Args a = parse(argv);
  const AnalysisEntry* entry = find_analysis(a.analysis);
  const nlohmann::json out =
      entry != nullptr ? run_series_analysis(*entry, a) : run_velocity_fit(a);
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
