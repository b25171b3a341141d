// gransim sweep: the cartesian product of parameter axes and seeds, one
// `gransim run` per point (server/sweep/sweep_plan.h, shared with
// granserve's /api/sweeps), on the threads of this
// process (parallel_for) or on the ranks of an MPI job
// (server/cli/sweep_mpi.h). The pieces here are the same for both:
//
//   SweepSpec   what the command asked: the base document, the axes, the
//               seeds, the run length, the output kind;
//   plan_sweep  the points, every one's config checked before any run;
//   run_sweep_point  one point: its result file DIR/points/pNNNN.ndjson and
//               its SweepRecord (core/analysis/sweep_record.h);
//   SweepBook   DIR/index.json and DIR/points.csv, on the one process that
//               keeps them (rank 0): which points are done, resuming, the
//               refusal of a different sweep, the progress lines.
//
// A point's run is a plain function of its config and seed, so its file and
// its record are the same bits whatever thread or rank ran it. The point
// files leave out the summary's wall time (index.json has it).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/sweep/sweep_plan.h"

namespace gran {

/// Runs `point` and writes its file into dir (through FILE.part, renamed
/// when written). Never throws: a failure is an outcome with its message.
PointOutcome run_sweep_point(const SweepSpec& spec, const SweepPoint& point,
                             const std::filesystem::path& dir);

/// DIR/index.json and DIR/points.csv of one sweep. Thread-safe.
class SweepBook {
 public:
  /// Opens dir for the sweep: a new one (dir created), the same one resumed
  /// (points done whose files exist are kept), or, with `force`, a different
  /// one replaced. Throws UsageError when dir holds a different sweep and
  /// not `force`, or an index that cannot be read.
  SweepBook(const SweepSpec& spec, const std::vector<SweepPoint>& points,
            std::filesystem::path dir, bool force, bool progress);

  /// The ids still to run, in order.
  const std::vector<std::size_t>& todo() const { return todo_; }
  /// Marks a point running (index.json says so within 0.25 s, or with the
  /// next point finished).
  void started(std::size_t id);
  /// Records a finished point and prints the progress line.
  void finished(const PointOutcome& outcome);
  /// Writes index.json and points.csv; returns the number of failed points.
  int close();

 private:
  using Entry = SweepEntry;
  void write_index_locked(bool now, bool start);

  const SweepSpec& spec_;
  const std::vector<SweepPoint>& points_;
  std::filesystem::path dir_;
  bool progress_;
  std::vector<Entry> entries_;
  std::vector<std::size_t> todo_;
  std::size_t finished_now_ = 0;  ///< points finished in this run
  std::size_t done_ = 0, failed_ = 0;
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_, last_write_;
  bool dirty_ = false;
};

/// Runs book.todo() on `jobs` threads of this process; returns close().
int run_sweep_local(const SweepSpec& spec, const std::vector<SweepPoint>& points,
                    const std::filesystem::path& dir, SweepBook& book, int jobs);

}  // namespace gran
