// The event queues order slots by (time, slot) and agree with each other.
#include "core/edmd/event_queue.h"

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
    q.update(s, kNever);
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
  q.update(2, kNever);  // parked: never pops
  q.update(1, kNever);
  EXPECT_EQ(q.top(), 0u);
  q.update(0, kNever);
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

// Drives both queues through the same schedule and checks every pop agrees.
// gap(k) gives the k-th rescheduling delay, so a test can change the rate.
template <class Gap>
void agree_on_schedule(std::uint32_t n, int pops, Gap gap, double* width_mid = nullptr,
                       double* width_end = nullptr) {
  EventHeap h;
  CalendarQueue c;
  h.reset(n);
  c.reset(n);
  for (std::uint32_t s = 0; s < n; ++s) {
    const double t = gap(-1);
    h.update(s, t);
    c.update(s, t);
  }
  for (int k = 0; k < pops; ++k) {
    ASSERT_EQ(h.top(), c.top()) << "at pop " << k;
    ASSERT_EQ(h.top_time(), c.top_time()) << "at pop " << k;
    const std::uint32_t s = h.top();
    const double t = h.top_time() + gap(k);
    h.update(s, t);
    c.update(s, t);
    if (width_mid != nullptr && k == pops / 3) *width_mid = c.bucket_width();
  }
  if (width_end != nullptr) *width_end = c.bucket_width();
  EXPECT_TRUE(c.check());
}

// Entries far beyond one calendar year (nb buckets x width) share buckets
// with near ones; they must be skipped until their own year comes round.
TEST(EventQueue, CalendarSkipsEntriesOfLaterYears) {
  std::mt19937_64 rng(5);
  std::exponential_distribution<double> e(1.0);
  // One event in 20 is rescheduled 1e4 mean gaps ahead: about 80 years of
  // a 64-slot queue's calendar.
  agree_on_schedule(64, 100000, [&](int k) { return e(rng) * (k % 20 == 0 ? 1e4 : 1.0); });
}

// A lone early entry and the rest a long empty stretch later: the search
// jumps over the empty year(s) instead of scanning day by day for ever.
TEST(EventQueue, CalendarJumpsOverEmptyYears) {
  CalendarQueue c;
  c.reset(20);
  for (std::uint32_t s = 0; s < 20; ++s) c.update(s, 1.0 + 1e-3 * s);  // width ~ 1e-4
  for (std::uint32_t s = 0; s < 19; ++s) {
    ASSERT_EQ(c.top(), s);
    c.update(s, 1e6 + s);  // about 1e10 widths ahead
  }
  EXPECT_EQ(c.top(), 19u);
  c.update(19, 2e6);
  for (std::uint32_t s = 0; s < 19; ++s) {
    ASSERT_EQ(c.top(), s);
    ASSERT_EQ(c.top_time(), 1e6 + s);
    c.update(s, kNever);
  }
  EXPECT_EQ(c.top(), 19u);
  EXPECT_TRUE(c.check());
}

// The event rate changes by 1000x mid-run (a bed collapsing, a drive
// switched on): the calendar re-tunes its width and keeps the heap's order.
TEST(EventQueue, CalendarRetunesWhenTheRateChanges) {
  std::mt19937_64 rng(9);
  std::exponential_distribution<double> e(1.0);
  double mid = 0.0, end = 0.0;
  agree_on_schedule(
      500, 300000, [&](int k) { return e(rng) * (k < 100000 ? 1.0 : 1e-3); }, &mid, &end);
  // The width follows the pop interval (kWidthFactor x it, re-tuned beyond
  // a 4x drift): 1000x faster pops must shrink it by well over 100x.
  EXPECT_LT(end, mid / 100.0) << "width " << mid << " -> " << end;
  agree_on_schedule(
      500, 300000, [&](int k) { return e(rng) * (k < 100000 ? 1e-3 : 1.0); }, &mid, &end);
  EXPECT_GT(end, mid * 100.0) << "width " << mid << " -> " << end;
}

// A disk's kept event is 16 bytes (the queue keeps its time) and gives back
// every field of the event exactly: a pair's partner and counter, a base
// contact's base velocity in the same bits, a barrier's part.
TEST(EventQueue, EventRecordIsCompactAndExactAndKindsHaveNames) {
  EXPECT_EQ(sizeof(EventRecord), 16u);
  Event pair;
  pair.kind = EventKind::kDiskDisk;
  pair.j = 0xfffffffdu;
  pair.counter = 0x89abcdefu;
  const Event p = EventRecord::of(pair).at(2.5);
  EXPECT_EQ(p.time, 2.5);
  EXPECT_EQ(p.kind, EventKind::kDiskDisk);
  EXPECT_EQ(p.j, 0xfffffffdu);
  EXPECT_EQ(p.counter, 0x89abcdefu);
  Event base;
  base.kind = EventKind::kBase;
  base.base_velocity = -12.345678901234567;
  const Event b = EventRecord::of(base).at(1.0);
  EXPECT_EQ(b.kind, EventKind::kBase);
  EXPECT_EQ(b.base_velocity, -12.345678901234567);
  Event bar;
  bar.kind = EventKind::kBarrier;
  bar.j = 3;
  bar.part = 2;
  const Event r = EventRecord::of(bar).at(0.0);
  EXPECT_EQ(r.j, 3u);
  EXPECT_EQ(r.part, 2);
  EXPECT_STREQ(to_string(EventKind::kDiskDisk), "disk_disk");
  EXPECT_STREQ(to_string(EventKind::kCellUp), "cell_up");
}

// A saved disk's event stores its kind's number: the kinds of states
// written so far keep their numbers and names, whatever kinds are added
// (before EventKind::kCount). Every name reads back as its kind.
TEST(EventKinds, KeepTheirNumbersAndNamesAndReadBack) {
  const char* const saved[] = {"none",     "disk_disk", "wall_left",  "wall_right",
                               "wall_top", "base",      "barrier",    "cell_left",
                               "cell_right", "cell_down", "cell_up"};
  for (int k = 0; k < 11; ++k) EXPECT_STREQ(kEventKindNames[k], saved[k]) << k;
  EXPECT_EQ(static_cast<int>(EventKind::kCellUp), 10);
  for (int k = 0; k < kEventKinds; ++k) {
    EventKind back = EventKind::kCount;
    ASSERT_TRUE(from_string(kEventKindNames[k], back)) << kEventKindNames[k];
    EXPECT_EQ(static_cast<int>(back), k);
  }
  EventKind none = EventKind::kNone;
  EXPECT_FALSE(from_string("cell_sideways", none));
  EXPECT_STREQ(to_string(EventKind::kCount), "?");
}

}  // namespace
}  // namespace gran
