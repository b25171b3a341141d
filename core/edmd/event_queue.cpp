#include "core/edmd/event_queue.h"

#include <algorithm>
#include <cmath>

namespace gran {

const char* to_string(EventKind kind) {
  const int k = static_cast<int>(kind);
  return k >= 0 && k < kEventKinds ? kEventKindNames[k] : "?";
}

bool from_string(const std::string& name, EventKind& kind) {
  for (int k = 0; k < kEventKinds; ++k) {
    if (name == kEventKindNames[k]) {
      kind = static_cast<EventKind>(k);
      return true;
    }
  }
  return false;
}

// ---------------------------------------------------------------- EventHeap

void EventHeap::reset(std::uint32_t n) {
  heap_.resize(n);
  pos_.resize(n);
  for (std::uint32_t s = 0; s < n; ++s) {
    heap_[s] = {kNever, s};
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
// Bucket width = kWidthFactor x the mean time between pops: about two
// entries per bucket, short scans (tuned in engine_bench).
constexpr double kWidthFactor = 2.0;
// Re-tune only when the pop interval drifts this far from the tuned one.
constexpr double kRetuneRatio = 4.0;

inline bool key_less(double ta, std::uint32_t a, double tb, std::uint32_t b) {
  return ta < tb || (ta == tb && a < b);
}
}  // namespace

void CalendarQueue::reset(std::uint32_t n) {
  node_.assign(n, Node{});
  std::uint32_t nb = 16;
  while (nb < n) nb *= 2;
  heads_.assign(nb, kNoSlot);
  mask_ = nb - 1;
  built_ = false;
  width_ = inv_width_ = 1.0;
  origin_ = 0.0;
  day_ = 0;
  linked_ = 0;
  top_ = kNoSlot;
  top_valid_ = true;
  pops_ = 0;
  tune_t0_ = last_top_time_ = 0.0;
}

void CalendarQueue::link(std::uint32_t slot) const {
  Node& nd = node_[slot];
  const std::int64_t d = day_of(nd.time);
  if (d < day_) day_ = d;
  const std::uint32_t b = static_cast<std::uint32_t>(static_cast<std::uint64_t>(d) & mask_);
  nd.bucket = b;
  nd.prev = kNoSlot;
  nd.next = heads_[b];
  if (nd.next != kNoSlot) node_[nd.next].prev = slot;
  heads_[b] = slot;
  ++linked_;
}

void CalendarQueue::unlink(std::uint32_t slot) const {
  Node& nd = node_[slot];
  if (nd.bucket == kParked) return;
  if (nd.prev != kNoSlot) {
    node_[nd.prev].next = nd.next;
  } else {
    heads_[nd.bucket] = nd.next;
  }
  if (nd.next != kNoSlot) node_[nd.next].prev = nd.prev;
  --linked_;
  nd.bucket = kParked;
  nd.next = nd.prev = kNoSlot;
}

void CalendarQueue::update(std::uint32_t slot, double time) {
  if (built_) unlink(slot);
  node_[slot].time = time;
  if (built_ && time != kNever) link(slot);
  if (!top_valid_) return;
  if (slot == top_) {
    top_valid_ = false;
  } else if (time != kNever &&
             (top_ == kNoSlot || key_less(time, slot, node_[top_].time, top_))) {
    top_ = slot;
  }
}

void CalendarQueue::rebuild(double width) const {
  // Day 0 starts at the earliest scheduled time; every entry is relinked.
  double tmin = kNever;
  for (const Node& nd : node_) tmin = std::min(tmin, nd.time);
  std::fill(heads_.begin(), heads_.end(), kNoSlot);
  for (Node& nd : node_) {
    nd.bucket = kParked;
    nd.next = nd.prev = kNoSlot;
  }
  linked_ = 0;
  built_ = true;
  if (tmin == kNever) tmin = last_top_time_;
  // Keep the days representable: w never below the resolution of the times.
  const double floor_w = std::max(std::fabs(tmin), 1e-300) * 1e-12;
  if (!(width > floor_w) || !std::isfinite(width)) width = std::max(floor_w, 1e-12);
  width_ = width;
  inv_width_ = 1.0 / width;
  origin_ = tmin == kNever ? 0.0 : tmin;
  day_ = 0;
  for (std::uint32_t s = 0; s < node_.size(); ++s) {
    if (node_[s].time != kNever) link(s);
  }
  pops_ = 0;
  tune_t0_ = last_top_time_;
}

void CalendarQueue::find_top() const {
  if (!built_) {
    // First use: the width from the spread of what is scheduled (about
    // kWidthFactor x the mean gap between consecutive scheduled times).
    double tmin = kNever, tsum = 0.0;
    std::uint64_t m = 0;
    for (const Node& nd : node_) {
      if (nd.time == kNever) continue;
      tmin = std::min(tmin, nd.time);
      tsum += nd.time;
      ++m;
    }
    rebuild(m > 0 ? kWidthFactor * (tsum / static_cast<double>(m) - tmin) / static_cast<double>(m)
                  : 1.0);
    last_top_time_ = tune_t0_ = m > 0 ? tmin : 0.0;
  } else if (pops_ >= 4 * static_cast<std::uint64_t>(heads_.size())) {
    // Re-tune when the pops of the last ~4 years drift from the width.
    const double elapsed = last_top_time_ - tune_t0_;
    const double target = kWidthFactor * elapsed / static_cast<double>(pops_);
    pops_ = 0;
    tune_t0_ = last_top_time_;
    if (target > 0.0 && (target > kRetuneRatio * width_ || kRetuneRatio * target < width_)) {
      rebuild(target);
    }
  }
  if (linked_ == 0) {
    top_ = kNoSlot;
    top_valid_ = true;
    return;
  }
  const std::uint32_t nb = mask_ + 1;
  for (std::uint32_t scanned = 0; scanned < nb; ++scanned, ++day_) {
    const std::uint32_t b = static_cast<std::uint32_t>(static_cast<std::uint64_t>(day_) & mask_);
    std::uint32_t best = kNoSlot;
    for (std::uint32_t s = heads_[b]; s != kNoSlot; s = node_[s].next) {
      if (day_of(node_[s].time) > day_) continue;  // a later year
      if (best == kNoSlot || key_less(node_[s].time, s, node_[best].time, best)) best = s;
    }
    if (best != kNoSlot) {
      top_ = best;
      top_valid_ = true;
      last_top_time_ = node_[best].time;
      ++pops_;
      return;
    }
  }
  // A whole year without an entry: jump straight to the earliest one.
  std::uint32_t best = kNoSlot;
  for (std::uint32_t s = 0; s < node_.size(); ++s) {
    if (node_[s].bucket == kParked) continue;
    if (best == kNoSlot || key_less(node_[s].time, s, node_[best].time, best)) best = s;
  }
  day_ = day_of(node_[best].time);
  top_ = best;
  top_valid_ = true;
  last_top_time_ = node_[best].time;
  ++pops_;
}

bool CalendarQueue::check() const {
  if (!built_) return true;
  std::uint32_t counted = 0;
  for (std::uint32_t b = 0; b < heads_.size(); ++b) {
    std::uint32_t prev = kNoSlot;
    for (std::uint32_t s = heads_[b]; s != kNoSlot; s = node_[s].next) {
      const std::int64_t d = day_of(node_[s].time);
      if (node_[s].bucket != b || node_[s].prev != prev) return false;
      if ((static_cast<std::uint64_t>(d) & mask_) != b) return false;
      if (d < day_) return false;  // nothing linked before the current day
      prev = s;
      ++counted;
    }
  }
  if (counted != linked_) return false;
  for (std::uint32_t s = 0; s < node_.size(); ++s) {
    if ((node_[s].time == kNever) != (node_[s].bucket == kParked)) return false;
  }
  return true;
}

std::size_t CalendarQueue::memory_bytes() const {
  return node_.capacity() * sizeof(Node) + heads_.capacity() * sizeof(std::uint32_t);
}

}  // namespace gran
