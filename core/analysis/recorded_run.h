// One event-driven run recorded for the paper's analyses: the occupation
// series (one sample per cycle unless told otherwise), the final observables,
// and, for two compartments of two species, the full/empty record
// (core/analysis/full_empty.h) over windows of `window_cycles`
// (Simulation::take_window), or for a run of one compartment its profiles
// window by window (ProfileRecord). Used by the drive
// study and gransim reproduce; a plain function of the config, so runs on
// different threads are independent and deterministic.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "core/edmd/config.h"
#include "core/analysis/full_empty.h"
#include "core/edmd/observables.h"
#include "core/analysis/occupation_series.h"
#include "core/edmd/snapshot.h"

namespace gran {

class Simulation;

struct RecordOptions {
  double cycles = 0.0;          ///< run length, driving periods (> 0)
  double window_cycles = 20.0;  ///< window of the full/empty split (> 0)
  bool full_empty = false;      ///< keep the full/empty record
  bool box_profiles = false;    ///< one compartment: keep its profiles window by window
  double discard_cycles = 0.0;  ///< windows starting before this are not recorded
  /// The recorded stretch is cut into this many equal time blocks for the
  /// profiles' error bars (ProfileRecord).
  int profile_blocks = 16;
  /// Event budget per cycle on average (0: none). A bed near inelastic
  /// collapse can take millions of events per cycle; the run then stops with
  /// an error instead of running for hours.
  double max_events_per_cycle = 0.0;
  /// Called after each window with the engine (e.g. to take snapshots).
  std::function<void(const Simulation&)> on_window;
};

struct RecordedRun {
  SimConfig config;
  OccupationSeries series;  ///< clock: seconds, with cycles
  Observables observables;  ///< at the end
  FullEmptyRecord full_empty;
  ProfileRecord box_profiles;  ///< options.box_profiles: the one compartment's
  Snapshot snapshot;          ///< the disks at the end
  double cycles = 0.0;        ///< reached
  std::uint64_t events = 0;
  double wall_seconds = 0.0;
  std::string error;  ///< empty when the run reached its length
};

/// Runs `config` for options.cycles. Never throws for a run that fails on the
/// way (a stall, the event budget): it returns what was recorded with `error`
/// set. Throws ConfigError for a config that cannot start and
/// std::invalid_argument for bad options.
RecordedRun record_run(const SimConfig& config, const RecordOptions& options);

}  // namespace gran
