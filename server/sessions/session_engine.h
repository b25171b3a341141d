// What a session drives: one model (event-driven or mean-field) behind a
// small interface, so that the session's worker thread, its time series and
// its HTTP routes do not care which. An engine is used by one thread at a
// time (the session's worker); nothing here locks.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/analysis/krouskop_talbot.h"
#include "core/edmd/snapshot.h"
#include "server/sessions/sample_series.h"

namespace gran {

/// What an engine is built from: the model, its full configuration in preset
/// keys, and the sampling interval (driving periods for edmd, tau_s for the
/// mean field).
struct EngineSpec {
  SessionModel model = SessionModel::kEdmd;
  nlohmann::json config;  ///< preset keys; absent keys take the defaults
  double sample_every = 1.0;
  /// edmd: the time averages exact along every flight, or from 16 looks per
  /// sample interval (SamplingDef::Averages).
  bool looks = false;
};

/// The allowed sampling intervals (cycles, or tau_s for the mean field): at
/// most 1000 samples per unit, so that a session cannot fill its memory in
/// seconds (sample_every = 1e-7 did), and at least one sample per 1e6.
inline constexpr double kMinSampleEvery = 1e-3;
inline constexpr double kMaxSampleEvery = 1e6;
/// At most this many samples per chunk of work of the worker, whatever the
/// engine: a chunk always ends soon, so pause, DELETE and SIGTERM take effect.
inline constexpr std::uint64_t kMaxSamplesPerChunk = 20000;

/// The energy windows of an edmd session (figdeltaE, GET
/// /api/sessions/{id}/analysis/energy). An engine with two compartments and
/// two species (species 1 light, species 2 heavy, as in the presets) cuts its
/// run into windows of `window_cycles` (kEnergyWindowCycles rounded to whole
/// sample intervals), aligned to multiples of it from t = 0; at the end of
/// each it takes the engine's window (Simulation::take_window: collisions and
/// the exact time integrals of counts and energies per compartment) and
/// splits it with split_window() (as `gransim reproduce --figure distribu`
/// does). The record begins when the engine is built or restored, or when
/// restitution.r changes (the formula depends on r); a window begun before
/// that is not counted.
struct EnergyWindows {
  std::string unavailable;  ///< why there is no record ("" when there is one)
  double window_cycles = 0.0;
  double m1 = 0.0, m2 = 0.0, r = 0.0;       ///< masses (g) and restitution in force
  std::vector<FullCompartmentSample> full;  ///< windows with a full compartment, oldest first
  std::uint64_t closed = 0;                 ///< windows counted since the record began
  std::uint64_t split = 0;                  ///< of those, with the heavy grains split evenly
  std::uint64_t dropped = 0;  ///< oldest full windows dropped beyond kMaxEnergyWindows
  double since_cycle = 0.0;   ///< start of the first counted window (NaN: none yet)
  double until_cycle = 0.0;   ///< end of the last counted window
  /// Collision counts 11, 12, 22 in the counted windows: in their full
  /// compartments (dropped windows included), and in both compartments.
  std::array<double, 3> collisions_full{}, collisions_all{};
};

/// Target length of an energy window, driving periods (the default window of
/// `gransim reproduce --figure distribu`).
inline constexpr double kEnergyWindowCycles = 20.0;
/// The record keeps at most this many full windows (the newest).
inline constexpr std::size_t kMaxEnergyWindows = 8192;

class SessionEngine {
 public:
  virtual ~SessionEngine() = default;

  virtual SessionModel model() const = 0;
  virtual const SeriesLayout& layout() const = 0;
  virtual double sample_every() const = 0;
  virtual double time() const = 0;           ///< s (edmd) or tau_s (meanfield)
  virtual double cycle() const = 0;          ///< driving periods; the mean field: t / tau_s
  virtual std::uint64_t events() const = 0;  ///< events; the mean field: solver steps

  /// Advances towards cycle() == target_cycle (may be +inf), processing at
  /// most about `budget` events (solver steps), and at most `max_cycles`
  /// cycles. Returns true when the target is reached. Throws on failure
  /// (StalledError, CVODE errors).
  virtual bool advance(double target_cycle, std::uint64_t budget, double max_cycles) = 0;
  /// Appends the rows (layout().width() numbers each) of the samples taken
  /// since the last call.
  virtual void take_rows(std::vector<double>& rows) = 0;

  /// The full configuration in preset keys, live changes included.
  virtual nlohmann::json config() const = 0;
  /// Derived quantities: {"R": ..} (edmd) or {"R_MF": .., "eta": ..}.
  virtual nlohmann::json derived() const = 0;
  /// The dotted keys that may change while the model runs.
  virtual std::vector<std::string> live_keys() const = 0;
  /// Applies a partial config holding only live keys; returns the new values
  /// of the live keys. Throws FieldError or ConfigError naming a bad value,
  /// leaving the engine unchanged.
  virtual nlohmann::json apply_live(const nlohmann::json& patch) = 0;

  virtual nlohmann::json observables() const = 0;
  /// A copy of the energy windows; the default (the mean field) has none.
  virtual EnergyWindows energy_windows() const;
  /// False for models without particles (the mean field).
  virtual bool has_snapshot() const = 0;
  virtual Snapshot snapshot() const = 0;

  /// The whole state, for load_engine().
  virtual std::string save() const = 0;
};

/// Builds an engine; throws FieldError / ConfigError naming the bad key.
std::unique_ptr<SessionEngine> make_engine(const EngineSpec& spec);
/// The checks of make_engine on the config document alone (unknown keys,
/// types, ranges), without building anything: throws the same FieldError.
void check_config(const EngineSpec& spec);
/// Rebuilds an engine from save(); `spec` is the config the session reported
/// (live values included). Throws std::runtime_error when `saved` is damaged.
std::unique_ptr<SessionEngine> load_engine(const EngineSpec& spec, const std::string& saved);

}  // namespace gran
