#include "server/sessions/analysis_tasks.h"

namespace gran {

AnalysisTasks::Ticket::Ticket(AnalysisTasks& board, std::string session, std::string analysis)
    : board_(board) {
  std::lock_guard lock(board_.mu_);
  if (board_.stopping_) {
    throw TaskStopped(TaskStopped::Reason::kCancelled, "granserve is stopping");
  }
  board_.entries_.emplace_back();
  entry_ = std::prev(board_.entries_.end());
  entry_->session = std::move(session);
  entry_->analysis = std::move(analysis);
  entry_->started = std::chrono::steady_clock::now();
  entry_->control.deadline =
      entry_->started + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(board_.max_seconds_));
  scope_.emplace(entry_->control);
}

AnalysisTasks::Ticket::~Ticket() {
  scope_.reset();
  std::lock_guard lock(board_.mu_);
  board_.entries_.erase(entry_);
}

void AnalysisTasks::cancel_all() {
  std::lock_guard lock(mu_);
  stopping_ = true;
  for (Entry& e : entries_) e.control.cancelled.store(true, std::memory_order_relaxed);
}

nlohmann::json AnalysisTasks::list() const {
  const auto now = std::chrono::steady_clock::now();
  nlohmann::json out = nlohmann::json::array();
  std::lock_guard lock(mu_);
  for (const Entry& e : entries_) {
    out.push_back({{"session", e.session},
                   {"analysis", e.analysis},
                   {"seconds", std::chrono::duration<double>(now - e.started).count()},
                   {"progress", e.control.progress.load(std::memory_order_relaxed)}});
  }
  return out;
}

}  // namespace gran
