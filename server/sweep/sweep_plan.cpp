// The plan, the per-point run and the record of a sweep: see
// server/sweep/sweep_plan.h.
#include "server/sweep/sweep_plan.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <stdexcept>

#include "core/edmd/simulation.h"
#include "core/util/format.h"
#include "core/util/task.h"
#include "server/io/config_json.h"
#include "server/io/json_path.h"
#include "server/io/json_reader.h"

namespace gran {

namespace {

using ojson = nlohmann::ordered_json;

constexpr std::size_t kMaxPoints = kMaxCliSweepPoints;

// "a<sep>b<sep>c" split at `sep` (an empty text gives one empty item).
std::vector<std::string> split_at(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t at = text.find(sep, start);
    out.push_back(text.substr(start, at - start));
    if (at == std::string::npos) return out;
    start = at + 1;
  }
}

UsageError axis_error(const std::string& key, const std::string& what) {
  return UsageError{"--axis " + key + ": " + what};
}

// A number of a range, the whole text (strtod would stop at a ':').
bool read_double(const std::string& text, double& v) {
  char* end = nullptr;
  v = std::strtod(text.c_str(), &end);
  return !text.empty() && *end == '\0' && std::isfinite(v);
}

bool integral_text(const std::string& text) {
  return !text.empty() && text.find_first_not_of("+-0123456789") == std::string::npos;
}

std::vector<nlohmann::json> range_values(const std::string& key, const std::string& text,
                                         std::size_t max_values) {
  const std::vector<std::string> parts = split_at(text, ':');
  const std::string allowed = "allowed lo:hi:n or lo:hi:n:log with finite lo, hi and n in [2, " +
                              std::to_string(kMaxPoints) + "]";
  double lo = 0.0, hi = 0.0;
  if (parts.size() < 3 || parts.size() > 4 || !read_double(parts[0], lo) ||
      !read_double(parts[1], hi))
    throw axis_error(key, "range " + text + ": " + allowed);
  char* end = nullptr;
  const long n = std::strtol(parts[2].c_str(), &end, 10);
  if (parts[2].empty() || *end != '\0' || n < 2 || n > static_cast<long>(kMaxPoints))
    throw axis_error(key, "range " + text + ": n = " + parts[2] + ", " + allowed);
  if (static_cast<std::size_t>(n) > max_values)
    throw axis_error(key, "range " + text + ": n = " + parts[2] + " values, more than the " +
                              std::to_string(max_values) + " points the sweep may still have");
  const bool log = parts.size() == 4;
  if (log && parts[3] != "log")
    throw axis_error(key, "range " + text + ": '" + parts[3] + "', " + allowed);
  if (log && !(lo > 0.0 && hi > 0.0))
    throw axis_error(key, "range " + text + ": a log range needs lo > 0 and hi > 0");
  std::vector<double> v(static_cast<std::size_t>(n));
  for (long k = 0; k < n; ++k) {
    const double f = static_cast<double>(k) / static_cast<double>(n - 1);
    v[static_cast<std::size_t>(k)] = log ? lo * std::pow(hi / lo, f) : lo + (hi - lo) * f;
  }
  v.front() = lo;  // the ends exactly as given
  v.back() = hi;
  bool integers = !log && integral_text(parts[0]) && integral_text(parts[1]);
  for (double x : v) integers = integers && x == std::floor(x) && std::fabs(x) < 9e15;
  std::vector<nlohmann::json> out;
  out.reserve(v.size());
  for (double x : v) out.push_back(integers ? nlohmann::json(static_cast<long long>(x)) : nlohmann::json(x));
  return out;
}

// The message of the exception in flight (a config's problems).
std::string current_message() {
  try {
    throw;
  } catch (const UsageError& e) {
    return e.message;
  } catch (const std::exception& e) {
    return e.what();
  }
}

// Checks that doc makes a config the run can start from.
void check_doc(const SweepSpec& spec, const nlohmann::json& doc) {
  const SimConfig config = sim_config_from_json(doc);
  spec.length.check_drive(config.drive.frequency);
}

ojson number_or_null(double x) { return json_number<ojson>(x); }

double number_of(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : SweepRecord::kNaN;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string csv_number(double x) { return std::isfinite(x) ? shortest(x) : std::string(); }

}  // namespace

std::string point_label(const SweepSpec& spec, const SweepPoint& p) {
  std::string s;
  for (std::size_t a = 0; a < spec.axes.size(); ++a)
    s += spec.axes[a].key + "=" + p.values[a].dump() + ", ";
  return s + "seed " + std::to_string(p.seed);
}

ParamAxis parse_axis(const std::string& text, std::size_t max_values) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw UsageError{"--axis " + text + ": allowed key=v1,v2,... or key=lo:hi:n[:log]"};
  ParamAxis axis;
  axis.key = text.substr(0, eq);
  const std::string values = text.substr(eq + 1);
  if (values.empty()) throw axis_error(axis.key, "empty axis: give v1,v2,... or lo:hi:n[:log]");
  if (values.find(':') != std::string::npos && values.find(',') == std::string::npos) {
    axis.values = range_values(axis.key, values, max_values);
    return axis;
  }
  const std::size_t count =
      1 + static_cast<std::size_t>(std::count(values.begin(), values.end(), ','));
  if (count > max_values)
    throw axis_error(axis.key, std::to_string(count) + " values, more than the " +
                                   std::to_string(max_values) + " points the sweep may still have");
  for (const std::string& item : split_at(values, ',')) {
    if (item.empty()) throw axis_error(axis.key, "an empty value in '" + values + "'");
    axis.values.push_back(parse_assigned_value(item));
  }
  return axis;
}

ojson SweepSpec::identity() const {
  ojson axes_j = ojson::array();
  for (const ParamAxis& a : axes) axes_j.push_back({{"key", a.key}, {"values", a.values}});
  ojson len;
  if (length.cycles) len["cycles"] = *length.cycles;
  if (length.seconds) len["time"] = *length.seconds;
  if (length.events) len["events"] = *length.events;
  ojson id{{"base", base},
           {"axes", axes_j},
           {"seeds", seeds.empty() ? ojson(nullptr) : ojson(seeds)},
           {"length", len},
           {"output", summary_only ? "summary" : runner ? "json" : "ndjson"}};
  // Only a runner's sweep has the key, so that gransim sweep's DIRs of
  // before it resume.
  if (!analysis.empty()) id["analysis"] = analysis;
  return id;
}

std::string sweep_point_file(const SweepSpec& spec, std::size_t id, std::size_t total) {
  const std::size_t digits =
      std::max<std::size_t>(4, std::to_string(total == 0 ? 0 : total - 1).size());
  std::string name = std::to_string(id);
  name.insert(0, digits > name.size() ? digits - name.size() : 0, '0');
  return "points/p" + name + (spec.summary_only || spec.runner ? ".json" : ".ndjson");
}

std::vector<SweepPoint> plan_sweep(const SweepSpec& spec) {
  try {
    check_doc(spec, spec.base);
  } catch (...) {
    throw UsageError{"the base config (--preset/--config with --set): " + current_message()};
  }
  std::size_t total = spec.seeds.empty() ? 1 : spec.seeds.size();
  for (std::size_t a = 0; a < spec.axes.size(); ++a) {
    const ParamAxis& axis = spec.axes[a];
    if (axis.values.empty()) throw axis_error(axis.key, "empty axis");
    if (axis.key == "seed" && !spec.seeds.empty())
      throw axis_error(axis.key, "the seed is an axis and --seeds as well; give one of them");
    for (std::size_t b = 0; b < a; ++b)
      if (spec.axes[b].key == axis.key) throw axis_error(axis.key, "given twice");
    for (const nlohmann::json& v : axis.values) {
      try {
        nlohmann::json doc = spec.base;
        set_at_path(doc, axis.key, v);
        check_doc(spec, doc);
      } catch (...) {
        throw axis_error(axis.key, "value " + v.dump() + ": " + current_message());
      }
    }
    if (total > kMaxPoints / axis.values.size())
      throw axis_error(axis.key, "the sweep would have more than " + std::to_string(kMaxPoints) +
                                     " points");
    total *= axis.values.size();
  }
  std::vector<SweepPoint> points(total);
  const std::size_t nseeds = spec.seeds.empty() ? 1 : spec.seeds.size();
  for (std::size_t id = 0; id < total; ++id) {
    SweepPoint& p = points[id];
    p.id = id;
    p.doc = spec.base;
    std::size_t rest = id / nseeds;
    p.values.resize(spec.axes.size());
    for (std::size_t a = spec.axes.size(); a-- > 0;) {
      const ParamAxis& axis = spec.axes[a];
      p.values[a] = axis.values[rest % axis.values.size()];
      rest /= axis.values.size();
    }
    for (std::size_t a = 0; a < spec.axes.size(); ++a)
      set_at_path(p.doc, spec.axes[a].key, p.values[a]);
    if (!spec.seeds.empty()) p.doc["seed"] = spec.seeds[id % nseeds];
    p.seed = p.doc.value("seed", std::uint64_t{0});
    p.file = sweep_point_file(spec, id, total);
    try {
      check_doc(spec, p.doc);
    } catch (...) {
      throw UsageError{"--axis: point " + std::to_string(id) + " (" + point_label(spec, p) +
                       "): " + current_message()};
    }
  }
  return points;
}

PointOutcome run_point(const SweepSpec& spec, const SweepPoint& point, std::ostream* ndjson) {
  PointOutcome o;
  o.id = point.id;
  const auto start = std::chrono::steady_clock::now();
  try {
    const SimConfig config = sim_config_from_json(point.doc);
    Simulation sim(config);
    std::vector<OccupationSample> samples;
    RunOutput output;
    output.ndjson = spec.summary_only ? nullptr : ndjson;
    output.on_sample = [&](const OccupationSample& s) { samples.push_back(s); };
    output.wall_in_summary = false;
    const RunEnd end = run_simulation(sim, spec.length, output);
    if (end.error.empty() && ndjson) *ndjson << end.summary.dump() << '\n';
    o.record = sweep_record(config, samples, sim.observables());
    o.has_record = true;
    o.file_written = true;
    o.ok = end.error.empty();
    o.message = end.error;
  } catch (const TaskStopped&) {
    throw;
  } catch (...) {
    o.ok = false;
    o.message = current_message();
  }
  o.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return o;
}

ojson outcome_json(const PointOutcome& o) {
  ojson j{{"id", o.id},
          {"status", o.ok ? "done" : "failed"},
          {"message", o.message.empty() ? ojson(nullptr) : ojson(o.message)},
          {"wall_seconds", o.wall_seconds}};
  if (o.has_record) {
    const SweepRecord& r = o.record;
    ojson t = ojson::array();
    for (double x : r.temperature) t.push_back(number_or_null(x));
    j["record"] = {{"samples", r.samples},
                   {"heavy_left_mean", number_or_null(r.heavy_left_mean)},
                   {"heavy_left_sd", number_or_null(r.heavy_left_sd)},
                   {"light_left_mean", number_or_null(r.light_left_mean)},
                   {"light_left_sd", number_or_null(r.light_left_sd)},
                   {"regime", r.regime.empty() ? ojson(nullptr) : ojson(r.regime)},
                   {"regime_confidence", number_or_null(r.regime_confidence)},
                   {"regime_error", r.regime_error.empty() ? ojson(nullptr) : ojson(r.regime_error)},
                   {"switches", r.switches},
                   {"temperature", t}};
  } else {
    j["record"] = nullptr;
  }
  return j;
}

PointOutcome outcome_from_json(const nlohmann::json& j) {
  PointOutcome o;
  o.id = j.at("id").get<std::size_t>();
  o.ok = j.at("status") == "done";
  if (j.at("message").is_string()) o.message = j["message"].get<std::string>();
  o.wall_seconds = j.at("wall_seconds").get<double>();
  const nlohmann::json& r = j.at("record");
  if (r.is_object()) {
    o.has_record = true;
    SweepRecord& s = o.record;
    s.samples = r.at("samples").get<std::size_t>();
    s.heavy_left_mean = number_of(r, "heavy_left_mean");
    s.heavy_left_sd = number_of(r, "heavy_left_sd");
    s.light_left_mean = number_of(r, "light_left_mean");
    s.light_left_sd = number_of(r, "light_left_sd");
    if (r.at("regime").is_string()) s.regime = r["regime"].get<std::string>();
    if (r.at("regime_error").is_string()) s.regime_error = r["regime_error"].get<std::string>();
    s.regime_confidence = number_of(r, "regime_confidence");
    s.switches = r.at("switches").get<int>();
    for (const nlohmann::json& t : r.at("temperature"))
      s.temperature.push_back(t.is_number() ? t.get<double>() : SweepRecord::kNaN);
  }
  return o;
}

ojson sweep_point_json(const SweepSpec& spec_, const SweepPoint& p, const SweepEntry& e) {
  ojson values = ojson::object();
  for (std::size_t a = 0; a < spec_.axes.size(); ++a)
    values[spec_.axes[a].key] = ojson(p.values[a]);
  PointOutcome o;
  o.id = p.id;
  o.ok = e.status == "done";
  o.message = e.message;
  o.wall_seconds = e.wall_seconds;
  o.has_record = e.has_record;
  o.record = e.record;
  ojson j{{"id", p.id}, {"file", p.file}, {"values", values}, {"seed", p.seed}};
  const ojson outcome = outcome_json(o);
  for (const auto& [k, v] : outcome.items())
    if (k != "id") j[k] = v;
  j["status"] = e.status;
  return j;
}

std::string sweep_points_csv(const SweepSpec& spec_, const std::vector<SweepPoint>& points_,
                             const std::vector<SweepEntry>& entries_) {
  // The species columns are the base's (a list of points given one by one,
  // server/cli/reproduce/reproduce_sweep.h, has its configs as the base: the
  // first point's then).
  const nlohmann::json& named =
      spec_.base.is_object() || points_.empty() ? spec_.base : points_.front().doc;
  std::vector<std::string> species;
  for (const SpeciesDef& s : sim_config_from_json(named).species) species.push_back(s.name);
  std::vector<std::string> row{"id"};
  std::string csv;
  const auto flush = [&] {
    for (std::size_t k = 0; k < row.size(); ++k) {
      if (k) csv.push_back(',');
      csv.append(csv_field(row[k]));
    }
    csv.push_back('\n');
    row.clear();
  };
  for (const ParamAxis& a : spec_.axes) row.push_back(a.key);
  for (const char* h : {"seed", "status", "heavy_left_mean", "heavy_left_sd", "light_left_mean",
                        "light_left_sd", "regime", "regime_confidence", "switches"})
    row.emplace_back(h);
  for (std::size_t k = 0; k < species.size(); ++k)
    row.push_back("T_" + (species[k].empty() ? std::to_string(k + 1) : species[k]) + "_erg");
  flush();
  for (std::size_t id = 0; id < points_.size(); ++id) {
    const SweepPoint& p = points_[id];
    const SweepEntry& e = entries_[id];
    const SweepRecord& r = e.record;
    row.push_back(std::to_string(id));
    for (const nlohmann::json& v : p.values) row.push_back(v.is_string() ? v.get<std::string>() : v.dump());
    row.push_back(std::to_string(p.seed));
    row.push_back(e.status);
    const bool has = e.has_record;
    for (double x : {r.heavy_left_mean, r.heavy_left_sd, r.light_left_mean, r.light_left_sd})
      row.push_back(has ? csv_number(x) : std::string());
    row.push_back(has ? r.regime : std::string());
    row.push_back(has ? csv_number(r.regime_confidence) : std::string());
    row.push_back(has && r.switches >= 0 ? std::to_string(r.switches) : std::string());
    for (std::size_t k = 0; k < species.size(); ++k)
      row.push_back(has && k < r.temperature.size() ? csv_number(r.temperature[k]) : std::string());
    flush();
  }
  return csv;
}

}  // namespace gran
