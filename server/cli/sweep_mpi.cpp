// gransim sweep over MPI: see server/cli/sweep_mpi.h.
#include "server/cli/sweep_mpi.h"

#include <cstdlib>
#include <stdexcept>
#include <string>

#if GRAN_HAVE_MPI
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <optional>
#include <thread>

#include <mpi.h>

#include "core/util/parallel.h"
#endif

namespace gran {

namespace {

const char* launcher_variable(const char* const* names) {
  for (const char* const* n = names; *n; ++n)
    if (const char* v = std::getenv(*n)) return v;
  return nullptr;
}

}  // namespace

int launcher_rank() {
  static const char* const kRanks[] = {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK",
                                       "SLURM_PROCID", nullptr};
  const char* v = launcher_variable(kRanks);
  return v ? std::atoi(v) : 0;
}

#if !GRAN_HAVE_MPI

bool mpi_launched() { return false; }

int run_sweep_mpi(const SweepSpec&, const std::vector<SweepPoint>&, const std::filesystem::path&,
                  int, const std::function<std::unique_ptr<SweepBook>()>&) {
  throw std::logic_error("run_sweep_mpi: gransim was built without MPI");
}

#else

bool mpi_launched() {
  static const char* const kSizes[] = {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK",
                                       "PMI_SIZE", nullptr};
  return launcher_variable(kSizes) != nullptr;
}

namespace {

constexpr int kTagRequest = 1;  // worker -> 0: the last outcome ("" first), wants a point
constexpr int kTagReply = 2;    // 0 -> worker: a point id, -1 when none is left

// MPI_Init_thread once per process, at the first sweep over the ranks;
// MPI_Finalize at exit (MPI cannot be initialised twice, and gransim
// reproduce runs several sweeps in one process).
class MpiScope {
 public:
  MpiScope() {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided);
    if (provided < MPI_THREAD_SERIALIZED) {
      MPI_Finalize();
      throw std::runtime_error("the MPI library gives thread level " + std::to_string(provided) +
                               "; gransim sweep needs MPI_THREAD_SERIALIZED (" +
                               std::to_string(MPI_THREAD_SERIALIZED) + ")");
    }
  }
  ~MpiScope() { MPI_Finalize(); }
  MpiScope(const MpiScope&) = delete;
  MpiScope& operator=(const MpiScope&) = delete;
};

// Rank 0's loop: answers each request with the next point until every other
// rank's threads were told to stop. The reply goes out first, the book
// (index.json, written to disk) is kept after it, so that a rank never waits
// for a file write. It polls (MPI_Iprobe, then a sleep that doubles from
// 50 us to 2 ms while nothing comes) rather than blocking in MPI_Recv, which
// spins a core in OpenMPI and would take it from the local workers.
void dispatch(SweepBook& book, const std::function<std::optional<std::size_t>()>& claim,
              int remote_threads) {
  auto idle = std::chrono::microseconds(50);
  while (remote_threads > 0) {
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(MPI_ANY_SOURCE, kTagRequest, MPI_COMM_WORLD, &flag, &st);
    if (!flag) {
      std::this_thread::sleep_for(idle);
      idle = std::min(2 * idle, std::chrono::microseconds(2000));
      continue;
    }
    idle = std::chrono::microseconds(50);
    int len = 0;
    MPI_Get_count(&st, MPI_CHAR, &len);
    std::string msg(static_cast<std::size_t>(len), '\0');
    MPI_Recv(msg.data(), len, MPI_CHAR, st.MPI_SOURCE, kTagRequest, MPI_COMM_WORLD,
             MPI_STATUS_IGNORE);
    const std::optional<std::size_t> k = claim();
    const long long id = k ? static_cast<long long>(*k) : -1;
    MPI_Send(&id, 1, MPI_LONG_LONG, st.MPI_SOURCE, kTagReply, MPI_COMM_WORLD);
    if (k) {
      book.started(*k);
    } else {
      --remote_threads;
    }
    if (!msg.empty()) book.finished(outcome_from_json(nlohmann::json::parse(msg)));
  }
}

}  // namespace

int run_sweep_mpi(const SweepSpec& spec, const std::vector<SweepPoint>& points,
                  const std::filesystem::path& dir, int jobs,
                  const std::function<std::unique_ptr<SweepBook>()>& open_book) {
  static MpiScope mpi;
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  jobs = thread_count(jobs);

  // Rank 0 opens the book (a refused DIR stops every rank).
  std::unique_ptr<SweepBook> book;
  int opened = 1;
  std::string why;
  if (rank == 0) {
    try {
      book = open_book();
    } catch (const UsageError& e) {
      opened = 0;
      why = e.message;
    }
  }
  MPI_Bcast(&opened, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (!opened) {
    if (rank == 0) throw UsageError{why};
    return 2;
  }
  std::vector<int> threads(static_cast<std::size_t>(size), 0);
  MPI_Gather(&jobs, 1, MPI_INT, threads.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);

  if (rank == 0) {
    int remote = 0;
    for (int r = 1; r < size; ++r) remote += threads[static_cast<std::size_t>(r)];
    const std::vector<std::size_t>& todo = book->todo();
    std::atomic<std::size_t> next{0};
    const std::function<std::optional<std::size_t>()> claim = [&]() -> std::optional<std::size_t> {
      const std::size_t k = next++;
      if (k >= todo.size()) return std::nullopt;
      return todo[k];
    };
    // One task is the dispatcher, the others are this rank's workers.
    parallel_for(static_cast<std::size_t>(jobs) + 1, jobs + 1, [&](std::size_t t) {
      if (t == 0) {
        try {
          dispatch(*book, claim, remote);
        } catch (const std::exception& e) {
          // The other ranks wait for replies that would never come.
          std::fprintf(stderr, "gransim sweep: error: %s\n", e.what());
          MPI_Abort(MPI_COMM_WORLD, 1);
        }
        return;
      }
      while (const std::optional<std::size_t> id = claim()) {
        book->started(*id);
        book->finished(run_sweep_point(spec, points[*id], dir));
      }
    });
    const int failed = book->close();
    // Every rank leaves together, index.json written, so that what follows
    // (gransim reproduce reading the point files) sees the whole sweep.
    MPI_Barrier(MPI_COMM_WORLD);
    return failed ? 1 : 0;
  }

  // Another rank: each thread asks for a point, runs it, reports it with
  // its next request. One request at a time per rank (MPI_THREAD_SERIALIZED).
  std::mutex mpi_mutex;
  parallel_for(static_cast<std::size_t>(jobs), jobs, [&](std::size_t) {
    std::string report;
    for (;;) {
      long long id = -1;
      {
        std::lock_guard<std::mutex> lock(mpi_mutex);
        MPI_Send(report.data(), static_cast<int>(report.size()), MPI_CHAR, 0, kTagRequest,
                 MPI_COMM_WORLD);
        MPI_Recv(&id, 1, MPI_LONG_LONG, 0, kTagReply, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      }
      if (id < 0 || static_cast<std::size_t>(id) >= points.size()) return;
      report = outcome_json(run_sweep_point(spec, points[static_cast<std::size_t>(id)], dir)).dump();
    }
  });
  MPI_Barrier(MPI_COMM_WORLD);
  return 0;
}

#endif

int run_sweep(const SweepSpec& spec, const std::vector<SweepPoint>& points,
              const std::filesystem::path& dir, int jobs,
              const std::function<std::unique_ptr<SweepBook>()>& open_book) {
  if (mpi_launched()) return run_sweep_mpi(spec, points, dir, jobs, open_book);
  const std::unique_ptr<SweepBook> book = open_book();
  return run_sweep_local(spec, points, dir, *book, jobs) ? 1 : 0;
}

}  // namespace gran
