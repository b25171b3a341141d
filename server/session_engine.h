// What a session drives: one model (event-driven or mean-field) behind a
// small interface, so that the session's worker thread, its time series and
// its HTTP routes do not care which. An engine is used by one thread at a
// time (the session's worker); nothing here locks.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/snapshot.h"
#include "server/sample_series.h"

namespace gran {

/// What an engine is built from: the model, its full configuration in preset
/// keys, and the sampling interval (driving periods for edmd, tau_s for the
/// mean field).
struct EngineSpec {
  SessionModel model = SessionModel::kEdmd;
  nlohmann::json config;  ///< preset keys; absent keys take the defaults
  double sample_every = 1.0;
};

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
  /// False for models without particles (the mean field).
  virtual bool has_snapshot() const = 0;
  virtual Snapshot snapshot() const = 0;

  /// The whole state, for load_engine().
  virtual std::string save() const = 0;
};

/// Builds an engine; throws FieldError / ConfigError naming the bad key.
std::unique_ptr<SessionEngine> make_engine(const EngineSpec& spec);
/// Rebuilds an engine from save(); `spec` is the config the session reported
/// (live values included). Throws std::runtime_error when `saved` is damaged.
std::unique_ptr<SessionEngine> load_engine(const EngineSpec& spec, const std::string& saved);

/// Whether the mean-field model can be used by sessions in this build.
bool meanfield_sessions_available();

}  // namespace gran
