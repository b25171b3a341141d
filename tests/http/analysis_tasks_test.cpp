// The bounds of an analysis on an HTTP thread: a ticket lists it with its
// progress, cancel_all() (granserve stopping) makes its next checkpoint
// throw and refuses new ones, and a deadline stops it. The analyses of
// core/analysis reach their checkpoints: a spectrum of a cancelled task
// stops instead of computing.
#include "server/sessions/analysis_tasks.h"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "core/analysis/spectrum.h"

namespace gran {
namespace {

TEST(TaskCheckpoint, DoesNothingWithoutATask) {
  EXPECT_NO_THROW(task_checkpoint(0.5));
  // A spectrum computed outside any task runs to the end.
  std::vector<double> x(4096);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = static_cast<double>(i % 7);
  EXPECT_GT(welch_psd(x, 1.0, {}).segments, 0u);
}

TEST(TaskCheckpoint, StopsOnCancellationOrDeadlineAndRecordsProgress) {
  TaskControl c;
  TaskScope scope(c);
  task_checkpoint(0.25);
  EXPECT_EQ(c.progress.load(), 0.25);
  c.deadline = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  try {
    task_checkpoint(0.5);
    ADD_FAILURE() << "past the deadline, a checkpoint must throw";
  } catch (const TaskStopped& e) {
    EXPECT_EQ(e.reason, TaskStopped::Reason::kDeadline);
  }
  c.deadline = std::chrono::steady_clock::time_point::max();
  c.cancelled = true;
  try {
    task_checkpoint(0.75);
    ADD_FAILURE() << "a cancelled task's checkpoint must throw";
  } catch (const TaskStopped& e) {
    EXPECT_EQ(e.reason, TaskStopped::Reason::kCancelled);
  }
}

TEST(AnalysisTasks, ListsRunningAnalysesAndCancelsThemAtShutdown) {
  AnalysisTasks board(120.0);
  EXPECT_TRUE(board.list().empty());
  std::vector<double> x(1 << 16, 1.0);
  for (std::size_t i = 0; i < x.size(); i += 3) x[i] = 0.0;
  {
    AnalysisTasks::Ticket ticket(board, "s1", "spectrum");
    const auto running = board.list();
    ASSERT_EQ(running.size(), 1u);
    EXPECT_EQ(running[0]["session"], "s1");
    EXPECT_EQ(running[0]["analysis"], "spectrum");
    EXPECT_GE(running[0]["seconds"].get<double>(), 0.0);
    // Work under the ticket reports its progress: 64-sample segments, half
    // overlapping, poll at every 64th, the last poll past 95 % of the series.
    WelchOptions small;
    small.segment = 64;
    welch_psd(x, 1.0, small);
    EXPECT_GT(board.list()[0]["progress"].get<double>(), 0.5);
    board.cancel_all();
    // The spectrum polls its task once per 64 segments: it stops at once.
    EXPECT_THROW(welch_psd(x, 1.0, small), TaskStopped);
  }
  EXPECT_TRUE(board.list().empty());  // the ticket took itself off
  // After the stop no analysis starts.
  EXPECT_THROW(AnalysisTasks::Ticket(board, "s1", "regime"), TaskStopped);
}

TEST(AnalysisTasks, TicketsOnOtherThreadsAreTheirOwn) {
  AnalysisTasks board(120.0);
  AnalysisTasks::Ticket mine(board, "s1", "residence");
  std::thread other([&] {
    // No ticket on this thread: its checkpoints see no task.
    EXPECT_NO_THROW(task_checkpoint(0.1));
    AnalysisTasks::Ticket theirs(board, "s2", "regime");
    EXPECT_EQ(board.list().size(), 2u);
  });
  other.join();
  EXPECT_EQ(board.list().size(), 1u);
}

}  // namespace
}  // namespace gran
