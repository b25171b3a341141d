// The analyses computing right now on HTTP threads: each has a TaskControl
// (core/util/task.h) that bounds it in time (--analysis-seconds) and lets
// granserve cancel it when it stops, and GET /api/analyses lists them with
// their progress.
#pragma once

#include <chrono>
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
  explicit AnalysisTasks(double max_seconds) : max_seconds_(max_seconds) {}

  /// One analysis on this thread, listed while the ticket lives, its
  /// control this thread's task (task_checkpoint() sees it). Throws
  /// TaskStopped when granserve is already stopping.
  class Ticket {
   public:
    Ticket(AnalysisTasks& board, std::string session, std::string analysis);
    ~Ticket();
    Ticket(const Ticket&) = delete;
    Ticket& operator=(const Ticket&) = delete;

   private:
    AnalysisTasks& board_;
    std::list<Entry>::iterator entry_;
    std::optional<TaskScope> scope_;
  };

  /// Cancels every running analysis and refuses later ones (granserve stops).
  void cancel_all();
  double max_seconds() const { return max_seconds_; }
  /// [{"session", "analysis", "seconds", "progress"}], oldest first.
  nlohmann::json list() const;

 private:
  const double max_seconds_;
  mutable std::mutex mu_;
  std::list<Entry> entries_;
  bool stopping_ = false;
};

}  // namespace gran
