#include "server/io/mean_field_json.h"

#include <cmath>
#include <string>

#include "server/io/json_reader.h"
#include "server/io/presets.h"

namespace gran {
namespace {

using nlohmann::json;

std::vector<std::vector<double>> read_table(const json& j, const std::string& path) {
  if (!j.is_array())
    throw FieldError(path, "expected a list (one row per compartment), got " + show_json(j));
  std::vector<std::vector<double>> t;
  for (size_t a = 0; a < j.size(); ++a) {
    const std::string row = path + "." + std::to_string(a);
    if (!j[a].is_array())
      throw FieldError(row, "expected a list (one number per species), got " + show_json(j[a]));
    std::vector<double> r;
    for (size_t mu = 0; mu < j[a].size(); ++mu) {
      if (!j[a][mu].is_number())
        throw FieldError(row + "." + std::to_string(mu),
                         "expected a number, got " + show_json(j[a][mu]));
      r.push_back(j[a][mu].get<double>());
    }
    t.push_back(std::move(r));
  }
  return t;
}

// A number that may also be null (= not given). Returns true when a number.
bool nullable_number(ObjectReader& in, const char* key, double& out) {
  const json* v = in.get(key);
  if (!v || v->is_null()) return false;
  if (!v->is_number())
    throw FieldError(key, "expected a number or null, got " + show_json(*v));
  out = v->get<double>();
  if (!std::isfinite(out)) throw FieldError(key, "expected a finite number");
  return true;
}

void throw_first_issue(const std::vector<ConfigIssue>& issues) {
  if (issues.empty()) return;
  std::string msg;
  for (size_t k = 0; k < issues.size(); ++k) {
    if (k) msg += "; ";
    msg += issues[k].field + " = " + issues[k].value + ": allowed " + issues[k].allowed;
  }
  throw FieldError(issues.front().field, "got " + issues.front().value + ": allowed " +
                                             issues.front().allowed +
                                             (issues.size() > 1 ? " (all: " + msg + ")" : ""));
}

using ojson = nlohmann::ordered_json;

ojson complex_list(const std::vector<std::complex<double>>& v) {
  ojson out = ojson::array();
  for (const auto& c : v) out.push_back({c.real(), c.imag()});
  return out;
}

ojson number_or_null(double x, bool valid) { return valid ? ojson(x) : ojson(nullptr); }

}  // namespace

MeanFieldParams mean_field_params_from_json(const json& doc) {
  ObjectReader in(doc, "");
  MeanFieldParams p;
  in.ignore(preset_metadata_keys());
  in.ignore({"sweep"});
  if (const json* model = in.get("model"); model && *model != "meanfield")
    throw FieldError("model", "got " + show_json(*model) + ": allowed \"meanfield\" here");
  if (const json* list = in.get("species")) {
    if (!list->is_array() || list->empty())
      throw FieldError("species", "expected a non-empty list of {name, count, mass}");
    p.species.clear();
    for (size_t i = 0; i < list->size(); ++i) {
      const std::string path = "species." + std::to_string(i);
      ObjectReader s((*list)[i], path);
      MeanFieldSpecies sp;
      sp.name = "species" + std::to_string(i);
      s.string("name", sp.name);
      s.number("count", sp.count);
      s.number("mass", sp.mass);
      s.finish();
      p.species.push_back(sp);
    }
  }
  in.integer("compartments", p.compartments, 2, 64);
  in.number("r", p.r);
  in.number("tau_s", p.tau_s);
  in.number("u_s", p.u_s);
  in.number("sigma", p.sigma);
  in.number("area", p.area);
  in.number("Lx", p.Lx);
  double R = p.R_MF, eta = 0.0;
  const bool has_R = nullable_number(in, "R_MF", R);
  const bool has_eta = nullable_number(in, "eta", eta);
  if (has_R && has_eta)
    throw FieldError("eta", "given together with R_MF: give one of them (set the other to null)");
  if (has_eta) {
    p.eta_given = true;
    p.eta = eta;
  } else {
    if (!has_R && in.has("R_MF"))
      throw FieldError("R_MF", "null, and no eta given: give R_MF or eta");
    p.R_MF = R;
  }
  const int ex = in.choice("exchange_energy", {"printed", "derived"});
  if (ex >= 0) p.exchange = ex == 0 ? ExchangeEnergy::kPrinted : ExchangeEnergy::kDerived;
  in.boolean("fixed_temperatures", p.fixed_temperatures);
  in.number("t_end", p.t_end);
  in.number("output_interval", p.output_interval);
  in.number("rtol", p.rtol);
  in.number("atol", p.atol);
  if (const json* init = in.get("initial")) {
    ObjectReader i(*init, "initial");
    i.number("asymmetry", p.initial.asymmetry);
    if (const json* n = i.get("n")) p.initial.n = read_table(*n, "initial.n");
    if (const json* T = i.get("T")) p.initial.T = read_table(*T, "initial.T");
    i.finish();
  }
  in.finish();
  throw_first_issue(p.validate());
  return p;
}

json mean_field_params_to_json(const MeanFieldParams& p) {
  json species = json::array();
  for (const auto& s : p.species)
    species.push_back({{"name", s.name}, {"count", s.count}, {"mass", s.mass}});
  json init = {{"asymmetry", p.initial.asymmetry}};
  if (!p.initial.n.empty()) init["n"] = p.initial.n;
  if (!p.initial.T.empty()) init["T"] = p.initial.T;
  json j = {{"model", "meanfield"},
            {"species", species},
            {"compartments", p.compartments},
            {"r", p.r},
            {"tau_s", p.tau_s},
            {"u_s", p.u_s},
            {"sigma", p.sigma},
            {"area", p.area},
            {"Lx", p.Lx},
            {"exchange_energy", to_string(p.exchange)},
            {"fixed_temperatures", p.fixed_temperatures},
            {"t_end", p.t_end},
            {"output_interval", p.output_interval},
            {"rtol", p.rtol},
            {"atol", p.atol},
            {"initial", init}};
  if (p.eta_given) {
    j["eta"] = p.eta;
    j["R_MF"] = nullptr;
  } else {
    j["R_MF"] = p.R_MF;
  }
  return j;
}

PhaseSweep phase_sweep_from_json(const json& doc) {
  PhaseSweep s;
  s.base = mean_field_params_from_json(doc);
  const json* sw = doc.is_object() && doc.contains("sweep") ? &doc["sweep"] : nullptr;
  if (!sw) throw FieldError("sweep", "missing: a phase diagram needs a \"sweep\" object");
  ObjectReader in(*sw, "sweep");
  const int axis = in.choice("axis", {"mass_ratio", "heavy_fraction"});
  if (axis < 0) throw FieldError("sweep.axis", "missing: allowed \"mass_ratio\", \"heavy_fraction\"");
  s.axis = axis == 0 ? SweepAxis::kMassRatio : SweepAxis::kHeavyFraction;
  in.number("x_min", s.x_min);
  in.number("x_max", s.x_max);
  in.integer("nx", s.nx, 1, 1024);
  in.number("R_min", s.R_min);
  in.number("R_max", s.R_max);
  in.integer("ny", s.ny, 2, 1024);
  in.integer("bisection_steps", s.bisection_steps, 0, 60);
  in.integer("threads", s.threads, 0, 256);
  in.number("t_max", s.run.t_max);
  in.finish();
  throw_first_issue(s.validate());
  return s;
}

void validate_mean_field_document(const json& doc) {
  if (doc.is_object() && doc.contains("sweep")) phase_sweep_from_json(doc);
  else mean_field_params_from_json(doc);
}

ojson mean_field_state_json(const MeanFieldModel& m, double t, const double* y) {
  ojson n = ojson::array(), T = ojson::array();
  for (int a = 0; a < m.compartments(); ++a) {
    ojson nr = ojson::array(), Tr = ojson::array();
    for (int mu = 0; mu < m.species(); ++mu) {
      nr.push_back(m.n(y, a, mu));
      Tr.push_back(m.T(y, a, mu));
    }
    n.push_back(nr);
    T.push_back(Tr);
  }
  return {{"t", t}, {"n", n}, {"T", T}};
}

ojson fixed_point_json(const MeanFieldModel& m, const FixedPoint& fp) {
  ojson j = mean_field_state_json(m, 0.0, fp.state.data());
  j.erase("t");
  j["symmetric"] = fp.symmetric;
  j["stable"] = fp.stable;
  j["residual"] = fp.residual;
  j["eigenvalues"] = complex_list(fp.eigenvalues);
  return j;
}

ojson regime_summary_json(const MeanFieldModel& m, const RegimeResult& r) {
  const bool osc = r.regime == Regime::kOscillating;
  ojson fps = ojson::array();
  for (const auto& fp : r.fixed_points) fps.push_back(fixed_point_json(m, fp));
  // The eigenvalues of the state the run ends in: its fixed point when it
  // settled, else those of the symmetric state (whose instability drives the
  // oscillation).
  const FixedPoint& here = (!osc && r.fixed_points.size() > 1) ? r.fixed_points.back()
                                                               : r.fixed_points.front();
  return {{"regime", to_string(r.regime)},
          {"period", number_or_null(r.period, osc && r.period > 0.0)},
          {"amplitude", number_or_null(r.amplitude, osc)},
          {"R_MF", m.params().control_parameter()},
          {"eta", m.eta()},
          {"fixed_points", fps},
          {"eigenvalues", complex_list(here.eigenvalues)},
          {"converged", r.converged},
          {"t_classified", r.t_end},
          {"steps", r.steps},
          {"note", r.note}};
}

ojson phase_diagram_json(const PhaseDiagram& d) {
  const bool mass = d.sweep.axis == SweepAxis::kMassRatio;
  ojson grid = ojson::array();
  for (const auto& g : d.grid) {
    const bool osc = g.regime == Regime::kOscillating;
    grid.push_back({{"x", g.x},
                    {"R_MF", g.R},
                    {"regime", to_string(g.regime)},
                    {"converged", g.converged},
                    {"period", number_or_null(g.period, osc && g.period > 0.0)},
                    {"amplitude", number_or_null(g.amplitude, osc)},
                    {"lead_eigenvalue", {g.lead_re, g.lead_im}}});
  }
  ojson trans = ojson::array();
  for (const auto& t : d.transitions) {
    const bool osc = t.below == Regime::kOscillating || t.above == Regime::kOscillating;
    trans.push_back({{"x", t.x},
                     {"R_MF", t.R},
                     {"R_MF_bracket", {t.R_lo, t.R_hi}},
                     {"below", to_string(t.below)},
                     {"above", to_string(t.above)},
                     {"onset", t.onset},
                     {"period_near", number_or_null(t.period_near, osc)},
                     {"amplitude_near", number_or_null(t.amplitude_near, osc)}});
  }
  ojson hopf = ojson::array(), pitch = ojson::array();
  for (const auto& s : d.stability) {
    ojson e = {{"x", s.x}, {"R_MF", s.R}, {"loses_stability_above", s.loses}};
    if (s.kind == "hopf") {
      e["omega"] = s.omega;
      e["period_linear"] = s.omega > 0.0 ? 2.0 * M_PI / s.omega : 0.0;
      hopf.push_back(e);
    } else {
      pitch.push_back(e);
    }
  }
  return {{"x_name", mass ? "m2/m1" : "N2/N"},
          {"axis", to_string(d.sweep.axis)},
          {"y_name", "R_MF"},
          {"x", d.xs},
          {"R_MF", d.Rs},
          {"params", ojson(mean_field_params_to_json(d.sweep.base))},
          {"grid", grid},
          {"transitions", trans},
          {"hopf", hopf},
          {"pitchfork", pitch},
          {"runs", d.runs},
          {"threads", d.threads},
          {"seconds", d.seconds}};
}

ojson phase_document_json(const PhaseDiagram& d, const std::string& preset, const json& doc) {
  ojson j = phase_diagram_json(d);
  if (!preset.empty()) j["preset"] = preset;
  if (doc.contains("figure")) j["figure"] = doc["figure"];
  return j;
}

}  // namespace gran
