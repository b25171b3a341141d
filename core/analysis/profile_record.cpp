#include "core/analysis/profile_record.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace gran {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void add_into(std::vector<std::vector<double>>& acc, const std::vector<std::vector<double>>& v) {
  for (std::size_t a = 0; a < v.size(); ++a) {
    for (std::size_t b = 0; b < v[a].size(); ++b) acc[a][b] += v[a][b];
  }
}

// The weighted mean of x_b (weights w_b) is `mean`; its batch-means standard
// error over the blocks with w_b > 0 (NaN with fewer than 2).
double batch_error(const std::vector<double>& x, const std::vector<double>& w, double mean) {
  double sw = 0.0, s = 0.0;
  int n = 0;
  for (std::size_t b = 0; b < x.size(); ++b) {
    if (!(w[b] > 0.0)) continue;
    sw += w[b];
    s += w[b] * w[b] * (x[b] - mean) * (x[b] - mean);
    ++n;
  }
  if (n < 2) return kNaN;
  return std::sqrt(n / (n - 1.0) * s) / sw;
}

}  // namespace

void ProfileRecord::add(const WindowTally& w, int compartment, std::size_t block) {
  if (compartment < 0 || static_cast<std::size_t>(compartment) >= w.occupancy.size()) {
    throw std::invalid_argument("ProfileRecord: compartment " + std::to_string(compartment) +
                                " not in the window (" + std::to_string(w.occupancy.size()) + ")");
  }
  const auto& occ = w.occupancy[compartment];
  const std::size_t species = occ.size(), bins = species ? occ[0].size() : 0;
  if (z.empty()) {
    z.resize(bins);
    for (std::size_t b = 0; b < bins; ++b) z[b] = w.z_lo + (static_cast<double>(b) + 0.5) * w.z_bin;
    bin_area = w.z_bin * w.compartment_width;
  } else if (z.size() != bins || (!blocks.empty() && !blocks[0].occupancy.empty() &&
                                  blocks[0].occupancy.size() != species)) {
    throw std::invalid_argument("ProfileRecord: the window's bins differ from the record's");
  }
  if (blocks.size() <= block) blocks.resize(block + 1);
  for (ProfileBlock& p : blocks) {
    if (p.occupancy.empty()) {
      p.occupancy.assign(species, std::vector<double>(bins, 0.0));
      p.kinetic = p.passages = p.occupancy;
    }
  }
  ProfileBlock& p = blocks[block];
  p.looks += w.looks;
  add_into(p.occupancy, occ);
  add_into(p.kinetic, w.kinetic[compartment]);
  add_into(p.passages, w.passages[compartment]);
}

void ProfileRecord::merge(const ProfileRecord& other) {
  if (other.empty()) return;
  if (empty()) {
    *this = other;
    return;
  }
  if (z.size() != other.z.size() || bin_area != other.bin_area) {
    throw std::invalid_argument("ProfileRecord::merge: the records' bins differ");
  }
  blocks.insert(blocks.end(), other.blocks.begin(), other.blocks.end());
}

ProfileEstimate ProfileRecord::estimate(double min_passages) const {
  ProfileEstimate e;
  e.min_passages = min_passages;
  if (empty() || blocks.empty()) return e;
  const std::size_t species = blocks[0].occupancy.size(), bins = z.size();
  e.mean.z = z;
  e.mean.density.assign(species, std::vector<double>(bins, kNaN));
  e.mean.temperature = e.density_error = e.temperature_error = e.mean.density;
  e.passages.assign(species, std::vector<double>(bins, 0.0));
  double looks = 0.0;
  std::vector<double> block_looks;
  for (const ProfileBlock& p : blocks) {
    looks += p.looks;
    block_looks.push_back(p.looks);
    if (p.looks > 0.0) ++e.blocks;
  }
  if (!(looks > 0.0) || !(bin_area > 0.0)) return e;
  std::vector<double> dens(blocks.size()), temp(blocks.size()), occ(blocks.size());
  for (std::size_t a = 0; a < species; ++a) {
    for (std::size_t b = 0; b < bins; ++b) {
      double n = 0.0, ke = 0.0, pass = 0.0;
      for (std::size_t k = 0; k < blocks.size(); ++k) {
        const ProfileBlock& p = blocks[k];
        n += p.occupancy[a][b];
        ke += p.kinetic[a][b];
        pass += p.passages[a][b];
        occ[k] = p.occupancy[a][b];
        dens[k] = p.looks > 0.0 ? p.occupancy[a][b] / (p.looks * bin_area) : 0.0;
        temp[k] = p.occupancy[a][b] > 0.0 ? p.kinetic[a][b] / p.occupancy[a][b] : 0.0;
      }
      e.passages[a][b] = pass;
      if (pass < min_passages || !(n > 0.0)) {
        ++e.dropped;
        continue;
      }
      e.mean.density[a][b] = n / (looks * bin_area);
      e.mean.temperature[a][b] = ke / n;
      e.density_error[a][b] = batch_error(dens, block_looks, e.mean.density[a][b]);
      e.temperature_error[a][b] = batch_error(temp, occ, e.mean.temperature[a][b]);
    }
  }
  return e;
}

}  // namespace gran
