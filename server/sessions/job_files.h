// The ids and the files of a table of server jobs: the sweeps s1, s2, ...
// (sweep_jobs.h) and the phase diagrams p1, p2, ... (phase_jobs.h).
//
// With granserve --data-dir, each job is kept in DATA/<dir>/ID.json, written
// atomically (a version-1 document the table's own code fills), and the next
// number to give in DATA/<dir>/next_id.json, so that an id is never given
// twice, not even after a restart that follows a DELETE. Without a data dir
// every call here but the id ones does nothing.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

namespace gran {

/// What every job of a table has, and its file keeps (a table's Job derives
/// from it and adds its own).
struct JobBase {
  std::uint64_t number = 0;
  std::string id, preset;
  std::string state = "queued";  ///< queued | running | done | failed | cancelled
  bool deleted = false;          ///< DELETEd: its file is gone, not to be written again
  std::string error;
  double seconds = 0.0;          ///< wall time of its run, once ended
  std::chrono::steady_clock::time_point started;  ///< when its run began

  /// Its wall time so far: running, since `started`; otherwise `seconds`.
  double elapsed() const {
    return state == "running"
               ? std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count()
               : seconds;
  }
};

class JobFiles {
 public:
  /// Jobs "<prefix><number>" kept in DATA/<dir> (`data_dir` empty: none kept);
  /// `noun` names one in messages ("sweep", "phase diagram").
  /// `legacy_prefix` (0: none): ids an older granserve gave, restored under
  /// `prefix` with the same number (restore_each() renames their files).
  JobFiles(std::string data_dir, std::string dir, char prefix, std::string noun,
           char legacy_prefix = 0);

  bool enabled() const { return !data_dir_.empty(); }
  std::string id_of(std::uint64_t number) const { return prefix_ + std::to_string(number); }
  /// The number of `id` (the prefix, then decimal digits only), or 0 if it is
  /// not an id of this table.
  std::uint64_t number_of(const std::string& id) const;

  /// Records that the numbers below `next` are given (next_id.json). Returns
  /// "" or why it could not (the caller refuses what it was asked).
  std::string save_next(std::uint64_t next) const;
  /// The start of a job's file: version, id, preset, state (a job queued or
  /// running is saved as queued: it runs again after a restart), error and
  /// seconds. The table adds its own fields.
  static nlohmann::ordered_json header(const JobBase& job);
  /// Writes `doc` as DATA/<dir>/ID.json atomically (fsync'd), unless the job
  /// was deleted. Returns "" or why not (also on stderr).
  std::string save(const JobBase& job, const nlohmann::ordered_json& doc) const;
  /// Deletes the job's file (none: nothing). Returns "" or why it is still there.
  std::string remove(const std::string& id) const;
  /// The last write that failed, while no later one has succeeded; "" when
  /// the data dir takes writes (GET /api/health says "degraded" otherwise).
  std::string problem() const;

  struct Restored {
    int jobs = 0;              ///< files restored
    std::uint64_t next = 1;    ///< the next number to give
  };
  /// Reads every DATA/<dir>/*.json but next_id.json, in name order, and
  /// hands each document to `restore` with its header read back, once its
  /// version (1), its id (its file's name, in the one spelling id_of gives,
  /// so no number comes twice) and its state are checked. A file
  /// that cannot be read, or that `restore` throws on, is reported to `log`
  /// and renamed *.json.unreadable (never deleted).
  Restored restore_each(
      std::ostream& log,
      const std::function<void(const nlohmann::json& doc, const JobBase& header)>& restore) const;

 private:
  std::filesystem::path dir() const { return std::filesystem::path(data_dir_) / dir_; }
  std::filesystem::path file_of(const std::string& id) const { return dir() / (id + ".json"); }

  std::string note(std::string problem) const;  // records and returns it

  std::string data_dir_, dir_, noun_;
  char prefix_;
  char legacy_prefix_;
  mutable std::mutex problem_mu_;
  mutable std::string problem_;
};

}  // namespace gran
