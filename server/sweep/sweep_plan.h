// A parameter sweep's pieces shared by gransim sweep (server/cli/sweep.h)
// and granserve's POST /api/sweeps (server/sessions/sweep_jobs.h): the axes,
// the plan of points (the first axis varying slowest, the seed fastest), one
// point's run (server/sweep/run_loop.h) and its record
// (core/analysis/sweep_record.h), and the point's row as JSON and CSV.
//
// A point's run is a plain function of its config and seed, so its record is
// the same bits whatever thread, rank or process ran it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/analysis/sweep_record.h"
#include "server/sweep/run_loop.h"

namespace gran {

/// The most points a gransim sweep may have (the server's bound,
/// SweepJobs' max_points, is lower).
inline constexpr std::size_t kMaxCliSweepPoints = 1000000;

/// One --axis: a dotted config key and its values, in order (the mean-field
/// phase diagram's axis is core/meanfield/phase_diagram.h's SweepAxis).
struct ParamAxis {
  std::string key;
  std::vector<nlohmann::json> values;
};

/// Parses "key=v1,v2,..." (each value as --set reads it: JSON, else a
/// string) or "key=lo:hi:n[:log]" (n >= 2 values from lo to hi, both
/// included, evenly or log spaced; integers when lo and hi are integers and
/// every value is). Throws UsageError "--axis KEY ..." naming what is wrong,
/// and before anything is allocated when the axis would hold more than
/// `max_values` values (the points a sweep may still have).
ParamAxis parse_axis(const std::string& text, std::size_t max_values = kMaxCliSweepPoints);

struct SweepPoint;
struct PointOutcome;

/// A point's run other than gransim run's (gransim reproduce's multi-run
/// figures, server/cli/reproduce): runs `point`, writes the point's file (one
/// JSON document, whatever the analysis keeps of the run) to `out`, and
/// returns the outcome with file_written set when the file is complete. A
/// plain function of the point, like run_point, so that the file is the same
/// bits on every thread and rank.
using PointRunner = std::function<PointOutcome(const SweepPoint& point, std::ostream& out)>;

struct SweepSpec {
  nlohmann::json base;  ///< the preset or config file with --set applied
  std::vector<ParamAxis> axes;
  std::vector<std::uint64_t> seeds;  ///< empty: the base document's seed
  RunLength length;
  bool summary_only = false;
  /// Set: each point runs this instead of run_point, its file is
  /// points/pNNNN.json, and `analysis` (which names the runner and its
  /// version) joins the identity, so a resumed DIR is one of the same runner.
  PointRunner runner;
  std::string analysis;
  /// What identifies the sweep in index.json (not --jobs, --quiet): a
  /// resumed command must give the same.
  nlohmann::ordered_json identity() const;
};

struct SweepPoint {
  std::size_t id = 0;
  std::vector<nlohmann::json> values;  ///< one per axis
  std::uint64_t seed = 0;
  nlohmann::json doc;  ///< base, the axis values and the seed
  std::string file;    ///< relative to DIR
};

/// DIR-relative file of point `id` of `total`: points/pNNNN.ndjson (.json
/// with summary_only or a runner), at least 4 digits.
std::string sweep_point_file(const SweepSpec& spec, std::size_t id, std::size_t total);

/// The points, the first axis varying slowest and the seed fastest. Checks
/// each axis value alone on the base, then every point's config, before any
/// run: UsageError naming the axis (and the point) of a bad value.
std::vector<SweepPoint> plan_sweep(const SweepSpec& spec);

struct PointOutcome {
  std::size_t id = 0;
  bool ok = false;
  std::string message;  ///< why it failed
  double wall_seconds = 0.0;
  bool has_record = false;
  SweepRecord record;
  bool file_written = false;  ///< the point's file is complete (kept, renamed from .part)
};

/// Runs `point`, writing its samples and summary line to `ndjson` (none when
/// null or spec.summary_only). A failure is an outcome with its message;
/// only TaskStopped (this thread's TaskControl cancelled) is thrown.
PointOutcome run_point(const SweepSpec& spec, const SweepPoint& point, std::ostream* ndjson);

/// "key=v, ..., seed S": a point as the messages name it.
std::string point_label(const SweepSpec& spec, const SweepPoint& point);

/// An outcome as index.json and the MPI hand-out carry it (doubles exact).
nlohmann::ordered_json outcome_json(const PointOutcome& outcome);
PointOutcome outcome_from_json(const nlohmann::json& j);

/// A point's state in a sweep's table.
struct SweepEntry {
  std::string status = "pending";  ///< pending, running, done, failed
  std::string message;
  double wall_seconds = 0.0;
  bool has_record = false;
  SweepRecord record;
};

/// One row of index.json's "points" (and of GET /api/sweeps/{id}): id, file,
/// values by axis key, seed, status, message, wall_seconds, record.
nlohmann::ordered_json sweep_point_json(const SweepSpec& spec, const SweepPoint& point,
                                        const SweepEntry& entry);
/// points.csv: a header, then one row per point.
std::string sweep_points_csv(const SweepSpec& spec, const std::vector<SweepPoint>& points,
                             const std::vector<SweepEntry>& entries);

}  // namespace gran
