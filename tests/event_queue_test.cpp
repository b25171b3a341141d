// The event queues order slots by (time, slot) and agree with each other.
#include "core/event_queue.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <utility>
#include <vector>

namespace gran {
namespace {

template <class Q>
std::vector<std::pair<double, std::uint32_t>> drain(Q& q) {
  std::vector<std::pair<double, std::uint32_t>> out;
  while (!q.empty()) {
    const std::uint32_t s = q.top();
    out.emplace_back(q.top_time(), s);
    q.update(s, kNoEventTime);
  }
  return out;
}

template <class Q>
void pops_in_time_order() {
  Q q;
  q.reset(1000);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  for (std::uint32_t s = 0; s < 1000; ++s) q.update(s, u(rng));
  ASSERT_TRUE(q.check());
  const auto out = drain(q);
  ASSERT_EQ(out.size(), 1000u);
  EXPECT_TRUE(std::is_sorted(out.begin(), out.end()));
  EXPECT_TRUE(q.empty());
}

TEST(EventQueue, HeapPopsInTimeOrder) { pops_in_time_order<EventHeap>(); }
TEST(EventQueue, CalendarPopsInTimeOrder) { pops_in_time_order<CalendarQueue>(); }

template <class Q>
void ties_broken_by_slot() {
  Q q;
  q.reset(5);
  for (std::uint32_t s : {3u, 1u, 4u, 0u, 2u}) q.update(s, 1.5);
  const auto out = drain(q);
  ASSERT_EQ(out.size(), 5u);
  for (std::uint32_t k = 0; k < 5; ++k) EXPECT_EQ(out[k].second, k);
}

TEST(EventQueue, HeapBreaksTiesBySlot) { ties_broken_by_slot<EventHeap>(); }
TEST(EventQueue, CalendarBreaksTiesBySlot) { ties_broken_by_slot<CalendarQueue>(); }

template <class Q>
void update_moves_a_slot() {
  Q q;
  q.reset(3);
  q.update(0, 1.0);
  q.update(1, 2.0);
  q.update(2, 3.0);
  EXPECT_EQ(q.top(), 0u);
  q.update(0, 5.0);  // later: 1 becomes the top
  EXPECT_EQ(q.top(), 1u);
  q.update(2, 0.5);  // earlier: 2 becomes the top
  EXPECT_EQ(q.top(), 2u);
  EXPECT_DOUBLE_EQ(q.top_time(), 0.5);
  q.update(2, kNoEventTime);  // parked: never pops
  q.update(1, kNoEventTime);
  EXPECT_EQ(q.top(), 0u);
  q.update(0, kNoEventTime);
  EXPECT_TRUE(q.empty());
  EXPECT_TRUE(q.check());
}

TEST(EventQueue, HeapUpdateMovesASlot) { update_moves_a_slot<EventHeap>(); }
TEST(EventQueue, CalendarUpdateMovesASlot) { update_moves_a_slot<CalendarQueue>(); }

// The engine's access pattern (the "hold" model): pop the earliest, give it
// and a random other slot a new later time. Both queues must pop the same
// sequence, including across calendar window redistributions.
TEST(EventQueue, HeapAndCalendarAgreeOnHoldModel) {
  const std::uint32_t n = 2000;
  EventHeap h;
  CalendarQueue c;
  h.reset(n);
  c.reset(n);
  std::mt19937_64 rng(11);
  std::exponential_distribution<double> gap(1.0);
  for (std::uint32_t s = 0; s < n; ++s) {
    const double t = gap(rng);
    h.update(s, t);
    c.update(s, t);
  }
  for (int k = 0; k < 200000; ++k) {
    ASSERT_EQ(h.top(), c.top()) << "at pop " << k;
    ASSERT_EQ(h.top_time(), c.top_time());
    const std::uint32_t s = h.top();
    const double now = h.top_time();
    const double t1 = now + gap(rng);
    h.update(s, t1);
    c.update(s, t1);
    const std::uint32_t o = static_cast<std::uint32_t>(rng() % n);
    const double t2 = std::max(now, now + gap(rng) * (k % 7 == 0 ? 50.0 : 1.0));
    h.update(o, t2);
    c.update(o, t2);
  }
  EXPECT_TRUE(h.check());
  EXPECT_TRUE(c.check());
}

TEST(EventQueue, EventIsCompactAndKindsHaveNames) {
  EXPECT_EQ(sizeof(Event), 24u);
  EXPECT_STREQ(to_string(EventKind::kDiskDisk), "disk_disk");
  EXPECT_STREQ(to_string(EventKind::kCellUp), "cell_up");
}

}  // namespace
}  // namespace gran
