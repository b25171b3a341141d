// The run loop of gransim run, shared with gransim sweep and the server's
// sweeps (server/sessions/sweep_jobs.h): a Simulation
// advanced to its stop (--cycles, --time or --events) in chunks of events,
// each sample written as one NDJSON line and handed to the caller, then the
// summary line's document.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/edmd/sample.h"
#include "server/io/usage_error.h"

namespace gran {

class Simulation;

/// How long a run goes: exactly one of the three.
struct RunLength {
  std::optional<double> cycles, seconds;
  std::optional<std::uint64_t> events;
  /// UsageError "give exactly one of --cycles, --time, --events" plus `usage`
  /// unless exactly one is set.
  void require_one(const std::string& usage) const;
  /// UsageError when --cycles is asked of a config without a drive frequency.
  void check_drive(double frequency) const;
};

struct RunOutput {
  std::ostream* ndjson = nullptr;  ///< one line per sample; null writes none
  /// Every sample, in order, after its line is written.
  std::function<void(const OccupationSample&)> on_sample;
  /// A progress line on stderr every 2 s of wall time ("PREFIX: t = ...");
  /// empty: none.
  std::string progress_prefix;
  /// The summary carries wall_seconds and events_per_second (gransim sweep's
  /// point files leave them out so that they are the same bits on every run).
  bool wall_in_summary = true;
  /// Frames in extended XYZ (server/io/extxyz.h) every `trajectory_every`
  /// cycles from the start, the first at it; null writes none.
  std::ostream* trajectory = nullptr;
  double trajectory_every = 0.0;
};

struct RunEnd {
  std::string error;  ///< empty when the run reached its stop (else a stall)
  /// {"summary": {...}} when the run reached its stop: the session API's
  /// observables, the drive, events and cycles done.
  nlohmann::ordered_json summary;
  double wall_seconds = 0.0;
};

/// Runs `sim` for `length` from where it is. A stall ends the run with
/// `error` set (the samples before it written); bad lengths throw UsageError.
RunEnd run_simulation(Simulation& sim, const RunLength& length, const RunOutput& output);

/// One sample as gransim run writes it: flat, in the one column schema
/// (server/io/columns.h), {"t", "cycle", "events", "left_light", ..,
/// "left_light_kinetic", .., "kinetic_total", "potential_total"}.
nlohmann::ordered_json sample_json(const OccupationSample& sample,
                                   const std::vector<std::string>& species);

}  // namespace gran
