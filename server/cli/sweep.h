// gransim sweep: the cartesian product of parameter axes and seeds, one
// `gransim run` per point (server/cli/run_loop.h), on the threads of this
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

#include "core/analysis/sweep_record.h"
#include "server/cli/run_loop.h"

namespace gran {

/// One --axis: a dotted config key and its values, in order.
struct SweepAxis {
  std::string key;
  std::vector<nlohmann::json> values;
};

/// Parses "key=v1,v2,..." (each value as --set reads it: JSON, else a
/// string) or "key=lo:hi:n[:log]" (n >= 2 values from lo to hi, both
/// included, evenly or log spaced; integers when lo and hi are integers and
/// every value is). Throws UsageError "--axis KEY ..." naming what is wrong.
SweepAxis parse_axis(const std::string& text);

struct SweepSpec {
  nlohmann::json base;  ///< the preset or config file with --set applied
  std::vector<SweepAxis> axes;
  std::vector<std::uint64_t> seeds;  ///< empty: the base document's seed
  RunLength length;
  bool summary_only = false;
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
};

/// Runs `point` and writes its file into dir (through FILE.part, renamed
/// when written). Never throws: a failure is an outcome with its message.
PointOutcome run_sweep_point(const SweepSpec& spec, const SweepPoint& point,
                             const std::filesystem::path& dir);

/// An outcome as index.json and the MPI hand-out carry it (doubles exact).
nlohmann::ordered_json outcome_json(const PointOutcome& outcome);
PointOutcome outcome_from_json(const nlohmann::json& j);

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
  struct Entry {
    std::string status = "pending";  ///< pending, running, done, failed
    std::string message;
    double wall_seconds = 0.0;
    bool has_record = false;
    SweepRecord record;
  };
  void write_index_locked(bool now, bool start);
  std::string points_csv() const;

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
