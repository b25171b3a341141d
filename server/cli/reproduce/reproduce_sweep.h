// gransim reproduce's multi-run figures (the drive study, ed-phase1) run
// their runs as sweeps (server/cli/sweep.h): each batch of runs is a sweep
// in its own directory under the output, with a PointRunner that keeps what
// the figure needs of a run in the point's JSON file. So a killed reproduce
// loses only the runs that were running (the same command resumes), and
// `mpirun -np N gransim reproduce --figure drive-study ...` hands the runs
// out over the ranks (server/cli/sweep_mpi.h). Every rank reads the point
// files back from the shared directory and goes on with the same results;
// only rank 0 writes the figure's files.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/sweep/sweep_plan.h"

namespace gran {

/// What a batch of runs gave: per point, its file's document (null when the
/// point failed) and the failure's message.
struct SweepFiles {
  std::vector<nlohmann::json> files;
  std::vector<std::string> errors;
};

/// Runs `points` of `spec` (spec.runner set) in `dir` as gransim sweep does,
/// resuming the points already done there, on `jobs` threads or over the
/// ranks of an MPI job, then reads every point's file. Throws UsageError
/// when dir holds a different batch (the message names the directory and
/// what differs; delete it or give another --out).
SweepFiles run_reproduce_sweep(const SweepSpec& spec, const std::vector<SweepPoint>& points,
                               const std::filesystem::path& dir, int jobs, bool progress);

/// Points given one by one (not a cartesian product): point k has the
/// config docs[k], the axis "run" with the value labels[k], and its file
/// named as a sweep's. spec.axes becomes that one axis.
std::vector<SweepPoint> listed_points(SweepSpec& spec, const std::vector<nlohmann::json>& docs,
                                      const std::vector<std::string>& labels);

/// False on the ranks of an MPI job other than 0: they run points and read
/// the results, and leave the figure's files, report and plots to rank 0.
bool reproduce_writes_files();

}  // namespace gran
