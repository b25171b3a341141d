#include "core/analysis/profiles.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace gran {

namespace {

void check(const Profiles& p, const char* what) {
  if (p.density.size() < 2 || p.temperature.size() < 2)
    throw std::invalid_argument(std::string(what) + " profiles: two species needed, got " +
                                std::to_string(p.density.size()));
  for (int mu = 0; mu < 2; ++mu)
    if (p.density[mu].size() != p.z.size() || p.temperature[mu].size() != p.z.size())
      throw std::invalid_argument(std::string(what) + " profiles: species " + std::to_string(mu) +
                                  " has bins unlike z (" + std::to_string(p.z.size()) + ")");
}

double sum_above(const Profiles& p, const std::vector<double>& v, double h) {
  double s = 0.0;
  for (std::size_t k = 0; k < p.z.size(); ++k)
    if (p.z[k] > h) s += v[k];
  return s;
}

// Density-weighted mean T_mu over the bins with lo < z < hi.
double mean_t_between(const Profiles& p, int mu, double lo, double hi) {
  double n = 0.0, nt = 0.0;
  for (std::size_t k = 0; k < p.z.size(); ++k)
    if (p.z[k] > lo && p.z[k] < hi) {
      n += p.density[mu][k];
      nt += p.density[mu][k] * p.temperature[mu][k];
    }
  return n > 0.0 ? nt / n : std::numeric_limits<double>::quiet_NaN();
}

double mean_t_above(const Profiles& p, int mu, double h) {
  return mean_t_between(p, mu, h, std::numeric_limits<double>::infinity());
}

}  // namespace

Profiles mean_profiles(const std::vector<const Profiles*>& list) {
  Profiles out;
  int used = 0;
  for (const Profiles* p : list) {
    if (p == nullptr || p->z.empty()) continue;
    if (out.z.empty()) {
      out.z = p->z;
      out.density.assign(p->density.size(), std::vector<double>(p->z.size(), 0.0));
      out.temperature = out.density;
    }
    if (p->z.size() != out.z.size() || p->density.size() != out.density.size()) continue;
    ++used;
    for (std::size_t mu = 0; mu < out.density.size(); ++mu) {
      for (std::size_t b = 0; b < out.z.size(); ++b) {
        out.density[mu][b] += p->density[mu][b];
        out.temperature[mu][b] += p->density[mu][b] * p->temperature[mu][b];
      }
    }
  }
  for (std::size_t mu = 0; mu < out.density.size(); ++mu) {
    for (std::size_t b = 0; b < out.z.size(); ++b) {
      const double sum = out.density[mu][b];
      out.temperature[mu][b] = sum > 0.0 ? out.temperature[mu][b] / sum : 0.0;
      out.density[mu][b] = used > 0 ? sum / used : 0.0;
    }
  }
  return out;
}

bool ProfileClaims::reference_lower_high_up() const {
  if (density_ratio_above.size() < 2 || temperature_ratio_above.size() < 2) return false;
  for (int mu = 0; mu < 2; ++mu) {
    if (!(density_ratio_above[mu] > 1.0) || !(temperature_ratio_above[mu] > 1.0)) return false;
  }
  return true;
}

ProfileClaims profile_claims(const Profiles& full, const Profiles* ref, double h) {
  check(full, "full");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ProfileClaims c;
  const std::size_t B = full.z.size();
  // Temperatures where both species are present.
  bool seen_heavy_hotter = false, first = true;
  c.temperature_crossover_z = nan;
  for (std::size_t k = 0; k < B; ++k) {
    if (!(full.density[0][k] > 0.0 && full.density[1][k] > 0.0)) continue;
    const double t0 = full.temperature[0][k], t1 = full.temperature[1][k];
    if (first) {
      c.heavy_hotter_at_base = t1 > t0;
      first = false;
    }
    if (t1 > t0) seen_heavy_hotter = true;
    if (seen_heavy_hotter && t0 > t1 && std::isnan(c.temperature_crossover_z))
      c.temperature_crossover_z = full.z[k];
  }
  for (int mu = 0; mu < 2; ++mu) {
    std::size_t best = 0;
    for (std::size_t k = 1; k < B; ++k)
      if (full.density[mu][k] > full.density[mu][best]) best = k;
    c.density_peak_z.push_back(B ? full.z[best] : nan);
    // ln T against z above h.
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int n = 0;
    for (std::size_t k = 0; k < B; ++k) {
      if (!(full.z[k] > h && full.density[mu][k] > 0.0 && full.temperature[mu][k] > 0.0)) continue;
      const double x = full.z[k], y = std::log(full.temperature[mu][k]);
      sx += x;
      sy += y;
      sxx += x * x;
      sxy += x * y;
      ++n;
    }
    const double slope = n >= 3 ? (n * sxy - sx * sy) / (n * sxx - sx * sx) : nan;
    c.decay_length.push_back(n >= 3 ? -1.0 / slope : nan);
    c.temperature_base.push_back(
        mean_t_between(full, mu, -std::numeric_limits<double>::infinity(), h / 2));
    c.temperature_above.push_back(mean_t_above(full, mu, h));
  }
  const double n0 = sum_above(full, full.density[0], h), n1 = sum_above(full, full.density[1], h);
  c.light_fraction_above = n0 + n1 > 0.0 ? n0 / (n0 + n1) : nan;
  if (ref) {
    check(*ref, "reference");
    if (ref->z.size() != B)
      throw std::invalid_argument("reference profiles: " + std::to_string(ref->z.size()) +
                                  " bins, the full ones have " + std::to_string(B));
    for (std::size_t k = 0; k < B; ++k)
      if (std::fabs(ref->z[k] - full.z[k]) > 1e-9 * (1.0 + std::fabs(full.z[k])))
        throw std::invalid_argument("reference profiles: bin " + std::to_string(k) +
                                    " is centred at " + std::to_string(ref->z[k]) + ", not " +
                                    std::to_string(full.z[k]));
    for (int mu = 0; mu < 2; ++mu) {
      const double nr = sum_above(*ref, ref->density[mu], h);
      c.density_ratio_above.push_back(nr > 0.0 ? sum_above(full, full.density[mu], h) / nr : nan);
      c.temperature_ratio_above.push_back(mean_t_above(full, mu, h) / mean_t_above(*ref, mu, h));
    }
  }
  return c;
}

}  // namespace gran
