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

// A bin of species mu that holds numbers (not dropped).
bool kept(const Profiles& p, int mu, std::size_t k) {
  return std::isfinite(p.density[mu][k]) && std::isfinite(p.temperature[mu][k]);
}

// Sum of n_mu over the bins above h kept in p (and in `also`, when given).
double sum_above(const Profiles& p, int mu, double h, const Profiles* also = nullptr) {
  double s = 0.0;
  for (std::size_t k = 0; k < p.z.size(); ++k)
    if (p.z[k] > h && kept(p, mu, k) && (!also || kept(*also, mu, k))) s += p.density[mu][k];
  return s;
}

// Density-weighted mean T_mu over the kept bins with lo < z < hi (and kept
// in `also`, when given).
double mean_t_between(const Profiles& p, int mu, double lo, double hi,
                      const Profiles* also = nullptr) {
  double n = 0.0, nt = 0.0;
  for (std::size_t k = 0; k < p.z.size(); ++k)
    if (p.z[k] > lo && p.z[k] < hi && kept(p, mu, k) && (!also || kept(*also, mu, k))) {
      n += p.density[mu][k];
      nt += p.density[mu][k] * p.temperature[mu][k];
    }
  return n > 0.0 ? nt / n : std::numeric_limits<double>::quiet_NaN();
}

double mean_t_above(const Profiles& p, int mu, double h, const Profiles* also = nullptr) {
  return mean_t_between(p, mu, h, std::numeric_limits<double>::infinity(), also);
}

}  // namespace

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
    if (!(kept(full, 0, k) && kept(full, 1, k))) continue;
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
    long best = -1;
    for (std::size_t k = 0; k < B; ++k)
      if (kept(full, mu, k) && (best < 0 || full.density[mu][k] > full.density[mu][best]))
        best = static_cast<long>(k);
    c.density_peak_z.push_back(best >= 0 ? full.z[best] : nan);
    // ln T against z above h: least squares, with the slope's standard error.
    std::vector<double> xs, ys;
    for (std::size_t k = 0; k < B; ++k) {
      if (!(full.z[k] > h && kept(full, mu, k) && full.density[mu][k] > 0.0 &&
            full.temperature[mu][k] > 0.0))
        continue;
      xs.push_back(full.z[k]);
      ys.push_back(std::log(full.temperature[mu][k]));
    }
    const double n = static_cast<double>(xs.size());
    double slope = nan, slope_error = nan;
    if (xs.size() >= 3) {
      double mx = 0, my = 0;
      for (std::size_t i = 0; i < xs.size(); ++i) mx += xs[i] / n, my += ys[i] / n;
      double sxx = 0, sxy = 0;
      for (std::size_t i = 0; i < xs.size(); ++i) {
        sxx += (xs[i] - mx) * (xs[i] - mx);
        sxy += (xs[i] - mx) * (ys[i] - my);
      }
      slope = sxy / sxx;
      if (xs.size() >= 4) {
        double rss = 0;
        for (std::size_t i = 0; i < xs.size(); ++i) {
          const double e = ys[i] - my - slope * (xs[i] - mx);
          rss += e * e;
        }
        slope_error = std::sqrt(rss / (n - 2.0) / sxx);
      }
    }
    c.log_slope.push_back(slope);
    c.log_slope_error.push_back(slope_error);
    c.decay_length.push_back(std::isfinite(slope) ? -1.0 / slope : nan);
    c.temperature_base.push_back(
        mean_t_between(full, mu, -std::numeric_limits<double>::infinity(), h / 2));
    c.temperature_above.push_back(mean_t_above(full, mu, h));
  }
  const double n0 = sum_above(full, 0, h), n1 = sum_above(full, 1, h);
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
      const double nr = sum_above(*ref, mu, h, &full);
      c.density_ratio_above.push_back(nr > 0.0 ? sum_above(full, mu, h, ref) / nr : nan);
      c.temperature_ratio_above.push_back(mean_t_above(full, mu, h, ref) /
                                          mean_t_above(*ref, mu, h, &full));
    }
  }
  return c;
}

}  // namespace gran
