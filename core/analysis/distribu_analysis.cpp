#include "core/analysis/distribu_analysis.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "core/analysis/chi_square.h"
#include "core/util/task.h"

namespace gran {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Ranks 1..n of v, ties given their mean rank.
std::vector<double> ranks(const std::vector<double>& v) {
  std::vector<std::size_t> idx(v.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (std::size_t i = 0; i < idx.size();) {
    std::size_t j = i;
    while (j + 1 < idx.size() && v[idx[j + 1]] == v[idx[i]]) ++j;
    const double mean_rank = 0.5 * static_cast<double>(i + j) + 1.0;
    for (std::size_t k = i; k <= j; ++k) r[idx[k]] = mean_rank;
    i = j + 1;
  }
  return r;
}

}  // namespace

ResidenceStats pooled_residence(const std::vector<std::vector<ResidenceInterval>>& runs,
                                double confidence) {
  if (!(confidence > 0.0 && confidence < 1.0)) {
    throw std::invalid_argument("pooled_residence: confidence must lie in (0, 1)");
  }
  ResidenceStats out;
  out.runs = static_cast<int>(runs.size());
  double exposure = 0.0;
  int complete = 0;
  for (const std::vector<ResidenceInterval>& iv : runs) {
    const ExponentialFit f = fit_exponential(iv, confidence);
    exposure += f.exposure;
    complete += f.complete;
    const std::vector<double> t = complete_times(iv);
    out.times.insert(out.times.end(), t.begin(), t.end());
  }
  ExponentialFit& fit = out.fit;
  fit.confidence = confidence;
  fit.complete = complete;
  fit.exposure = exposure;
  const double a = 1.0 - confidence;
  if (complete > 0) {
    fit.mean = exposure / complete;
    fit.std_error = fit.mean / std::sqrt(static_cast<double>(complete));
    fit.ci_lo = 2.0 * exposure / chi_square_quantile(1.0 - a / 2.0, 2.0 * complete + 2.0);
    fit.ci_hi = 2.0 * exposure / chi_square_quantile(a / 2.0, 2.0 * complete);
  } else {
    fit.mean = fit.std_error = kNaN;
    fit.ci_lo = 0.0;
    fit.ci_hi = std::numeric_limits<double>::infinity();
  }
  const std::vector<double>& t = out.times;
  const double n = static_cast<double>(t.size());
  if (!t.empty()) {
    fit.sample_mean = std::accumulate(t.begin(), t.end(), 0.0) / n;
    std::vector<double> s = t;
    std::sort(s.begin(), s.end());
    out.median = s.size() % 2 ? s[s.size() / 2] : 0.5 * (s[s.size() / 2 - 1] + s[s.size() / 2]);
  } else {
    fit.sample_mean = out.median = kNaN;
  }
  if (t.size() >= 2) {
    double v = 0.0;
    for (double x : t) v += (x - fit.sample_mean) * (x - fit.sample_mean);
    fit.cv = std::sqrt(v / (n - 1.0)) / fit.sample_mean;
  } else {
    fit.cv = kNaN;
  }
  out.gof_bins = std::min(10, static_cast<int>(t.size() / 5));
  out.gof_chi2 = out.gof_p = kNaN;
  if (out.gof_bins >= 3 && std::isfinite(fit.mean) && fit.mean > 0.0) {
    const int k = out.gof_bins;
    std::vector<double> observed(k, 0.0);
    for (double x : t) {
      // Equiprobable bins of Exp(mean): bin j holds F(x) in [j/k, (j+1)/k).
      const double F = 1.0 - std::exp(-x / fit.mean);
      const int j = std::min(k - 1, static_cast<int>(F * k));
      observed[j] += 1.0;
    }
    const double expected = n / k;
    double chi2 = 0.0;
    for (double o : observed) chi2 += (o - expected) * (o - expected) / expected;
    out.gof_chi2 = chi2;
    out.gof_p = 1.0 - chi_square_cdf(chi2, k - 2.0);
  } else {
    out.gof_bins = 0;
  }
  return out;
}

CentreOfMassShape centre_of_mass_shape(const Histogram& h) {
  const std::size_t m = h.counts.size();
  if (m < 40) throw std::invalid_argument("centre_of_mass_shape: needs at least 40 bins");
  CentreOfMassShape s;
  for (std::size_t i = 0; i < m; ++i) {
    double& peak = i < m / 2 ? s.peak_left : s.peak_right;
    peak = std::max(peak, h.counts[i]);
  }
  const std::size_t half_band = m / 40;
  double mid = 0.0;
  for (std::size_t i = m / 2 - half_band; i < m / 2 + half_band; ++i) mid += h.counts[i];
  s.middle = mid / static_cast<double>(2 * half_band);
  s.double_peaked = s.middle < 0.5 * std::min(s.peak_left, s.peak_right);
  return s;
}

namespace {

VelocityStats velocity_stats(const Histogram& h, double min_samples) {
  VelocityStats v;
  double n = h.underflow + h.overflow;
  for (double c : h.counts) n += c;
  v.samples = n;
  v.v_rms = kNaN;
  if (h.counts.empty() || n < min_samples) {
    v.fit_error = "too few samples (" + std::to_string(static_cast<long long>(n)) + ")";
    return v;
  }
  v.distribution = rescale_histogram(h, h.underflow + h.overflow);
  v.v_rms = v.distribution.v_rms;
  try {
    v.fit = fit_velocity_law(v.distribution);
    v.fitted = true;
  } catch (const TaskStopped&) {
    throw;  // a cancelled or late task is not a fit that failed
  } catch (const std::exception& e) {
    v.fit_error = e.what();
  }
  return v;
}

}  // namespace

VelocityMeasures velocity_measures(const FullEmptyRecord& record, double min_samples) {
  VelocityMeasures m;
  for (int side = 0; side < 2; ++side) {
    for (int mu = 0; mu < 2; ++mu) m.side[side][mu] = velocity_stats(record.vx[side][mu], min_samples);
  }
  const VelocityStats& a = m.side[kFull][0];
  const VelocityStats& b = m.side[kFull][1];
  m.full_both.v_rms = kNaN;
  m.full_both.samples = a.samples + b.samples;
  if (!std::isfinite(a.v_rms) || !std::isfinite(b.v_rms)) {
    m.full_both.fit_error = "a species of the full compartment has too few samples";
    return m;
  }
  // Both species, each in its own rescaled variable: the bins side by side.
  RescaledDistribution both = a.distribution;
  const RescaledDistribution& d = b.distribution;
  both.u.insert(both.u.end(), d.u.begin(), d.u.end());
  both.counts.insert(both.counts.end(), d.counts.begin(), d.counts.end());
  both.density.insert(both.density.end(), d.density.begin(), d.density.end());
  both.error.insert(both.error.end(), d.error.begin(), d.error.end());
  both.samples = a.distribution.samples + d.samples;
  both.v_rms = kNaN;
  m.full_both.distribution = both;
  try {
    m.full_both.fit = fit_velocity_law(both);
    m.full_both.fitted = true;
  } catch (const TaskStopped&) {
    throw;
  } catch (const std::exception& e) {
    m.full_both.fit_error = e.what();
  }
  return m;
}

double spearman_correlation(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size()) throw std::invalid_argument("spearman_correlation: sizes differ");
  if (x.size() < 3) return kNaN;
  const std::vector<double> rx = ranks(x), ry = ranks(y);
  const double n = static_cast<double>(x.size());
  const double mx = std::accumulate(rx.begin(), rx.end(), 0.0) / n;
  const double my = std::accumulate(ry.begin(), ry.end(), 0.0) / n;
  double sxy = 0.0, sxx = 0.0, syy = 0.0;
  for (std::size_t i = 0; i < rx.size(); ++i) {
    sxy += (rx[i] - mx) * (ry[i] - my);
    sxx += (rx[i] - mx) * (rx[i] - mx);
    syy += (ry[i] - my) * (ry[i] - my);
  }
  if (!(sxx > 0.0) || !(syy > 0.0)) return kNaN;
  return sxy / std::sqrt(sxx * syy);
}

bool EnergyClaims::gain_grows_as_light_count_falls() const {
  return qualifying >= 4 && spearman() <= -0.5;
}

EnergyClaims energy_claims(const std::vector<FullCompartmentSample>& windows, double m1, double m2,
                           double r, KTReading reading, int min_windows) {
  EnergyClaims c;
  c.reading = reading;
  for (auto& row : c.spearman_by) row[0] = row[1] = kNaN;
  if (windows.empty()) return c;
  c.bins = bin_by_light_count(windows, m1, m2, r);
  std::vector<const KTBin*> used;
  for (const KTBin& b : c.bins) {
    // dK1 is finite in every reading or in none (it needs a light temperature).
    if (b.light <= 0 || b.samples < min_windows || !std::isfinite(b.balance().dK1)) continue;
    used.push_back(&b);
  }
  c.qualifying = static_cast<int>(used.size());
  for (int mu = 0; mu < 2; ++mu) {
    for (int count = 0; count < 2; ++count) {
      std::vector<double> n_light, dk1;
      for (const KTBin* b : used) {
        const double d = b->readings[mu][count].dK1;
        if (d > 0.0) ++c.positive_by[mu][count];
        n_light.push_back(b->light);
        dk1.push_back(d);
      }
      c.spearman_by[mu][count] = spearman_correlation(n_light, dk1);
    }
  }
  return c;
}

}  // namespace gran
