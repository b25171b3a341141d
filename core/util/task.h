// Cancellation, a deadline and progress for a long computation on the
// calling thread, without a parameter threaded through every call: the
// caller installs a TaskControl for its thread (TaskScope), and the loops of
// the work call task_checkpoint() now and then (an analysis every segment or
// every 2^16 samples). A checkpoint records the progress and throws
// TaskStopped when the task was cancelled (granserve stopping) or is past
// its deadline. Without a TaskScope a checkpoint does nothing, so the same
// code serves gransim, the tests and the server.
#pragma once

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>

namespace gran {

struct TaskControl {
  std::atomic<bool> cancelled{false};
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
  std::atomic<double> progress{0.0};  ///< in [0, 1], of the current stage
};

class TaskStopped : public std::runtime_error {
 public:
  enum class Reason { kCancelled, kDeadline };
  TaskStopped(Reason reason, const std::string& what) : std::runtime_error(what), reason(reason) {}
  Reason reason;
};

namespace detail {
inline thread_local TaskControl* current_task = nullptr;
}  // namespace detail

/// Makes `control` this thread's task for the scope's lifetime.
class TaskScope {
 public:
  explicit TaskScope(TaskControl& control) : previous_(detail::current_task) {
    detail::current_task = &control;
  }
  ~TaskScope() { detail::current_task = previous_; }
  TaskScope(const TaskScope&) = delete;
  TaskScope& operator=(const TaskScope&) = delete;

 private:
  TaskControl* previous_;
};

/// Records `fraction` done and throws TaskStopped when this thread's task
/// was cancelled or is past its deadline. Costs a clock read: call it every
/// few milliseconds of work, not per element.
inline void task_checkpoint(double fraction) {
  TaskControl* task = detail::current_task;
  if (task == nullptr) return;
  task->progress.store(fraction, std::memory_order_relaxed);
  if (task->cancelled.load(std::memory_order_relaxed)) {
    throw TaskStopped(TaskStopped::Reason::kCancelled, "cancelled");
  }
  if (std::chrono::steady_clock::now() > task->deadline) {
    throw TaskStopped(TaskStopped::Reason::kDeadline, "past its deadline");
  }
}

}  // namespace gran
