// The analyses, in one table (ninja's kTools[]): each row names an analysis,
// says what it reads, lists its parameters with their help, and (for those
// of the occupation series) holds the one function that reads its
// parameters and runs it. The routes (server/http/analysis_routes.cpp), GET
// /api/analyses (the page's list), `gransim analyze` and the tests iterate
// it; docs/openapi.json is held to it by a test.
//
// A parameter is read through a ParamSource: a URL query on the server
// (400 naming the parameter), a command line in gransim analyze (exit 2
// naming --the-flag). Both read the same names, defaults and bounds.
#pragma once

#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/analysis/occupation_series.h"

namespace gran {

/// Where an analysis' parameters come from.
class ParamSource {
 public:
  virtual ~ParamSource() = default;
  virtual bool has(const std::string& name) const = 0;
  /// A finite number satisfying `ok`, or `fallback` when absent; refused
  /// naming the parameter and `allowed` otherwise.
  virtual double real(const std::string& name, double fallback, const std::function<bool(double)>& ok,
                      const std::string& allowed) const = 0;
  /// An integer in [lo, hi], or `fallback` when absent.
  virtual long long integer(const std::string& name, long long fallback, long long lo,
                            long long hi) const = 0;
  /// One of `options`, or `fallback` when absent.
  virtual std::string choice(const std::string& name, const std::string& fallback,
                             const std::vector<std::string>& options) const = 0;
  /// Refuses the value of `name` with `message` (naming it and what is allowed).
  [[noreturn]] virtual void refuse(const std::string& name, const std::string& message) const = 0;
};

/// What the series analyses need to know of where the series came from.
struct SeriesContext {
  bool deterministic = false;  ///< the mean field: one limit cycle, no noise
  /// The default of `clock`: "cycle" on the server, "t" in gransim analyze
  /// (whose input may be a gransim meanfield file, which has no cycles).
  std::string default_clock = "cycle";
};

struct AnalysisParam {
  const char* name;  ///< query key; --name with '_' as '-' in gransim analyze
  const char* help;  ///< one line: what it is, its default and range
};

struct AnalysisEntry {
  const char* name;     ///< GET /api/sessions/{id}/analysis/NAME
  const char* summary;  ///< one line
  /// "series": the occupation series (also gransim analyze NAME);
  /// "observables": an edmd session's time averages; "windows": its energy windows.
  const char* reads;
  std::vector<AnalysisParam> params;
  /// Series analyses: the samples it needs with these parameters.
  std::size_t (*min_samples)(const ParamSource&) = nullptr;
  /// Series analyses: reads the parameters (all of them, before any work)
  /// and returns the work that gives the answer.
  std::function<nlohmann::json()> (*prepare)(const OccupationSeries&, const ParamSource&,
                                             const SeriesContext&) = nullptr;

  bool on_series() const { return prepare != nullptr; }
  /// The parameter names, for a query's allowed keys.
  std::vector<std::string> param_names() const;
};

/// Every analysis, in the page's order.
std::span<const AnalysisEntry> analysis_table();
/// The row of `name`, or nullptr.
const AnalysisEntry* find_analysis(std::string_view name);

/// GET /api/analyses' "kinds": name, summary, reads and parameters of each.
nlohmann::json analysis_kinds_json();

}  // namespace gran
