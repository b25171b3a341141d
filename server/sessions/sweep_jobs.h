// Parameter sweeps over REST (docs/api.md, "Sweeps"): POST /api/sweeps
// queues a sweep with the keys of `gransim sweep` ("preset" or "config",
// "set", "axes", "seeds", one of "cycles"/"time"/"events", "jobs"); one
// worker thread takes the sweeps in the order they came, and runs each one's
// points on its "jobs" threads (default 1), each point with
// run_point() (server/sweep/sweep_plan.h), the function gransim sweep runs,
// so a point's record is the CLI's. GET /api/sweeps/{id} gives the state, the
// progress and the points table (sweep_point_json / sweep_points_csv). The
// points of a sweep are bounded (kMaxSweepPoints) and so is the number of
// sweeps kept (429 beyond; DELETE frees one, cancelling it if it runs: the
// running point stops at its next chunk of events, through its TaskControl).
//
// With a data dir (granserve --data-dir) each sweep is kept in
// DATA/sweeps/ID.json, written atomically when it is created, when a point
// finishes and when it ends: what identifies it (the base config, the axes,
// the seeds, the length), its jobs, its state and every point's status and
// record. A granserve started on the same data dir lists the sweeps again;
// one that was queued or running is queued again and runs only the points
// that were not done, so that a restart loses at most the points running.
#pragma once

#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "server/io/presets.h"
#include "server/sessions/job_table.h"

namespace gran {

/// Points of a server-run sweep (gransim sweep: 1000000).
inline constexpr int kMaxSweepPoints = 256;
/// Sweeps kept at once (queued, running or finished).
inline constexpr int kMaxSweeps = 8;

class SweepJobs {
 public:
  /// `data_dir` empty: the sweeps live in memory only.
  explicit SweepJobs(const PresetStore& presets, std::string data_dir = "",
                     int max_sweeps = kMaxSweeps, int max_points = kMaxSweepPoints);
  /// Cancels the running sweep and joins the worker.
  ~SweepJobs();
  SweepJobs(const SweepJobs&) = delete;
  SweepJobs& operator=(const SweepJobs&) = delete;

  /// Validates `body` and queues the sweep; returns its status. DomainError
  /// 400 naming the field, 429 when max_sweeps sweeps are kept.
  nlohmann::json create(const nlohmann::json& body);
  /// The sweep's status with its "points" table; DomainError 404.
  nlohmann::json get(const std::string& id) const;
  /// The sweep's points table as gransim sweep's points.csv; DomainError 404.
  std::string csv(const std::string& id) const;
  /// Every sweep's status, without the tables.
  nlohmann::json list() const;
  /// Forgets the sweep, cancelling it if it runs; DomainError 404.
  void remove(const std::string& id);

  /// Loads DATA/sweeps/*.json (before any create); a file that cannot be
  /// read is reported to `log` and renamed *.json.unreadable (never deleted).
  /// Returns how many sweeps came back.
  int restore_all(std::ostream& log);

  int max_sweeps() const { return table_.max_jobs(); }
  int max_points() const { return max_points_; }
  /// The data dir's last failed write of a sweep ("" when it takes them).
  std::string save_problem() const { return table_.save_problem(); }
  /// The most disks a point may ask for (--max-disks; before any create).
  void set_disk_limit(long long max_disks) { max_disks_ = max_disks; }

  struct Job;  ///< a JobTable job (sweep_jobs.cpp)

 private:
  JobOutcome run(Job& job, JobTable<Job>::Lock& lock);

  const PresetStore& presets_;
  const int max_points_;
  long long max_disks_ = INT64_MAX;
  JobTable<Job> table_;  // last: its worker stops first
};

}  // namespace gran
