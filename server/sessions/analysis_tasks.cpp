#include "server/sessions/analysis_tasks.h"

#include "server/io/errors.h"

namespace gran {

namespace {

std::string mib(std::size_t bytes) {
  return std::to_string((bytes + (1u << 20) - 1) >> 20) + " MiB";
}

}  // namespace

AnalysisTasks::Reservation::Reservation(AnalysisTasks& board, std::size_t bytes,
                                        const std::string& analysis)
    : board_(board), bytes_(bytes) {
  std::unique_lock lock(board_.mu_);
  if (bytes > board_.max_bytes_) {
    throw DomainError(ErrorKind::kUnavailable,
                      analysis + " needs about " + mib(bytes) +
                          ", more than the analyses' memory (" + mib(board_.max_bytes_) +
                          ", --analysis-mib); ask for less (fewer samples) "
                          "or start granserve with more");
  }
  const bool fits = board_.freed_.wait_for(lock, kWait, [&] {
    return board_.stopping_ || board_.used_bytes_ + bytes <= board_.max_bytes_;
  });
  if (board_.stopping_) throw TaskStopped(TaskStopped::Reason::kCancelled, "granserve is stopping");
  if (!fits) {
    throw DomainError(ErrorKind::kUnavailable,
                      analysis + " needs about " + mib(bytes) + " and the running analyses hold " +
                          mib(board_.used_bytes_) + " of " + mib(board_.max_bytes_) +
                          " (--analysis-mib); retry shortly");
  }
  board_.used_bytes_ += bytes;
}

AnalysisTasks::Reservation::~Reservation() {
  {
    std::lock_guard lock(board_.mu_);
    board_.used_bytes_ -= bytes_;
  }
  board_.freed_.notify_all();
}

std::size_t AnalysisTasks::used_bytes() const {
  std::lock_guard lock(mu_);
  return used_bytes_;
}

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
  if (board_.client_watch_) {
    TaskControl* control = &entry_->control;
    board_.client_watch_([control] { control->cancelled.store(true, std::memory_order_relaxed); });
  }
}

AnalysisTasks::Ticket::~Ticket() {
  // After this no call of the watch's function is running or to come.
  if (board_.client_watch_) board_.client_watch_({});
  scope_.reset();
  std::lock_guard lock(board_.mu_);
  board_.entries_.erase(entry_);
}

void AnalysisTasks::cancel_all() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
    for (Entry& e : entries_) e.control.cancelled.store(true, std::memory_order_relaxed);
  }
  freed_.notify_all();  // reservations waiting give up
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
