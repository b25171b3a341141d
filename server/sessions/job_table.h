// One table of server jobs, queued and run one at a time by a worker thread:
// the sweeps (sweep_jobs.h) and the phase diagrams (phase_jobs.h) are each a
// JobTable of their own Job type, and keep only what is theirs: how a body
// becomes a job, how a job runs, its status and the fields of its file.
//
// The table numbers the jobs (p1, p2, ... or s1, s2, ...), bounds how many
// are kept (DomainError kTooMany beyond), finds them (kNotFound), forgets them
// (cancelling the running one), restores them from the data dir and saves
// them through JobFiles (job_files.h). Everything under mutex(): a table's
// own code that touches a job's fields takes it, as the members here do.
//
// A Job derives from JobBase and has
//   void request_cancel();                             // the run stops soon
//   void save_fields(nlohmann::ordered_json& doc) const;  // its file, past the header
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <ostream>
#include <string>
#include <thread>
#include <utility>

#include <nlohmann/json.hpp>

#include "server/io/errors.h"
#include "server/sessions/job_files.h"

namespace gran {

/// How one run of a job ended (the worker sets the state from it).
struct JobOutcome {
  bool cancelled = false;
  std::string error;  ///< empty: done
};

/// The words of a table in its messages.
struct JobTableNames {
  std::string dir;     ///< DATA/<dir>: "sweeps"
  char prefix = 's';   ///< ids: s1, s2, ...
  std::string noun;    ///< "sweep"
  std::string plural;  ///< "sweeps"
  std::string path;    ///< "/api/sweeps"
  std::string limit;   ///< the name of the bound in the list answer: "max_sweeps"
  /// The prefix of ids saved by an older granserve (0: none): such files are
  /// restored under the current prefix, same number, and renamed.
  char legacy_prefix = 0;
};

template <class Job>
class JobTable {
 public:
  using Lock = std::unique_lock<std::mutex>;
  /// Runs `job`, entered and left with `lock` held (it unlocks around the
  /// work); its outcome becomes the job's state.
  using Runner = std::function<JobOutcome(Job& job, Lock& lock)>;

  /// `data_dir` empty: the jobs live in memory only. The worker starts here:
  /// declare the table after what `run` uses, so that it stops first.
  JobTable(std::string data_dir, JobTableNames names, int max_jobs, Runner run)
      : names_(std::move(names)),
        files_(std::move(data_dir), names_.dir, names_.prefix, names_.noun,
               names_.legacy_prefix),
        max_jobs_(max_jobs),
        run_(std::move(run)) {
    worker_ = std::thread([this] { worker_main(); });
  }
  /// Cancels the running job and joins the worker.
  ~JobTable() {
    {
      std::lock_guard lock(mu_);
      stopping_ = true;
      for (auto& [n, job] : jobs_) job->request_cancel();
    }
    cv_.notify_all();
    worker_.join();
  }
  JobTable(const JobTable&) = delete;
  JobTable& operator=(const JobTable&) = delete;

  /// Numbers `job`, keeps it, saves it and queues it; returns status(job),
  /// taken under the same lock (so: queued). kTooMany when max_jobs() are
  /// kept. Takes the lock: call it without.
  nlohmann::json add(std::shared_ptr<Job> job,
                     const std::function<nlohmann::json(const Job&)>& status) {
    std::lock_guard lock(mu_);
    if (static_cast<int>(jobs_.size()) >= max_jobs_) {
      throw DomainError(ErrorKind::kTooMany, "too many " + names_.plural + ": " +
                                                 std::to_string(max_jobs_) + " are kept (" +
                                                 names_.limit + "); DELETE " + names_.path +
                                                 "/{id} one that is done");
    }
    job->number = next_number_;
    job->id = files_.id_of(job->number);
    // Durable before confirmed: the counter and the job's file are on disk
    // before the 202, else nothing is kept and the answer is 503.
    if (std::string why = files_.save_next(next_number_ + 1); !why.empty()) {
      throw DomainError(ErrorKind::kUnavailable,
                        "--data-dir: " + why + "; no " + names_.noun + " was created");
    }
    ++next_number_;  // given: on disk
    if (std::string why = save_locked(*job); !why.empty()) {
      throw DomainError(ErrorKind::kUnavailable,
                        "--data-dir: " + why + "; no " + names_.noun + " was created");
    }
    jobs_[job->number] = job;
    queue_.push_back(job);
    cv_.notify_all();
    return status(*job);
  }

  /// The job `id`, under the lock; kNotFound naming the list to look in.
  std::shared_ptr<Job> find_locked(const std::string& id) const {
    if (auto it = jobs_.find(files_.number_of(id)); it != jobs_.end()) return it->second;
    throw DomainError(ErrorKind::kNotFound,
                      "no " + names_.noun + " \"" + id + "\"; GET " + names_.path + " lists them",
                      "id");
  }

  /// f(job) under the lock, for the job `id` (kNotFound).
  template <class F>
  auto with(const std::string& id, F f) const {
    std::lock_guard lock(mu_);
    return f(static_cast<const Job&>(*find_locked(id)));
  }

  /// f(job) of every job in number order, under the lock.
  nlohmann::json list(const std::function<nlohmann::json(const Job&)>& f) const {
    std::lock_guard lock(mu_);
    nlohmann::json out = nlohmann::json::array();
    for (const auto& [n, job] : jobs_) out.push_back(f(*job));
    return out;
  }

  /// Forgets the job, cancelling it if it runs, and deletes its file; kNotFound.
  void remove(const std::string& id) {
    std::lock_guard lock(mu_);
    const std::shared_ptr<Job> job = find_locked(id);
    // Its file goes first: one that cannot be removed would bring the job
    // back after a restart, so the job stays and the answer is 503.
    if (std::string why = files_.remove(job->id); !why.empty()) {
      throw DomainError(ErrorKind::kUnavailable,
                        "--data-dir: " + why + "; the " + names_.noun + " is kept");
    }
    job->request_cancel();
    jobs_.erase(job->number);
    std::erase(queue_, job);
    job->deleted = true;  // the worker saves it no more
  }

  /// Writes the job's file (nothing without a data dir, or once deleted).
  /// Under the lock.
  /// Returns "" or why the file could not be written.
  std::string save_locked(const Job& job) const {
    if (!files_.enabled() || job.deleted) return "";
    nlohmann::ordered_json doc = JobFiles::header(job);
    job.save_fields(doc);
    return files_.save(job, doc);
  }

  /// The data dir's last failed write of this table ("" when it takes them).
  std::string save_problem() const { return files_.problem(); }

  /// Loads DATA/<dir>/*.json (before any add): `make` builds a job from a
  /// document and its header (throwing on what it cannot use); a file that
  /// cannot be read is reported to `log` and renamed *.json.unreadable.
  /// Returns how many jobs came back.
  int restore_all(std::ostream& log,
                  const std::function<std::shared_ptr<Job>(const nlohmann::json& doc,
                                                           const JobBase& header)>& make) {
    std::lock_guard lock(mu_);
    const JobFiles::Restored restored =
        files_.restore_each(log, [&](const nlohmann::json& doc, const JobBase& header) {
          std::shared_ptr<Job> job = make(doc, header);
          jobs_[job->number] = job;
          if (job->state == "queued") queue_.push_back(job);
        });
    next_number_ = std::max(next_number_, restored.next);
    cv_.notify_all();
    return restored.jobs;
  }

  std::mutex& mutex() const { return mu_; }
  int max_jobs() const { return max_jobs_; }

 private:
  using Clock = std::chrono::steady_clock;

  void worker_main() {
    Lock lock(mu_);
    for (;;) {
      cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      const std::shared_ptr<Job> job = queue_.front();
      queue_.pop_front();
      job->state = "running";
      job->started = Clock::now();
      JobOutcome out;
      try {
        out = run_(*job, lock);
      } catch (const std::exception& e) {
        out.error = e.what();
      }
      if (!lock.owns_lock()) lock.lock();
      job->seconds = std::chrono::duration<double>(Clock::now() - job->started).count();
      job->state = out.cancelled ? "cancelled" : out.error.empty() ? "done" : "failed";
      job->error = out.error;
      // granserve stopping is not a cancel: the job stays queued on disk and
      // runs again after a restart.
      if (!(stopping_ && out.cancelled)) save_locked(*job);
    }
  }

  const JobTableNames names_;
  const JobFiles files_;
  const int max_jobs_;
  const Runner run_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::map<std::uint64_t, std::shared_ptr<Job>> jobs_;  // by number, the first first
  std::deque<std::shared_ptr<Job>> queue_;
  std::uint64_t next_number_ = 1;
  bool stopping_ = false;
  std::thread worker_;
};

}  // namespace gran
