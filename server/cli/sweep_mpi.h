// gransim sweep on the ranks of an MPI job (mpirun, srun): rank 0 keeps the
// book (index.json, points.csv, the progress) and hands out the points one
// at a time, to its own --jobs threads and to every other rank's threads as
// they free up; the other ranks run their points, write the point files into
// the shared DIR, and send rank 0 each point's outcome (its SweepRecord) with
// the request for the next one. Only point ids travel: every rank plans the
// same points from the same command.
//
// MPI is initialised only here, only when a launcher started the process
// (its environment: OMPI_COMM_WORLD_SIZE, PMIX_RANK, PMI_RANK or PMI_SIZE),
// so a plain `gransim` never touches MPI. Built without MPI
// (GRAN_HAVE_MPI unset) mpi_launched() is false and the sweep runs on local
// threads.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <vector>

#include "server/cli/sweep.h"

namespace gran {

/// True when this gransim links MPI and a launcher started it.
bool mpi_launched();

/// The launcher's rank of this process from its environment (0 when none).
int launcher_rank();

/// Runs the sweep over the ranks. `open_book` runs on rank 0 only (it may
/// throw UsageError: every rank then stops, rank 0 rethrows, the others
/// return 2). Returns the exit code: 1 on rank 0 when a point failed.
int run_sweep_mpi(const SweepSpec& spec, const std::vector<SweepPoint>& points,
                  const std::filesystem::path& dir, int jobs,
                  const std::function<std::unique_ptr<SweepBook>()>& open_book);

/// run_sweep_mpi when mpi_launched(), else the book on this process's
/// threads (run_sweep_local): 0 when every point is done, 1 when one failed,
/// 2 on a rank other than 0 whose rank 0 refused the DIR.
int run_sweep(const SweepSpec& spec, const std::vector<SweepPoint>& points,
              const std::filesystem::path& dir, int jobs,
              const std::function<std::unique_ptr<SweepBook>()>& open_book);

}  // namespace gran
