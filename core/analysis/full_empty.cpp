#include "core/analysis/full_empty.h"

#include <stdexcept>

namespace gran {

namespace {

// acc += cur - prev, bin by bin (acc takes cur's range when still empty).
void add_increment(Histogram& acc, const Histogram& cur, const Histogram& prev) {
  if (acc.counts.empty()) {
    acc.lo = cur.lo;
    acc.hi = cur.hi;
    acc.counts.assign(cur.counts.size(), 0.0);
  }
  if (cur.counts.size() != acc.counts.size() || prev.counts.size() != acc.counts.size()) {
    throw std::invalid_argument("FullEmptyRecord: velocity histograms changed size");
  }
  for (std::size_t i = 0; i < cur.counts.size(); ++i) acc.counts[i] += cur.counts[i] - prev.counts[i];
  acc.underflow += cur.underflow - prev.underflow;
  acc.overflow += cur.overflow - prev.overflow;
}

void add_histogram(Histogram& acc, const Histogram& h) {
  if (h.counts.empty()) return;
  if (acc.counts.empty()) {
    acc = h;
    return;
  }
  if (acc.counts.size() != h.counts.size() || acc.lo != h.lo || acc.hi != h.hi) {
    throw std::invalid_argument("FullEmptyRecord::merge: velocity histograms differ in range");
  }
  for (std::size_t i = 0; i < h.counts.size(); ++i) acc.counts[i] += h.counts[i];
  acc.underflow += h.underflow;
  acc.overflow += h.overflow;
}

}  // namespace

void FullEmptyRecord::add_window(const Observables& before, const Observables& after,
                                 const std::vector<OccupationSample>& samples, double duration) {
  if (samples.empty()) return;
  if (after.vx.size() != 2 || after.vx[0].size() != 2 || after.profiles_by_compartment.size() != 2) {
    throw std::invalid_argument("FullEmptyRecord: needs two compartments of two species");
  }
  const WindowSplit split = split_window(samples, before.collisions, after.collisions, duration);
  if (split.full < 0) {
    ++windows_split;
    return;
  }
  ++windows_full;
  const int full = split.full;
  for (int side = 0; side < 2; ++side) {
    const int c = side == kFull ? full : 1 - full;
    for (int mu = 0; mu < 2; ++mu) add_increment(vx[side][mu], after.vx[c][mu], before.vx[c][mu]);
  }
  // The profiles are averages over the looks so far: their sums are the
  // average times the number of looks, and the window's share is the
  // difference of two such sums.
  const Profiles& pc = after.profiles_by_compartment[full];
  const Profiles& pp = before.profiles_by_compartment[full];
  const double sc = static_cast<double>(after.samples), sp = static_cast<double>(before.samples);
  if (density_sum.empty()) {
    z = pc.z;
    density_sum.assign(2, std::vector<double>(pc.z.size(), 0.0));
    energy_sum = density_sum;
  }
  const bool before_empty = pp.z.empty();
  for (int mu = 0; mu < 2; ++mu) {
    for (std::size_t b = 0; b < z.size(); ++b) {
      const double nc = pc.density[mu][b] * sc;
      const double np = before_empty ? 0.0 : pp.density[mu][b] * sp;
      const double ec = pc.temperature[mu][b] * nc;
      const double ep = before_empty ? 0.0 : pp.temperature[mu][b] * np;
      density_sum[mu][b] += nc - np;
      energy_sum[mu][b] += ec - ep;
    }
  }
  looks_full += sc - sp;
  windows.push_back(split.sample);
}

void FullEmptyRecord::merge(const FullEmptyRecord& other) {
  for (int side = 0; side < 2; ++side) {
    for (int mu = 0; mu < 2; ++mu) add_histogram(vx[side][mu], other.vx[side][mu]);
  }
  if (!other.density_sum.empty()) {
    if (density_sum.empty()) {
      z = other.z;
      density_sum = other.density_sum;
      energy_sum = other.energy_sum;
    } else {
      if (z.size() != other.z.size()) {
        throw std::invalid_argument("FullEmptyRecord::merge: profile bins differ");
      }
      for (int mu = 0; mu < 2; ++mu) {
        for (std::size_t b = 0; b < z.size(); ++b) {
          density_sum[mu][b] += other.density_sum[mu][b];
          energy_sum[mu][b] += other.energy_sum[mu][b];
        }
      }
    }
  }
  looks_full += other.looks_full;
  windows.insert(windows.end(), other.windows.begin(), other.windows.end());
  windows_full += other.windows_full;
  windows_split += other.windows_split;
}

Profiles FullEmptyRecord::full_profiles() const {
  Profiles p;
  if (density_sum.empty() || !(looks_full > 0.0)) return p;
  p.z = z;
  p.density.assign(2, std::vector<double>(z.size(), 0.0));
  p.temperature = p.density;
  for (int mu = 0; mu < 2; ++mu) {
    for (std::size_t b = 0; b < z.size(); ++b) {
      p.density[mu][b] = density_sum[mu][b] / looks_full;
      p.temperature[mu][b] = density_sum[mu][b] > 0.0 ? energy_sum[mu][b] / density_sum[mu][b] : 0.0;
    }
  }
  return p;
}

}  // namespace gran
