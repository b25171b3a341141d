#include "core/event_queue.h"

#include <algorithm>
#include <cmath>

namespace gran {

const char* to_string(EventKind kind) {
  switch (kind) {
    case EventKind::kNone: return "none";
    case EventKind::kDiskDisk: return "disk_disk";
    case EventKind::kWallLeft: return "wall_left";
    case EventKind::kWallRight: return "wall_right";
    case EventKind::kWallTop: return "wall_top";
    case EventKind::kBase: return "base";
    case EventKind::kBarrier: return "barrier";
    case EventKind::kCellLeft: return "cell_left";
    case EventKind::kCellRight: return "cell_right";
    case EventKind::kCellDown: return "cell_down";
    case EventKind::kCellUp: return "cell_up";
  }
  return "?";
}

// ---------------------------------------------------------------- EventHeap

void EventHeap::reset(std::uint32_t n) {
  heap_.resize(n);
  pos_.resize(n);
  for (std::uint32_t s = 0; s < n; ++s) {
    heap_[s] = {kNoEventTime, s};
    pos_[s] = s;
  }
}

void EventHeap::sift_up(std::uint32_t p) {
  const Entry e = heap_[p];
  while (p > 0) {
    const std::uint32_t parent = (p - 1) / 2;
    if (!less(e, heap_[parent])) break;
    heap_[p] = heap_[parent];
    pos_[heap_[p].slot] = p;
    p = parent;
  }
  heap_[p] = e;
  pos_[e.slot] = p;
}

void EventHeap::sift_down(std::uint32_t p) {
  const Entry e = heap_[p];
  const std::uint32_t n = static_cast<std::uint32_t>(heap_.size());
  for (;;) {
    std::uint32_t c = 2 * p + 1;
    if (c >= n) break;
    if (c + 1 < n && less(heap_[c + 1], heap_[c])) ++c;
    if (!less(heap_[c], e)) break;
    heap_[p] = heap_[c];
    pos_[heap_[p].slot] = p;
    p = c;
  }
  heap_[p] = e;
  pos_[e.slot] = p;
}

void EventHeap::update(std::uint32_t slot, double time) {
  const std::uint32_t p = pos_[slot];
  const Entry old = heap_[p];
  heap_[p].time = time;
  if (less(heap_[p], old)) {
    sift_up(p);
  } else {
    sift_down(p);
  }
}

bool EventHeap::check() const {
  const std::size_t n = heap_.size();
  if (pos_.size() != n) return false;
  for (std::size_t p = 0; p < n; ++p) {
    if (pos_[heap_[p].slot] != p) return false;
    if (p > 0 && less(heap_[p], heap_[(p - 1) / 2])) return false;
  }
  return true;
}

std::size_t EventHeap::memory_bytes() const {
  return heap_.capacity() * sizeof(Entry) + pos_.capacity() * sizeof(std::uint32_t);
}

// ------------------------------------------------------------ CalendarQueue

namespace {
// Bucket width = kWidthFactor x the mean time between pops: about two events
// per bucket, short scans, few overflow passes (tuned in engine_bench).
constexpr double kWidthFactor = 2.0;

inline bool key_less(double ta, std::uint32_t a, double tb, std::uint32_t b) {
  return ta < tb || (ta == tb && a < b);
}
}  // namespace

void CalendarQueue::reset(std::uint32_t n) {
  node_.assign(n, Node{});
  std::uint32_t nb = 16;
  while (nb < n) nb *= 2;
  heads_.assign(nb, kNoSlot);
  overflow_head_ = kNoSlot;
  width_ = 1.0;
  origin_ = 0.0;
  cur_ = nb;  // window used up: the first find_top redistributes
  top_ = kNoSlot;
  top_valid_ = true;
  in_buckets_ = 0;
  last_top_time_ = 0.0;
  pops_since_ = 0;
  window_start_time_ = 0.0;
}

void CalendarQueue::link(std::uint32_t slot) {
  Node& nd = node_[slot];
  const double nb = static_cast<double>(heads_.size());
  const double b = (nd.time - origin_) / width_;
  if (cur_ < heads_.size() && b < nb) {
    const std::uint32_t bi = b > 0.0 ? static_cast<std::uint32_t>(b) : 0u;
    nd.bucket = static_cast<std::int32_t>(bi);
    if (bi < cur_) cur_ = bi;
    ++in_buckets_;
  } else {
    nd.bucket = kOverflow;
  }
  std::uint32_t& head = head_of(nd.bucket);
  nd.prev = kNoSlot;
  nd.next = head;
  if (head != kNoSlot) node_[head].prev = slot;
  head = slot;
}

void CalendarQueue::unlink(std::uint32_t slot) {
  Node& nd = node_[slot];
  if (nd.bucket == kParked) return;
  if (nd.prev != kNoSlot) {
    node_[nd.prev].next = nd.next;
  } else {
    head_of(nd.bucket) = nd.next;
  }
  if (nd.next != kNoSlot) node_[nd.next].prev = nd.prev;
  if (nd.bucket >= 0) --in_buckets_;
  nd.bucket = kParked;
  nd.next = nd.prev = kNoSlot;
}

void CalendarQueue::update(std::uint32_t slot, double time) {
  unlink(slot);
  node_[slot].time = time;
  if (time != kNoEventTime) link(slot);
  if (!top_valid_) return;
  if (slot == top_) {
    top_valid_ = false;
  } else if (time != kNoEventTime &&
             (top_ == kNoSlot || key_less(time, slot, node_[top_].time, top_))) {
    top_ = slot;
  }
}

void CalendarQueue::redistribute() const {
  // Collect the overflow list, choose a new window starting at its minimum.
  std::uint32_t s = overflow_head_;
  double tmin = kNoEventTime;
  double tsum = 0.0;
  std::uint64_t m = 0;
  while (s != kNoSlot) {
    tmin = std::min(tmin, node_[s].time);
    tsum += node_[s].time;
    ++m;
    s = node_[s].next;
  }
  if (m == 0) return;
  double w = 0.0;
  const double elapsed = last_top_time_ - window_start_time_;
  if (pops_since_ > 64 && elapsed > 0.0) {
    w = kWidthFactor * elapsed / static_cast<double>(pops_since_);
  } else {
    w = kWidthFactor * (tsum / static_cast<double>(m) - tmin) / static_cast<double>(m);
  }
  // Keep the window representable: never below the resolution of tmin.
  const double floor_w = std::max(std::fabs(tmin), 1e-300) * 1e-12;
  if (!(w > floor_w) || !std::isfinite(w)) w = std::max(floor_w, 1e-12);
  width_ = w;
  origin_ = tmin;
  cur_ = 0;
  window_start_time_ = tmin;
  pops_since_ = 0;
  // Re-link every overflow node: those inside the new window go to buckets.
  s = overflow_head_;
  overflow_head_ = kNoSlot;
  while (s != kNoSlot) {
    const std::uint32_t next = node_[s].next;
    node_[s].bucket = kParked;
    const_cast<CalendarQueue*>(this)->link(s);
    s = next;
  }
}

void CalendarQueue::find_top() const {
  for (;;) {
    const std::uint32_t nb = static_cast<std::uint32_t>(heads_.size());
    if (in_buckets_ > 0) {
      while (cur_ < nb && heads_[cur_] == kNoSlot) ++cur_;
    } else {
      cur_ = nb;
    }
    if (cur_ < nb) {
      std::uint32_t best = heads_[cur_];
      for (std::uint32_t s = node_[best].next; s != kNoSlot; s = node_[s].next) {
        if (key_less(node_[s].time, s, node_[best].time, best)) best = s;
      }
      top_ = best;
      top_valid_ = true;
      last_top_time_ = node_[best].time;
      ++pops_since_;
      return;
    }
    if (overflow_head_ == kNoSlot) {
      top_ = kNoSlot;
      top_valid_ = true;
      return;
    }
    redistribute();
  }
}

bool CalendarQueue::check() const {
  std::uint32_t counted = 0;
  for (std::uint32_t b = 0; b < heads_.size(); ++b) {
    std::uint32_t prev = kNoSlot;
    for (std::uint32_t s = heads_[b]; s != kNoSlot; s = node_[s].next) {
      if (node_[s].bucket != static_cast<std::int32_t>(b) || node_[s].prev != prev) return false;
      if (b < cur_ && in_buckets_ > 0) return false;
      prev = s;
      ++counted;
    }
  }
  if (counted != in_buckets_) return false;
  for (std::uint32_t s = 0; s < node_.size(); ++s) {
    if ((node_[s].time == kNoEventTime) != (node_[s].bucket == kParked)) return false;
  }
  return true;
}

std::size_t CalendarQueue::memory_bytes() const {
  return node_.capacity() * sizeof(Node) + heads_.capacity() * sizeof(std::uint32_t);
}

}  // namespace gran
