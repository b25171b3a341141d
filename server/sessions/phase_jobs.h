// Mean-field phase diagrams over REST (docs/api.md, "Phase diagrams"):
// POST /api/phase-diagrams queues a job (the body like POST /api/sessions:
// "preset" and a "config" merge patch, the document needing a "sweep"); one
// worker thread runs the jobs in the order they came, each with
// compute_phase_diagram() (core/meanfield/phase_diagram.h); GET
// /api/phase-diagrams/{id} gives the state, the progress and, once done, the
// document `gransim phase` writes. The grid is bounded (kMaxPhaseGrid a side)
// and so is the number of jobs kept (429 beyond; DELETE frees one, cancelling
// it if it runs).
//
// With a data dir (granserve --data-dir) each job is kept in
// DATA/phase-diagrams/ID.json, written atomically when it is queued and when
// it ends: its document, its state and, once done, its result. A granserve
// started on the same data dir lists the jobs again with their results; one
// that was queued or running is queued again and runs from the start (a
// phase diagram is one computation, not points that could resume).
#pragma once

#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "server/io/presets.h"
#include "server/sessions/job_table.h"

namespace gran {

/// Grid points a side of a server-run phase diagram (gransim phase: 1024).
inline constexpr int kMaxPhaseGrid = 64;
/// Jobs kept at once (queued, running or finished).
inline constexpr int kMaxPhaseJobs = 8;

class PhaseJobs {
 public:
  /// `data_dir` empty: the jobs live in memory only.
  explicit PhaseJobs(const PresetStore& presets, std::string data_dir = "",
                     int max_jobs = kMaxPhaseJobs);
  /// Cancels the running job and joins the worker.
  ~PhaseJobs();
  PhaseJobs(const PhaseJobs&) = delete;
  PhaseJobs& operator=(const PhaseJobs&) = delete;

  /// Validates `body` and queues the job; returns its status. DomainError 400
  /// naming the field, 429 when max_jobs jobs are kept.
  nlohmann::json create(const nlohmann::json& body);
  /// The job's status (with "result" once done); DomainError 404.
  nlohmann::json get(const std::string& id) const;
  /// Every job's status, without results.
  nlohmann::json list() const;
  /// Forgets the job, cancelling it if it runs; DomainError 404.
  void remove(const std::string& id);

  /// Loads DATA/phase-diagrams/*.json (before any create); a file that
  /// cannot be read is reported to `log` and renamed *.json.unreadable.
  /// Returns how many jobs came back.
  int restore_all(std::ostream& log);

  int max_jobs() const { return table_.max_jobs(); }
  /// The data dir's last failed write of a job ("" when it takes them).
  std::string save_problem() const { return table_.save_problem(); }

  struct Job;  ///< a JobTable job (phase_jobs.cpp)

 private:
  JobOutcome run(Job& job, JobTable<Job>::Lock& lock);

  const PresetStore& presets_;
  JobTable<Job> table_;  // last: its worker stops first
};

}  // namespace gran
