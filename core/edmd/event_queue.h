// The event queue of the event-driven engine: it only orders.
//
// Scheme (one event per disk, Smallenburg/Paul style): every disk owns one
// slot holding its earliest predicted event. The queue keys slots by event
// time, ties broken by slot index, so the order of events never depends on
// the queue's internal layout (the heap and the calendar queue give the same
// bits). Stale events are dropped lazily: a disk-disk event remembers the
// partner's collision counter; if the partner took part in another event
// since, the counters differ and the owner is simply re-predicted.
//
// Two interchangeable queues with the same small interface:
//   EventHeap      an indexed binary heap of (time, slot): O(log N) update;
//   CalendarQueue  Paul's bucket queue: O(1) expected update and pop when the
//                  bucket width matches the event rate; bucket lists unsorted.
// The engine uses `EventQueue` (the faster one, measured in
// tests/bench/engine_bench.cpp and docs/performance.md).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "core/util/fast_floor.h"
#include "core/util/never.h"

namespace gran {

/// What an event does; the partner field j means something per kind.
enum class EventKind : std::uint8_t {
  kNone,        ///< nothing scheduled (time = kNever)
  kDiskDisk,    ///< j = partner disk
  kWallLeft,    ///< x = radius
  kWallRight,   ///< x = Lx - radius
  kWallTop,     ///< z = Lz - radius
  kBase,        ///< the vibrated base
  kBarrier,     ///< j = barrier index, part = which part (face, point, top)
  kCellLeft,    ///< leaves its cell through the left boundary
  kCellRight,
  kCellDown,
  kCellUp,
  // A new kind goes here, before kCount, with its name in kEventKindNames:
  // a saved disk's event stores its kind's number, so the numbers of the
  // kinds above never change (tests/edmd/event_queue_test.cpp holds them).
  kCount,  ///< the number of kinds, not a kind
};

/// The number of event kinds: the size of every table indexed by kind.
inline constexpr int kEventKinds = static_cast<int>(EventKind::kCount);

/// Each kind's short lower-case name, in enumerator order: what state files
/// (version 7 on) and the observables' events_by_kind call it.
inline constexpr const char* kEventKindNames[] = {
    "none",      "disk_disk",  "wall_left", "wall_right", "wall_top", "base",
    "barrier",   "cell_left",  "cell_right", "cell_down", "cell_up",
};
static_assert(sizeof(kEventKindNames) / sizeof(kEventKindNames[0]) == kEventKinds,
              "every EventKind needs its name in kEventKindNames");

/// Short lower-case name ("disk_disk", "wall_left", ...); "?" for kCount.
const char* to_string(EventKind kind);
/// The kind of a name of kEventKindNames; false for another text.
bool from_string(const std::string& name, EventKind& kind);

/// A scheduled event, as a prediction makes it and a handler reads it.
struct Event {
  double time = kNever;           ///< absolute simulated time, s
  std::uint32_t j = 0;            ///< partner disk, or barrier index
  std::uint32_t counter = 0;      ///< partner's collision counter at prediction
  EventKind kind = EventKind::kNone;
  std::uint8_t part = 0;          ///< barrier part (see collide/predict)
  double base_velocity = 0.0;     ///< kBase: the base's velocity at the contact, cm/s
};

/// A disk's event as it is kept between prediction and processing: all of
/// Event but its time, which the queue keeps (16 bytes, not 24 + 8). A base
/// contact has no partner, so its base velocity takes the partner's bits.
struct EventRecord {
  std::uint64_t data = 0;  ///< j | counter << 32, or a kBase event's base velocity
  EventKind kind = EventKind::kNone;
  std::uint8_t part = 0;

  static EventRecord of(const Event& e) {
    EventRecord r;
    r.kind = e.kind;
    r.part = e.part;
    if (e.kind == EventKind::kBase) {
      std::memcpy(&r.data, &e.base_velocity, sizeof r.data);
    } else {
      r.data = e.j | static_cast<std::uint64_t>(e.counter) << 32;
    }
    return r;
  }
  /// The event, at `time` (the queue's key of the disk).
  Event at(double time) const {
    Event e;
    e.time = time;
    e.kind = kind;
    e.part = part;
    if (kind == EventKind::kBase) {
      std::memcpy(&e.base_velocity, &data, sizeof data);
    } else {
      e.j = static_cast<std::uint32_t>(data);
      e.counter = static_cast<std::uint32_t>(data >> 32);
    }
    return e;
  }
};
static_assert(sizeof(EventRecord) == 16, "EventRecord should stay compact");

/// Indexed binary heap of slots keyed by (time, slot).
class EventHeap {
 public:
  /// n slots, all unscheduled (time kNever).
  void reset(std::uint32_t n);
  /// Sets the key of `slot` (kNever parks it).
  void update(std::uint32_t slot, double time);
  /// The slot with the earliest time; only meaningful if !empty().
  std::uint32_t top() const { return heap_[0].slot; }
  double top_time() const { return heap_.empty() ? kNever : heap_[0].time; }
  bool empty() const { return heap_.empty() || heap_[0].time == kNever; }
  double time_of(std::uint32_t slot) const { return heap_[pos_[slot]].time; }
  std::uint32_t size() const { return static_cast<std::uint32_t>(pos_.size()); }
  /// Heap property and index map are consistent.
  bool check() const;
  std::size_t memory_bytes() const;

 private:
  struct Entry {
    double time;
    std::uint32_t slot;
  };
  static bool less(const Entry& a, const Entry& b) {
    return a.time < b.time || (a.time == b.time && a.slot < b.slot);
  }
  void sift_up(std::uint32_t p);
  void sift_down(std::uint32_t p);

  std::vector<Entry> heap_;
  std::vector<std::uint32_t> pos_;
};

/// Calendar (bucket) queue of slots keyed by (time, slot), after Brown's
/// calendar: nb unsorted buckets of width w form a circular "year" of nb w
/// seconds; a time t belongs to day d(t) = floor((t - origin)/w) and lives in
/// bucket d mod nb, so every insertion is O(1) and nothing is ever moved
/// in bulk when the clock passes the end of a window. The top is the
/// smallest key among the entries of the current day's bucket that belong
/// to that day (later years share the bucket and are skipped). w is set from
/// the spread of the first events and re-tuned, by relinking every entry,
/// only when the observed time between pops drifts from it by 4x.
class CalendarQueue {
 public:
  void reset(std::uint32_t n);
  void update(std::uint32_t slot, double time);
  std::uint32_t top() const {
    if (!top_valid_) find_top();
    return top_;
  }
  double top_time() const {
    if (!top_valid_) find_top();
    return top_ == kNoSlot ? kNever : node_[top_].time;
  }
  bool empty() const { return top_time() == kNever; }
  double time_of(std::uint32_t slot) const { return node_[slot].time; }
  std::uint32_t size() const { return static_cast<std::uint32_t>(node_.size()); }
  bool check() const;
  std::size_t memory_bytes() const;
  /// The bucket width w in use, s (1 before the first top is asked for).
  double bucket_width() const { return width_; }

 private:
  static constexpr std::uint32_t kNoSlot = 0xffffffffu;
  static constexpr std::uint32_t kParked = 0xffffffffu;  // time kNever, or not yet linked
  struct Node {
    double time = kNever;
    std::uint32_t next = kNoSlot;
    std::uint32_t prev = kNoSlot;
    std::uint32_t bucket = kParked;
  };
  /// The day of time t: the one formula every placement and test uses.
  std::int64_t day_of(double t) const {
    const double d = (t - origin_) * inv_width_;
    if (!(d > -9.0e15)) return -9000000000000000000ll;
    return d < 9.0e15 ? floor_int(d) : 9000000000000000000ll;  // far years share a day
  }
  void link(std::uint32_t slot) const;
  void unlink(std::uint32_t slot) const;
  void find_top() const;
  void rebuild(double width) const;

  mutable std::vector<Node> node_;
  mutable std::vector<std::uint32_t> heads_;
  mutable std::uint32_t mask_ = 0;
  mutable bool built_ = false;        // false until the first find_top sets w
  mutable double width_ = 1.0;        // bucket width w, s
  mutable double inv_width_ = 1.0;
  mutable double origin_ = 0.0;       // time of day 0
  mutable std::int64_t day_ = 0;      // current day: no linked entry is earlier
  mutable std::uint32_t linked_ = 0;  // entries in buckets
  mutable std::uint32_t top_ = kNoSlot;
  mutable bool top_valid_ = false;
  // Width tuning: pops and the time they spanned since the last check.
  mutable std::uint64_t pops_ = 0;
  mutable double tune_t0_ = 0.0;
  mutable double last_top_time_ = 0.0;
};

/// The queue the engine uses (the faster in engine_bench).
using EventQueue = CalendarQueue;

}  // namespace gran
