#include "server/sessions/session_engine.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "core/analysis/control_parameter.h"
#include "core/util/format.h"
#include "core/edmd/simulation.h"
#include "server/io/errors.h"
#include "server/io/config_json.h"
#include "server/io/json_reader.h"
#include "server/io/observables_json.h"
#include "server/sessions/mean_field_engine.h"

namespace gran {

using nlohmann::json;

namespace {

SamplingDef sampling_for(const EngineSpec& spec) {
  SamplingDef s;
  s.every_cycles = spec.sample_every;
  s.averages = spec.looks ? SamplingDef::Averages::kLooks : SamplingDef::Averages::kExact;
  return s;
}

class EdmdEngine final : public SessionEngine {
 public:
  EdmdEngine(SimConfig requested, double sample_every, Simulation sim)
      : requested_(std::move(requested)), sample_every_(sample_every), sim_(std::move(sim)) {
    layout_.model = SessionModel::kEdmd;
    layout_.compartments = sim_.config().compartments;
    for (const SpeciesDef& s : sim_.config().species) layout_.species.push_back(s.name);
    start_windows();
  }

  SessionModel model() const override { return SessionModel::kEdmd; }
  const SeriesLayout& layout() const override { return layout_; }
  double sample_every() const override { return sample_every_; }
  double time() const override { return sim_.time(); }
  double cycle() const override { return sim_.cycle(); }
  std::uint64_t events() const override { return sim_.events(); }

  bool advance(double target_cycle, std::uint64_t budget, double max_cycles) override {
    const double c = sim_.cycle();
    // Done only once past the target: a chunk the event budget stopped within
    // round-off short of it still owes the sample due at the target.
    if (c >= target_cycle) return true;
    // At most kMaxSamplesPerChunk samples per chunk, however dense the sampling.
    max_cycles = std::min(max_cycles, static_cast<double>(kMaxSamplesPerChunk) * sample_every_);
    // A chunk that ends the run aims a hair (1e-9 relative) past the target,
    // so that round-off in t_end cannot leave the sample due at the target
    // untaken. cycle() runs at the frequency in force; a pending drive change
    // only shortens or lengthens this chunk, the session's loop goes on.
    // A chunk also ends a hair past the end of the open energy window, so
    // that the window's sample and collision counts stop at the same moment.
    if (windows_on_) {
      max_cycles =
          std::min(max_cycles, window_end_ - c + 1e-9 * std::max(1.0, std::fabs(window_end_)));
    }
    const double to_target = target_cycle - c;
    const double dc = to_target <= max_cycles
                          ? to_target + 1e-9 * std::max(1.0, std::fabs(target_cycle))
                          : max_cycles;
    const double t_end = sim_.time() + dc / sim_.config().drive.frequency;
    const bool last_chunk = to_target <= max_cycles;
    const StopReason why = sim_.advance(t_end, budget);
    std::vector<OccupationSample> taken = sim_.take_samples();
    if (windows_on_ &&
        sim_.cycle() >= window_end_ - 1e-9 * std::max(1.0, std::fabs(window_end_))) {
      close_window();
    }
    pending_.insert(pending_.end(), std::make_move_iterator(taken.begin()),
                    std::make_move_iterator(taken.end()));
    // A last chunk that ran its full time has taken every sample up to the
    // target; a drive change within it can leave the cycle count off by more
    // than round-off, and then the loop goes on.
    const double slack = 1e-9 * std::max(1.0, std::fabs(target_cycle));
    return sim_.cycle() >= target_cycle ||
           (last_chunk && why == StopReason::kTimeReached && sim_.cycle() >= target_cycle - slack);
  }

  void take_rows(std::vector<double>& rows) override {
    const SimConfig& in_force = sim_.config();
    const int K = layout_.compartments;
    const int S = layout_.species_count();
    // The samples advance() took (for the energy windows), then any left in
    // the engine (an advance() that threw).
    std::vector<OccupationSample> samples = std::move(pending_);
    pending_.clear();
    for (OccupationSample& s : sim_.take_samples()) samples.push_back(std::move(s));
    for (const OccupationSample& s : samples) {
      rows.push_back(s.t);
      rows.push_back(s.cycle);
      rows.push_back(static_cast<double>(s.events));
      rows.push_back(in_force.drive.amplitude);
      rows.push_back(in_force.drive.frequency);
      rows.push_back(in_force.restitution.r);
      for (int a = 0; a < K; ++a) {
        for (int m = 0; m < S; ++m) {
          const bool ok = a < static_cast<int>(s.counts.size()) &&
                          m < static_cast<int>(s.counts[a].size());
          rows.push_back(ok ? s.counts[a][m] : NAN);
        }
      }
      for (int a = 0; a < K; ++a) {
        for (int m = 0; m < S; ++m) {
          const bool ok = a < static_cast<int>(s.kinetic.size()) &&
                          m < static_cast<int>(s.kinetic[a].size());
          rows.push_back(ok ? s.kinetic[a][m] : NAN);
        }
      }
      rows.push_back(s.kinetic_total);
      rows.push_back(s.potential_total);
    }
  }

  json config() const override { return to_json(requested_); }
  json derived() const override {
    return {{"R", control_parameter_R(requested_)},
            {"R_effective", json_number(effective_control_parameter_R(requested_))},
            {"period", 1.0 / requested_.drive.frequency},
            {"sigma", requested_.mean_diameter()},
            {"drive", drive_json(requested_)}};
  }
  std::vector<std::string> live_keys() const override {
    return {"drive.amplitude", "drive.frequency", "restitution.r"};
  }

  json apply_live(const json& patch) override {
    SimConfig trial = requested_;
    bool drive = false, restitution = false;
    // A JSON merge patch: null removes the key, i.e. back to its default,
    // as before the first run and in POST /api/sessions.
    const SimConfig defaults;
    auto read = [](ObjectReader& r, const char* key, double& out, double fallback) {
      if (const json* v = r.get(key); v && v->is_null()) {
        out = fallback;
      } else {
        r.number(key, out);
      }
    };
    ObjectReader in(patch, "");
    if (const json* d = in.get("drive")) {
      ObjectReader dr(*d, "drive");
      read(dr, "amplitude", trial.drive.amplitude, defaults.drive.amplitude);
      read(dr, "frequency", trial.drive.frequency, defaults.drive.frequency);
      dr.finish();
      drive = true;
    }
    if (const json* r = in.get("restitution")) {
      ObjectReader rr(*r, "restitution");
      read(rr, "r", trial.restitution.r, defaults.restitution.r);
      rr.finish();
      restitution = true;
    }
    in.finish();
    throw_if_invalid(trial);
    if (drive) sim_.set_drive(trial.drive.amplitude, trial.drive.frequency);
    if (restitution) sim_.set_restitution(trial.restitution.r);
    // dE_mn depend on r: the energy record starts again under the new value.
    if (restitution && trial.restitution.r != requested_.restitution.r) start_windows();
    requested_ = trial;
    return {{"drive", {{"amplitude", trial.drive.amplitude}, {"frequency", trial.drive.frequency}}},
            {"restitution", {{"r", trial.restitution.r}}}};
  }

  json observables() const override { return observables_json(sim_.observables(), requested_); }
  EnergyWindows energy_windows() const override {
    EnergyWindows w = record_;
    if (!windows_on_) {
      w.unavailable =
          "dK1, dK2 against N~ need two compartments and two species; this session has " +
          std::to_string(sim_.config().compartments) + " compartment(s) and " +
          std::to_string(sim_.config().species.size()) + " species";
      return w;
    }
    w.full.assign(full_windows_.begin(), full_windows_.end());
    w.window_cycles = window_cycles_;
    w.m1 = sim_.config().species[0].mass;
    w.m2 = sim_.config().species[1].mass;
    w.r = requested_.restitution.r;
    return w;
  }
  bool has_snapshot() const override { return true; }
  Snapshot snapshot() const override { return sim_.snapshot(); }

  std::string save() const override {
    std::ostringstream out;
    sim_.save(out);
    return out.str();
  }

 private:
  /// Begins the energy record at the engine's current time (see EnergyWindows).
  void start_windows() {
    const SimConfig& c = sim_.config();
    windows_on_ = c.compartments == 2 && c.species.size() == 2;
    record_ = EnergyWindows{};
    full_windows_.clear();
    if (!windows_on_) return;
    sim_.take_window();  // what the engine gathered before now is not counted
    window_cycles_ = sample_every_ * std::max(1.0, std::round(kEnergyWindowCycles / sample_every_));
    const double now = sim_.cycle();
    // Begun off a window boundary (a restore, an r change): not counted. A
    // run stops a hair (1e-9 relative, plus one event) past its target, so a
    // boundary is met within 1e-6 cycles per cycle.
    const double nearest = std::round(now / window_cycles_);
    window_counted_ = std::fabs(now - nearest * window_cycles_) <= 1e-6 * std::max(1.0, now);
    const double k = window_counted_ ? nearest : std::floor(now / window_cycles_);
    window_end_ = (k + 1.0) * window_cycles_;
    record_.since_cycle = window_counted_ ? now : std::numeric_limits<double>::quiet_NaN();
    record_.until_cycle = record_.since_cycle;
  }

  /// Ends the open energy window at the engine's current time.
  void close_window() {
    const WindowTally tally = sim_.take_window();
    if (window_counted_ && tally.looks > 0.0) {
      const WindowSplit w = split_window(tally);
      ++record_.closed;
      if (std::isnan(record_.since_cycle)) record_.since_cycle = window_end_ - window_cycles_;
      record_.until_cycle = sim_.cycle();
      const int pairs[3][2] = {{0, 0}, {0, 1}, {1, 1}};
      for (int p = 0; p < 3; ++p) {
        const auto [a, b] = pairs[p];
        for (const auto& comp : tally.collisions) {
          record_.collisions_all[p] += static_cast<double>(comp[a][b]);
        }
        if (w.full >= 0) {
          record_.collisions_full[p] += static_cast<double>(tally.collisions[w.full][a][b]);
        }
      }
      if (w.full < 0) {
        ++record_.split;
      } else {
        full_windows_.push_back(w.sample);
        if (full_windows_.size() > kMaxEnergyWindows) {
          full_windows_.pop_front();
          ++record_.dropped;
        }
      }
    }
    window_counted_ = true;
    window_end_ = (std::floor(sim_.cycle() / window_cycles_ + 1e-9) + 1.0) * window_cycles_;
  }

  SimConfig requested_;  // the config as the user set it (a drive change may be pending)
  double sample_every_;
  Simulation sim_;
  SeriesLayout layout_;
  std::vector<OccupationSample> pending_;  // taken by advance(), handed out by take_rows()
  // The energy windows (EnergyWindows): the open one, and the record.
  bool windows_on_ = false;
  double window_cycles_ = 0.0;
  double window_end_ = 0.0;  // cycle at which the open window ends
  bool window_counted_ = false;
  std::deque<FullCompartmentSample> full_windows_;
  EnergyWindows record_;
};

SimConfig edmd_config(const json& doc) {
  json copy = doc;
  copy["model"] = "edmd";
  return sim_config_from_json(copy);
}

}  // namespace

EnergyWindows SessionEngine::energy_windows() const {
  EnergyWindows w;
  w.unavailable = "the mean-field model has no collisions";
  return w;
}


std::unique_ptr<SessionEngine> make_engine(const EngineSpec& spec) {
  if (!(spec.sample_every >= kMinSampleEvery) || !(spec.sample_every <= kMaxSampleEvery)) {
    throw DomainError(ErrorKind::kBadInput, "sample_every = " + shortest(spec.sample_every) + ": allowed a number in [" +
                       shortest(kMinSampleEvery) + ", " + shortest(kMaxSampleEvery) +
                       "] (cycles, or tau_s for the mean field: at most " +
                       shortest(1.0 / kMinSampleEvery) + " samples per unit)",
                   "sample_every");
  }
  if (spec.model == SessionModel::kMeanField) return make_meanfield_engine(spec);
  SimConfig config = edmd_config(spec.config);
  Simulation sim(config, sampling_for(spec));
  return std::make_unique<EdmdEngine>(std::move(config), spec.sample_every, std::move(sim));
}

void check_config(const EngineSpec& spec) {
  if (spec.model == SessionModel::kMeanField) {
    meanfield_session_params(spec.config);
  } else {
    throw_if_invalid(edmd_config(spec.config));
  }
}

std::unique_ptr<SessionEngine> load_engine(const EngineSpec& spec, const std::string& saved) {
  if (spec.model == SessionModel::kMeanField) return load_meanfield_engine(spec, saved);
  SimConfig config = edmd_config(spec.config);
  std::istringstream in(saved);
  Simulation sim = Simulation::load(in);
  if (sim.config().total_count() != config.total_count() ||
      sim.config().compartments != config.compartments) {
    throw std::runtime_error("saved engine state does not match its config");
  }
  return std::make_unique<EdmdEngine>(std::move(config), spec.sample_every, std::move(sim));
}

}  // namespace gran
