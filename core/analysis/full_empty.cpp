#include "core/analysis/full_empty.h"

#include <stdexcept>

namespace gran {

namespace {

// acc += h, bin by bin (acc takes h's range when still empty).
void add_histogram(Histogram& acc, const Histogram& h) {
  if (h.counts.empty()) return;
  if (acc.counts.empty()) {
    acc = h;
    return;
  }
  if (acc.counts.size() != h.counts.size() || acc.lo != h.lo || acc.hi != h.hi) {
    throw std::invalid_argument("FullEmptyRecord: velocity histograms differ in range");
  }
  for (std::size_t i = 0; i < h.counts.size(); ++i) acc.counts[i] += h.counts[i];
  acc.underflow += h.underflow;
  acc.overflow += h.overflow;
}

}  // namespace

void FullEmptyRecord::add_window(const WindowTally& w, std::size_t block) {
  if (w.vx.size() != 2 || w.vx[0].size() != 2 || w.vx[1].size() != 2) {
    throw std::invalid_argument("FullEmptyRecord: needs two compartments of two species");
  }
  const WindowSplit split = split_window(w);
  if (split.full < 0) {
    if (w.looks > 0.0) ++windows_split;
    return;
  }
  ++windows_full;
  const int full_c = split.full;
  for (int side = 0; side < 2; ++side) {
    const int c = side == kFull ? full_c : 1 - full_c;
    for (int mu = 0; mu < 2; ++mu) add_histogram(vx[side][mu], w.vx[c][mu]);
  }
  full.add(w, full_c, block);
  windows.push_back(split.sample);
}

void FullEmptyRecord::merge(const FullEmptyRecord& other) {
  for (int side = 0; side < 2; ++side) {
    for (int mu = 0; mu < 2; ++mu) add_histogram(vx[side][mu], other.vx[side][mu]);
  }
  full.merge(other.full);
  windows.insert(windows.end(), other.windows.begin(), other.windows.end());
  windows_full += other.windows_full;
  windows_split += other.windows_split;
}

}  // namespace gran
