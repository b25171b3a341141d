// The analyses computing right now on HTTP threads: each has a TaskControl
// (core/util/task.h) that bounds it in time (--analysis-seconds) and lets
// granserve cancel it when it stops, and GET /api/analyses lists them with
// their progress. Memory is bounded the same way (PostgreSQL's work_mem):
// an analysis reserves its estimated peak before it copies anything, from
// one budget for all (--analysis-mib); when the budget is taken it waits a
// little, then answers 503 (20-30 concurrent spectra of a 2e6-sample
// session took ~350 MB each, until bad_alloc or FFTW's assert killed the
// process).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <list>
#include <mutex>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "core/util/task.h"

namespace gran {

class AnalysisTasks {
  struct Entry {
    std::string session;
    std::string analysis;
    std::chrono::steady_clock::time_point started;
    TaskControl control;
  };

 public:
  explicit AnalysisTasks(double max_seconds, std::size_t max_bytes = std::size_t(2048) << 20)
      : max_seconds_(max_seconds), max_bytes_(max_bytes) {}

  /// `bytes` of the memory budget, held while it lives. Throws DomainError
  /// (unavailable) naming the need and the budget when it cannot be had
  /// within kWait (or never: more than the whole budget).
  class Reservation {
   public:
    Reservation(AnalysisTasks& board, std::size_t bytes, const std::string& analysis);
    ~Reservation();
    Reservation(const Reservation&) = delete;
    Reservation& operator=(const Reservation&) = delete;

   private:
    AnalysisTasks& board_;
    std::size_t bytes_;
  };
  static constexpr std::chrono::seconds kWait{5};
  std::size_t max_bytes() const { return max_bytes_; }
  std::size_t used_bytes() const;

  /// One analysis on this thread, listed while the ticket lives, its
  /// control this thread's task (task_checkpoint() sees it). Throws
  /// TaskStopped when granserve is already stopping.
  class Ticket {
   public:
    Ticket(AnalysisTasks& board, std::string session, std::string analysis);
    ~Ticket();
    Ticket(const Ticket&) = delete;
    Ticket& operator=(const Ticket&) = delete;

    /// Its control: a task on another thread (a movie's) checks and
    /// reports through it.
    TaskControl& control() { return entry_->control; }

   private:
    AnalysisTasks& board_;
    std::list<Entry>::iterator entry_;
    std::optional<TaskScope> scope_;
  };

  /// How a ticket learns that its client hung up: called on the ticket's
  /// thread with a function to call then, and with an empty one when the
  /// ticket ends (granserve's connection guard; none in gransim and tests).
  using ClientWatch = std::function<void(std::function<void()>)>;
  void set_client_watch(ClientWatch watch) { client_watch_ = std::move(watch); }

  /// Cancels every running analysis and refuses later ones (granserve stops).
  void cancel_all();
  double max_seconds() const { return max_seconds_; }
  /// [{"session", "analysis", "seconds", "progress"}], oldest first.
  nlohmann::json list() const;

 private:
  const double max_seconds_;
  const std::size_t max_bytes_;
  std::size_t used_bytes_ = 0;
  std::condition_variable freed_;
  mutable std::mutex mu_;
  std::list<Entry> entries_;
  bool stopping_ = false;
  ClientWatch client_watch_;  // set before the first ticket
};

}  // namespace gran
