#include "server/http/routes.h"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/util/format.h"
#include "core/analysis/krouskop_talbot.h"
#include "core/edmd/observables.h"
#include "core/analysis/occupation_series.h"
#include "core/analysis/profiles.h"
#include "server/io/analysis_json.h"
#include "server/io/analysis_table.h"
#include "server/io/observables_json.h"
#include "server/sessions/analysis_tasks.h"
#include "server/http/api_errors.h"
#include "server/http/http_query.h"
#include "server/sessions/sample_series.h"
#include "server/sessions/session.h"
#include "server/sessions/session_analysis.h"
#include "server/sessions/session_manager.h"

namespace gran {

namespace {

using nlohmann::json;

json base(const Session& session, const std::string& analysis) {
  return {{"id", session.id()}, {"analysis", analysis}};
}

/// GET .../analysis/NAME for an analysis of the occupation series (a row of kAnalyses).
void send_series_analysis(const AnalysisEntry& entry, SessionManager& mgr, AnalysisTasks& board,
                          const httplib::Request& req, httplib::Response& res) {
  const Query q(req, entry.param_names());
  const QueryParams params(q);
  auto session = mgr.get(req.matches[1]);
  SeriesContext context;
  context.deterministic = session->model() == SessionModel::kMeanField;
  // Its parameters are read on an empty series of the same shape before
  // anything is copied (a bad one cost a copy of the whole series), then
  // its memory is reserved.
  {
    const SeriesLayout layout = session->layout();
    OccupationSeries shape;
    shape.compartments = layout.compartments;
    shape.species = layout.species_count();
    (void)entry.prepare(shape, params, context);
  }
  const AnalysisTasks::Reservation memory(board, series_analysis_bytes(*session), entry.name);
  const SessionSeries s = copy_series(*session);
  const std::function<json()> work = entry.prepare(s.series, params, context);
  require_samples(*session, s, entry.min_samples(params), entry.name);
  json j = run_analysis(board, *session, entry.name, work);
  j["id"] = session->id();
  j["model"] = to_string(s.layout.model);
  send_json(res, 200, j);
}

/// GET .../analysis/velocity: the fits of P(v_x) per compartment and species.
void send_velocity(SessionManager& mgr, AnalysisTasks& board, const httplib::Request& req,
                   httplib::Response& res) {
  const Query q(req, find_analysis("velocity")->param_names());
  const double min_count = q.real(
      "min_count", 5.0, [](double x) { return x >= 0.0; }, "a number >= 0");
  auto session = mgr.get(req.matches[1]);
  const AnalysisTasks::Reservation memory(board, series_analysis_bytes(*session), "velocity");
  const SessionSeries s = copy_series(*session);
  require_samples(*session, s, 1, "velocity");
  const json obs = edmd_observables(*session, "velocity");
  const int full = full_compartment(s);
  json j = base(*session, "velocity");
  j["law"] = kVelocityLawText;
  j["full_compartment"] = full + 1;
  j["duration"] = obs["duration"];
  j["note"] =
      "histograms accumulated since t = 0; full = the compartment holding most heavy grains "
      "on average over the samples";
  json fits = json::array();
  const json& vx = obs.at("vx");
  const std::vector<std::string> names = obs.at("species").get<std::vector<std::string>>();
  // The fits and their jackknife refits are the analysis' work.
  run_analysis(board, *session, "velocity", [&] {
    for (std::size_t c = 0; c < vx.size(); ++c) {
      for (std::size_t m = 0; m < vx[c].size(); ++m) {
        json one = {{"compartment", c + 1},
                    {"role", static_cast<int>(c) == full ? "full" : "empty"},
                    {"species", m + 1},
                    {"name", m < names.size() ? names[m] : ""}};
        try {
          const Histogram h = histogram_from_json(vx[c][m]);
          double looks = 0.0;
          const std::vector<Histogram> blocks = vx_blocks_from_json(obs, c, m, looks);
          one.update(velocity_fit_json(rescale_histogram(h, h.underflow + h.overflow), min_count,
                                       blocks, looks));
        } catch (const std::invalid_argument& e) {
          one["error"] = e.what();  // e.g. an empty compartment: reported, not fatal
        }
        fits.push_back(one);
      }
    }
    return json();
  });
  j["fits"] = fits;
  send_json(res, 200, j);
}

/// GET .../analysis/profiles: figprofili's profiles and claims, with a reference.
void send_profiles(SessionManager& mgr, AnalysisTasks& board, const httplib::Request& req,
                   httplib::Response& res) {
  const Query q(req, find_analysis("profiles")->param_names());
  auto session = mgr.get(req.matches[1]);
  const json config = session->describe()["config"];
  const double barrier = config.contains("barrier") ? config["barrier"].value("height", 0.0) : 0.0;
  const double height = config.contains("box") ? config["box"].value("height", INFINITY) : INFINITY;
  const double above = q.real(
      "above", barrier, [height](double x) { return x >= 0.0 && x < height; },
      "a height in cm in [0, box.height = " + shortest(height) + ")");
  std::shared_ptr<Session> reference;
  if (q.has("reference")) reference = profile_reference(mgr, q.text("reference", ""));
  const AnalysisTasks::Reservation memory(board, series_analysis_bytes(*session), "profiles");
  const SessionSeries s = copy_series(*session);
  require_samples(*session, s, 1, "profiles");
  const json obs = edmd_observables(*session, "profiles");
  const int full = full_compartment(s);
  const Profiles full_p = profiles_from_json(obs.at("profiles_by_compartment").at(full));
  json j = base(*session, "profiles");
  j["full_compartment"] = full + 1;
  j["above"] = above;
  j["species"] = obs["species"];
  j["full"] = profiles_json(full_p);
  j["box"] = obs["profiles"];
  j["note"] =
      "time averages since t = 0: density in grains per cm^2, temperature <m v^2/2> in erg, "
      "per z bin; full = the compartment holding most heavy grains on average";
  Profiles ref_p;
  if (reference) {
    ref_p = profiles_from_json(edmd_observables(*reference, "profiles reference").at("profiles"));
    j["reference"] = {{"id", reference->id()}, {"profiles", profiles_json(ref_p)}};
  } else {
    j["reference"] = nullptr;
  }
  if (full_p.density.size() == 2) {
    try {
      const ProfileClaims c = profile_claims(full_p, reference ? &ref_p : nullptr, above);
      j["claims"] = {{"heavy_hotter_at_base", c.heavy_hotter_at_base},
                     {"temperature_crossover_z", json_number(c.temperature_crossover_z)},
                     {"density_peak_z", json_numbers(c.density_peak_z)},
                     {"light_fraction_above", json_number(c.light_fraction_above)},
                     {"decay_length", json_numbers(c.decay_length)},
                     {"density_ratio_above", json_numbers(c.density_ratio_above)},
                     {"temperature_ratio_above", json_numbers(c.temperature_ratio_above)},
                     {"temperature_base", json_numbers(c.temperature_base)},
                     {"temperature_above", json_numbers(c.temperature_above)}};
    } catch (const std::invalid_argument& e) {
      if (reference) {
        throw DomainError(ErrorKind::kBadInput, "reference: " + std::string(e.what()), "reference");
      }
      j["claims"] = nullptr;
      j["claims_error"] = e.what();
    }
  } else {
    j["claims"] = nullptr;
    j["claims_error"] = "the claims of figprofili are about two species";
  }
  send_json(res, 200, j);
}

/// GET .../analysis/energy: figdeltaE's windows, binned by the light count.
void send_energy(SessionManager& mgr, AnalysisTasks& board, const httplib::Request& req,
                 httplib::Response& res) {
  const Query q(req, find_analysis("energy")->param_names());
  // Eq. f21's mu and the weights of dK (core/analysis/krouskop_talbot.h).
  KTReading reading;
  reading.mu = q.choice("mu", "reduced_mass", {"reduced_mass", "mass_fraction"}) == "reduced_mass"
                   ? KTMu::kReducedMass
                   : KTMu::kMassFraction;
  reading.count = q.choice("count", "per_participant", {"per_participant", "per_collision"}) ==
                          "per_participant"
                      ? KTCount::kPerParticipant
                      : KTCount::kPerCollision;
  auto session = mgr.get(req.matches[1]);
  const EnergyWindows w = analysable_energy_windows(*session);
  const json bins = run_analysis(board, *session, "energy", [&] {
    json list = json::array();
    for (const KTBin& b : bin_by_light_count(w.full, w.m1, w.m2, w.r)) {
      list.push_back(kt_bin_json(b, reading));
    }
    return list;
  });
  const auto counts = [](const std::array<double, 3>& c) {
    return json{{"11", c[0]}, {"12", c[1]}, {"22", c[2]}};
  };
  json j = base(*session, "energy");
  j["window_cycles"] = w.window_cycles;
  j["windows"] = {{"full", w.full.size()},
                  {"split", w.split},
                  {"closed", w.closed},
                  {"dropped", w.dropped},
                  {"since_cycle", json_number(w.since_cycle)},
                  {"until_cycle", json_number(w.until_cycle)}};
  j["masses"] = {w.m1, w.m2};
  j["r"] = w.r;
  j["collisions"] = {{"full", counts(w.collisions_full)}, {"both", counts(w.collisions_all)}};
  j["mu"] = to_string(reading.mu);
  j["count"] = to_string(reading.count);
  j["bins"] = bins;
  j["note"] =
      "windows of window_cycles driving periods; full = the compartment holding more heavy "
      "grains over a window (time average); N~ = its time-averaged light count; T1, T2 the "
      "exact time averages of <m v^2/2> there (erg); M11, M12, M22 collisions per second "
      "there; dE and dK1, dK2 of eq. f21 with mu and count as given (reduced_mass: erg; "
      "mass_fraction, the literal reading: cm^2/s^2); readings: dK1, dK2 in all four "
      "(docs/analysis.md)";
  send_json(res, 200, j);
}

}  // namespace

void install_analysis_routes(const AddRoute& route, SessionManager& sessions,
                             AnalysisTasks& tasks) {
  const std::string base_path = "/api/sessions/([^/]+)/analysis/";
  SessionManager* mgr = &sessions;
  AnalysisTasks* board = &tasks;

  route("GET", "/api/analyses", [board](const httplib::Request& req, httplib::Response& res) {
    check_query(req, {});
    send_json(res, 200,
              {{"running", board->list()},
               {"limit_seconds", board->max_seconds()},
               {"kinds", analysis_kinds_json()}});
  });

  // The analyses of the occupation series: one route each, from the table.
  for (const AnalysisEntry& a : analysis_table()) {
    if (!a.on_series()) continue;
    const AnalysisEntry* entry = &a;
    route("GET", base_path + a.name,
          [mgr, board, entry](const httplib::Request& req, httplib::Response& res) {
            send_series_analysis(*entry, *mgr, *board, req, res);
          });
  }

  route("GET", base_path + "velocity",
        [mgr, board](const httplib::Request& req, httplib::Response& res) {
          send_velocity(*mgr, *board, req, res);
        });

  route("GET", base_path + "profiles",
        [mgr, board](const httplib::Request& req, httplib::Response& res) {
          send_profiles(*mgr, *board, req, res);
        });

  route("GET", base_path + "energy",
        [mgr, board](const httplib::Request& req, httplib::Response& res) {
          send_energy(*mgr, *board, req, res);
        });
}

}  // namespace gran
