// gransim meanfield: one mean-field run from a preset or a config file,
// NDJSON out: one {"t", "n", "T"} line per output time (compartment-major),
// then one {"summary": {...}} line with the regime, period, amplitude,
// R_MF, eta, fixed points and eigenvalues.
//
//   gransim meanfield (--preset NAME | --config FILE.json)
//       [--set key.path=value ...] [--t-end T] [--dt DT] [--out FILE]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/meanfield/mean_field.h"
#include "core/meanfield/mean_field_analysis.h"
#include "server/cli/cli.h"
#include "server/io/mean_field_json.h"

namespace gran {
namespace {

using nlohmann::json;

const char* kMeanFieldUsage =
    "usage: gransim meanfield (--preset NAME | --config FILE.json)\n"
    "                         [--set key.path=value ...] [--t-end T] [--dt DT] [--out FILE]\n"
    "\n"
    "Integrates the mean-field model (SUNDIALS CVODE) and writes NDJSON: one line\n"
    "{\"t\", \"n\": [[n_a1, n_a2], ...], \"T\": [[...], ...]} per output time (every DT,\n"
    "default the preset's output_interval = 1 tau_s) up to T (default t_end), then\n"
    "{\"summary\": {\"regime\", \"period\", \"amplitude\", \"R_MF\", \"eta\", \"fixed_points\",\n"
    "\"eigenvalues\", ...}}. Units: tau_s, u_s. --set R_MF=12, --set species.1.mass=4,\n"
    "--set species.1.count=20, --set exchange_energy=derived, --set eta=0.1 (with\n"
    "--set R_MF=null). See docs/mean-field.md.\n";

double positive_number(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v) || !(v > 0.0))
    throw UsageError{flag + " = " + text + ": allowed a finite number > 0"};
  return v;
}

}  // namespace

int meanfield_main(const std::vector<std::string>& args) {
  ModelArgs source;
  std::string out_path;
  double t_end = 0.0, dt = 0.0;
  const auto flag = [&](const std::string& a, const ArgValue& value) {
    if (a == "--t-end") {
      t_end = positive_number(a, value());
    } else if (a == "--dt") {
      dt = positive_number(a, value());
    } else if (a == "--out") {
      out_path = value();
    } else {
      return false;
    }
    return true;
  };
  if (!parse_command_args(args, kMeanFieldUsage, source, flag)) return 0;
  const json doc = load_model_document(source, "meanfield");
  MeanFieldParams p = mean_field_params_from_json(doc);
  if (t_end > 0.0) p.t_end = t_end;
  if (dt > 0.0) p.output_interval = dt;
  const MeanFieldModel model(p);

  std::ofstream file;
  if (!out_path.empty()) {
    file.open(out_path);
    if (!file) throw std::runtime_error("--out " + out_path + ": cannot open for writing");
  }
  std::ostream& out = out_path.empty() ? std::cout : file;

  RegimeOptions o;
  // Outputs up to t_end; the classification may look further (up to 20000
  // tau_s, stopping once classified) so that a short --t-end still gets a verdict.
  o.t_max = std::max(p.t_end, 20000.0);
  o.output_until = p.t_end;
  o.output_interval = p.output_interval;
  const RegimeResult r = classify_run(model, o, [&](double t, const double* y) {
    out << mean_field_state_json(model, t, y).dump() << '\n';
  });
  out << nlohmann::ordered_json{{"summary", regime_summary_json(model, r)}}.dump() << '\n';
  out.flush();
  if (!out) throw std::runtime_error("writing the output failed");
  std::fprintf(stderr, "gransim meanfield: %s (%s), %ld steps, classified at t = %.1f tau_s\n",
               to_string(r.regime), r.converged ? "converged" : "not converged", r.steps, r.t_end);
  return 0;
}

}  // namespace gran
