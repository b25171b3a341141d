// The checkpoint store's bounds (server/sessions/checkpoints.h): thinning
// keeps the earliest and the newest, covers the run ever more coarsely at
// its start, and a state larger than the whole budget is not kept. (The
// checkpoints a session takes, and replays from them, are tested through
// the HTTP API: tests/http/movie_api_test.cpp.)
#include "server/sessions/checkpoints.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

namespace gran {
namespace {

std::shared_ptr<const Checkpoint> at_cycle(double cycle, std::size_t payload = 100) {
  auto c = std::make_shared<Checkpoint>();
  c->cycle = cycle;
  c->saved = std::string(payload, 'x');
  return c;
}

std::vector<double> cycles(const std::vector<std::shared_ptr<const Checkpoint>>& list) {
  std::vector<double> out;
  for (const auto& c : list) out.push_back(c->cycle);
  return out;
}

TEST(CheckpointStore, ThinsTheOldestHalfBeyondItsCount) {
  CheckpointStore store(1 << 30, 8);
  for (int k = 0; k <= 8; ++k) store.add(at_cycle(k));
  // Nine are one too many: of the oldest five (0..4), 1 and 3 go.
  EXPECT_EQ(cycles(store.list()), (std::vector<double>{0, 2, 4, 5, 6, 7, 8}));
  for (int k = 9; k <= 100; ++k) store.add(at_cycle(k));
  EXPECT_LE(store.list().size(), 8u);
  EXPECT_EQ(store.list().front()->cycle, 0.0);   // the start stays covered
  EXPECT_EQ(store.list().back()->cycle, 100.0);  // and the newest state is there
  // Coarser towards the start: no gap is wider than an older one.
  const std::vector<double> c = cycles(store.list());
  for (std::size_t i = 2; i < c.size(); ++i) EXPECT_LE(c[i] - c[i - 1], c[i - 1] - c[i - 2]) << i;
}

TEST(CheckpointStore, KeepsItsBytesWithinTheBudget) {
  const std::size_t one = at_cycle(0, 1000)->bytes();
  CheckpointStore store(10 * one, 1000);
  for (int k = 0; k < 50; ++k) {
    store.add(at_cycle(k, 1000));
    EXPECT_LE(store.bytes(), 10 * one);
  }
  EXPECT_EQ(store.list().front()->cycle, 0.0);
  EXPECT_EQ(store.list().back()->cycle, 49.0);
  std::size_t sum = 0;
  for (const auto& c : store.list()) sum += c->bytes();
  EXPECT_EQ(store.bytes(), sum);
}

TEST(CheckpointStore, AStateLargerThanTheBudgetIsNotKept) {
  CheckpointStore store(5000, 10);
  store.add(at_cycle(0, 100));
  store.add(at_cycle(1, 10000));
  EXPECT_EQ(store.list().size(), 1u);
  EXPECT_GT(store.too_large(), 5000u);
  store.clear();
  EXPECT_EQ(store.too_large(), 0u);
  EXPECT_TRUE(store.list().empty());
  EXPECT_EQ(store.bytes(), 0u);
}

TEST(CheckpointStore, RefusesCheckpointsOutOfOrder) {
  CheckpointStore store;
  store.add(at_cycle(5));
  store.add(at_cycle(5));  // equal cycles: a live change where a run started
  EXPECT_THROW(store.add(at_cycle(4)), std::logic_error);
}

TEST(CheckpointStore, ThinnedCopyForTheDocument) {
  std::vector<std::shared_ptr<const Checkpoint>> list;
  for (int k = 0; k < 40; ++k) list.push_back(at_cycle(k));
  const auto kept = thinned(list, 1 << 30, 32);
  EXPECT_LE(kept.size(), 32u);
  EXPECT_EQ(kept.front()->cycle, 0.0);
  EXPECT_EQ(kept.back()->cycle, 39.0);
  EXPECT_EQ(list.size(), 40u);  // a copy
  EXPECT_EQ(thinned(list, 0, 32).size(), 0u);
}

}  // namespace
}  // namespace gran
