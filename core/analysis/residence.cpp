#include "core/analysis/residence.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/analysis/chi_square.h"
#include "core/util/task.h"

namespace gran {

const char* to_string(Side side) {
  switch (side) {
    case Side::kUndecided: return "undecided";
    case Side::kLeft: return "left";
    case Side::kRight: return "right";
  }
  return "?";
}

const char* to_string(Censoring censoring) {
  switch (censoring) {
    case Censoring::kLastRightCensored: return "last_right_censored";
    case Censoring::kDropCensored: return "drop_censored";
  }
  return "?";
}

HardenedSignal harden(const std::vector<double>& t, const std::vector<double>& f,
                      double threshold) {
  if (!(threshold > 0.5 && threshold <= 1.0))
    throw std::invalid_argument("threshold = " + std::to_string(threshold) +
                                ": must be in (0.5, 1]");
  if (t.size() != f.size())
    throw std::invalid_argument("harden: " + std::to_string(t.size()) + " times but " +
                                std::to_string(f.size()) + " fractions");
  HardenedSignal h;
  h.t = t;
  h.instant.resize(t.size());
  h.state.resize(t.size());
  h.first_decided = t.size();
  Side held = Side::kUndecided;
  // The comparison carries a tolerance of a few ulps so that f = 24/30 counts
  // as "at least 0.8" although 24.0/30.0 < 0.8 in floating point.
  const double eps = 1e-12;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if ((i & 0xFFFF) == 0) task_checkpoint(static_cast<double>(i) / t.size());
    if (!(f[i] >= 0.0 && f[i] <= 1.0))
      throw std::invalid_argument("harden: fraction at sample " + std::to_string(i) + " = " +
                                  std::to_string(f[i]) + ", must be in [0, 1]");
    Side s = Side::kUndecided;
    if (f[i] >= threshold - eps) s = Side::kLeft;
    if (1.0 - f[i] >= threshold - eps) s = Side::kRight;
    h.instant[i] = s;
    if (s != Side::kUndecided) {
      if (held == Side::kUndecided) h.first_decided = i;
      held = s;
    }
    h.state[i] = held;
  }
  return h;
}

HardenedSignal harden(const OccupationSeries& series, int mu, double threshold, bool use_cycles,
                      double discard) {
  if (series.compartments != 2)
    throw std::invalid_argument("harden: the series has " + std::to_string(series.compartments) +
                                " compartments; the hardened signal needs 2");
  if (!(discard >= 0.0 && discard < 1.0))
    throw std::invalid_argument("harden: discard = " + std::to_string(discard) +
                                ": must be in [0, 1)");
  std::vector<double> t = series_clock(series, use_cycles);
  std::vector<double> f = left_fraction(series, mu);
  const auto skip =
      static_cast<std::ptrdiff_t>(std::floor(discard * static_cast<double>(t.size())));
  t.erase(t.begin(), t.begin() + skip);
  f.erase(f.begin(), f.begin() + skip);
  return harden(t, f, threshold);
}

std::vector<double> hardened_values(const HardenedSignal& h, double high, double low) {
  std::vector<double> v;
  for (std::size_t i = h.first_decided; i < h.state.size(); ++i)
    v.push_back(h.state[i] == Side::kLeft ? high : low);
  return v;
}

std::vector<ResidenceInterval> residence_intervals(const HardenedSignal& h) {
  std::vector<ResidenceInterval> out;
  const std::size_t n = h.state.size();
  if (h.first_decided >= n) return out;
  ResidenceInterval cur;
  cur.start = h.t[h.first_decided];
  cur.side = h.state[h.first_decided];
  cur.censored_start = true;
  for (std::size_t i = h.first_decided + 1; i < n; ++i) {
    if (h.state[i] != cur.side) {
      cur.end = h.t[i];
      out.push_back(cur);
      cur = ResidenceInterval{};
      cur.start = h.t[i];
      cur.side = h.state[i];
    }
  }
  cur.end = h.t[n - 1];
  cur.censored_end = true;
  out.push_back(cur);
  return out;
}

std::vector<double> complete_times(const std::vector<ResidenceInterval>& intervals) {
  std::vector<double> times;
  for (const ResidenceInterval& r : intervals)
    if (!r.censored_start && !r.censored_end) times.push_back(r.duration());
  return times;
}

ExponentialFit fit_exponential(const std::vector<ResidenceInterval>& intervals, double confidence,
                               Censoring censoring) {
  if (!(confidence > 0.0 && confidence < 1.0))
    throw std::invalid_argument("confidence = " + std::to_string(confidence) +
                                ": must be in (0, 1)");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  ExponentialFit fit;
  fit.censoring = censoring;
  fit.confidence = confidence;
  const std::vector<double> times = complete_times(intervals);
  const int d = static_cast<int>(times.size());
  fit.complete = d;
  double sum = 0.0;
  for (double x : times) sum += x;
  fit.sample_mean = d > 0 ? sum / d : nan;
  if (d >= 2) {
    double ss = 0.0;
    for (double x : times) ss += (x - fit.sample_mean) * (x - fit.sample_mean);
    fit.cv = std::sqrt(ss / (d - 1)) / fit.sample_mean;
  } else {
    fit.cv = nan;
  }
  double exposure = sum;
  if (censoring == Censoring::kLastRightCensored) {
    // The last interval counts when it follows a switch (it is not the first).
    if (intervals.size() >= 2 && intervals.back().censored_end)
      exposure += intervals.back().duration();
  }
  fit.exposure = exposure;
  const double a = 1.0 - confidence;
  fit.mean = d > 0 ? exposure / d : nan;
  fit.std_error = d > 0 ? fit.mean / std::sqrt(static_cast<double>(d)) : nan;
  if (censoring == Censoring::kLastRightCensored) {
    fit.ci_lo =
        exposure > 0.0 ? 2.0 * exposure / chi_square_quantile(1.0 - a / 2, 2.0 * d + 2.0) : 0.0;
  } else {
    fit.ci_lo = d > 0 ? 2.0 * exposure / chi_square_quantile(1.0 - a / 2, 2.0 * d) : 0.0;
  }
  fit.ci_hi = d > 0 ? 2.0 * exposure / chi_square_quantile(a / 2, 2.0 * d) : inf;
  return fit;
}

Histogram residence_histogram(const std::vector<double>& times, int bins, double hi) {
  if (bins < 1) throw std::invalid_argument("bins = " + std::to_string(bins) + ": must be >= 1");
  Histogram h;
  h.lo = 0.0;
  h.hi = hi;
  if (!(hi > 0.0)) {
    h.hi = 0.0;
    double least = INFINITY;
    for (double x : times) {
      h.hi = std::max(h.hi, x);
      least = std::min(least, x);
    }
    if (!(h.hi > 0.0)) h.hi = 1.0;
    const double spread = h.hi - least;
    if (bins >= 4 && times.size() >= 2 && spread < 0.25 * h.hi) {
      // Nearly equal times: bins - 3 bin widths across [least, largest] (a
      // width of at least 1e-6 of the largest, for times that are all
      // equal), starting in the middle of the second bin, so that the least
      // and the largest sit half a bin from the edges of bins 1 and
      // bins - 2 whatever the rounding.
      const double w = std::max(spread, 1e-6 * h.hi) / (bins - 3);
      h.lo = std::max(0.0, least - 1.5 * w);
      h.hi = h.lo + bins * w;
      hi = h.hi;  // the largest time is inside: count it like the others
    }
  }
  h.counts.assign(bins, 0.0);
  const double w = (h.hi - h.lo) / bins;
  for (double x : times) {
    if (x < h.lo || x > h.hi || (x == h.hi && hi > 0.0)) continue;
    const int k = std::min(bins - 1, static_cast<int>((x - h.lo) / w));
    h.counts[k] += 1.0;
  }
  return h;
}

std::vector<double> exponential_expected_counts(const Histogram& hist, double n, double mean) {
  std::vector<double> e(hist.counts.size());
  const double w = (hist.hi - hist.lo) / static_cast<double>(e.size());
  for (std::size_t k = 0; k < e.size(); ++k) {
    const double a = hist.lo + k * w;
    e[k] = n * (std::exp(-a / mean) - std::exp(-(a + w) / mean));
  }
  return e;
}

}  // namespace gran
