#include "core/analysis/regime.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "core/analysis/residence.h"
#include "core/analysis/spectrum.h"

namespace gran {

const char* to_string(RegimeLabel regime) {
  switch (regime) {
    case RegimeLabel::kSymmetric: return "symmetric";
    case RegimeLabel::kBistable: return "bistable";
    case RegimeLabel::kAsymmetric: return "asymmetric";
    case RegimeLabel::kOscillating: return "oscillating";
  }
  return "?";
}

double margin_confidence(double margin) {
  if (std::isinf(margin)) return 1.0;
  const double m2 = margin * margin;
  return m2 / (1.0 + m2);
}

namespace {

std::string format(const char* fmt, double a, double b = 0.0, double c = 0.0, double d = 0.0,
                   double e = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b, c, d, e);
  return buf;
}

// Safe ratio for margins: big/small with small == 0 giving +inf.
double ratio(double big, double small) {
  if (small <= 0.0) return std::numeric_limits<double>::infinity();
  return big / small;
}

// rho of the header: the largest 3-bin running mean of the Welch PSD of x
// (segments of L samples) over the bins k >= 5, over the mean of bins 1..3.
// 0 when L < 16. `freq` receives the frequency of the maximum.
double peak_ratio(const std::vector<double>& x, double dt, std::size_t L, double& freq) {
  freq = 0.0;
  if (L < 16) return 0.0;
  WelchOptions w;
  w.segment = L;
  const Spectrum sp = welch_psd(x, dt, w);
  // The low-frequency plateau is the largest value of any Lorentzian (plus a
  // white floor) that matches the spectrum at the lowest frequencies. The
  // peak is sought on the 3-bin running mean (a Hann-windowed line spans
  // about 3 bins), which tames the noise of single bins.
  const double a = (sp.psd[1] + sp.psd[2] + sp.psd[3]) / 3.0;
  double best = 0.0;
  for (std::size_t k = 5; k + 1 < sp.psd.size(); ++k) {
    const double p = (sp.psd[k - 1] + sp.psd[k] + sp.psd[k + 1]) / 3.0;
    const double q = a > 0.0 ? p / a : std::numeric_limits<double>::infinity();
    if (q > best) {
      best = q;
      freq = sp.f[k];
    }
  }
  return best;
}

}  // namespace

SeriesRegime classify_regime(const std::vector<double>& t_all, const std::vector<double>& f_all,
                             const SeriesRegimeOptions& o) {
  if (!(o.discard >= 0.0 && o.discard < 1.0))
    throw std::invalid_argument("discard = " + std::to_string(o.discard) + ": must be in [0, 1)");
  if (o.segments < 1)
    throw std::invalid_argument("segments = " + std::to_string(o.segments) + ": must be >= 1");
  if (o.regular_min_times < 2)
    throw std::invalid_argument("regular_min_times = " + std::to_string(o.regular_min_times) +
                                ": must be >= 2");
  if (!(o.peak_ratio_whole_min > 1.0))
    throw std::invalid_argument("peak_ratio_whole_min = " + std::to_string(o.peak_ratio_whole_min) +
                                ": must be > 1");
  if (!(o.peak_ratio_min > 1.0))
    throw std::invalid_argument("peak_ratio_min = " + std::to_string(o.peak_ratio_min) +
                                ": must be > 1");
  if (!(o.decided_min > 0.0 && o.decided_min <= 1.0))
    throw std::invalid_argument("decided_min = " + std::to_string(o.decided_min) +
                                ": must be in (0, 1]");
  if (!(o.amplitude_min >= 0.0) || !(o.mean_min >= 0.0))
    throw std::invalid_argument("amplitude_min and mean_min must be >= 0");
  if (t_all.size() != f_all.size())
    throw std::invalid_argument("regime: " + std::to_string(t_all.size()) + " times but " +
                                std::to_string(f_all.size()) + " fractions");
  const std::size_t skip = static_cast<std::size_t>(std::floor(o.discard * t_all.size()));
  const std::vector<double> t(t_all.begin() + skip, t_all.end());
  const std::vector<double> f(f_all.begin() + skip, f_all.end());
  const std::size_t n = t.size();
  if (n < 32)
    throw std::invalid_argument("regime: " + std::to_string(n) +
                                " samples after the discard, at least 32 are needed");

  SeriesRegime r;
  r.samples = n;
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = 2.0 * f[i] - 1.0;
  double m = 0.0;
  for (double v : x) m += v;
  m /= n;
  double ss = 0.0;
  for (double v : x) ss += (v - m) * (v - m);
  const double s = std::sqrt(ss / n);
  r.mean = m;
  r.std_dev = s;

  const HardenedSignal h = harden(t, f, o.threshold);
  std::size_t decided = 0;
  for (Side side : h.instant) decided += side != Side::kUndecided;
  r.decided_fraction = static_cast<double>(decided) / n;
  const std::vector<ResidenceInterval> iv = residence_intervals(h);
  r.residence_cv = std::numeric_limits<double>::quiet_NaN();
  r.switches = iv.empty() ? 0 : static_cast<int>(iv.size()) - 1;
  r.residence_mean =
      r.switches >= 1 ? fit_exponential(iv).mean : std::numeric_limits<double>::quiet_NaN();

  // Rule 1: a spectral peak well above the Lorentzian of the same level, in
  // the Welch spectrum or, for series holding few periods, the periodogram of
  // the whole analysed stretch (noisier: a far higher bar).
  const double dt = uniform_step(t);
  double f_seg = 0.0, f_whole = 0.0;
  r.peak_ratio = s > 0.0 ? peak_ratio(x, dt, n / static_cast<std::size_t>(o.segments), f_seg) : 0.0;
  r.peak_ratio_whole = s > 0.0 && o.segments > 1 ? peak_ratio(x, dt, n, f_whole) : r.peak_ratio;
  if (o.segments == 1) f_whole = f_seg;
  const double m_seg = r.peak_ratio / o.peak_ratio_min;
  const double m_whole = r.peak_ratio_whole / o.peak_ratio_whole_min;
  r.peak_frequency = m_whole > m_seg ? f_whole : f_seg;
  if (s >= o.amplitude_min && (m_seg >= 1.0 || m_whole >= 1.0)) {
    r.regime = RegimeLabel::kOscillating;
    r.confidence = std::min(margin_confidence(ratio(s, o.amplitude_min)),
                            margin_confidence(std::max(m_seg, m_whole)));
    r.reason =
        format("spectral peak %.3g times the low-frequency plateau at f = %.4g (std of x %.3g)",
               m_whole > m_seg ? r.peak_ratio_whole : r.peak_ratio, r.peak_frequency, s);
    return r;
  }
  const double c_not_osc = margin_confidence(std::min(ratio(1.0, m_seg), ratio(1.0, m_whole)));
  if (r.decided_fraction >= o.decided_min) {
    // Margin of q above decided_min, as the ratio of the distances to 1.
    const double cq = margin_confidence(ratio(1.0 - o.decided_min, 1.0 - r.decided_fraction));
    // Regular switching is periodic: exponential residence times have cv = 1,
    // those of a limit cycle cv = 0 (this catches cycles too long for rule 1).
    const std::vector<double> times = complete_times(iv);
    const int d = static_cast<int>(times.size());
    const double cv = d >= 2 ? fit_exponential(iv).cv : std::numeric_limits<double>::quiet_NaN();
    r.residence_cv = cv;
    const bool regular = d >= o.regular_min_times && cv < o.regular_cv_max;
    if (r.switches >= 1 && regular && s >= o.amplitude_min) {
      r.regime = RegimeLabel::kOscillating;
      r.confidence = std::min({cq, margin_confidence(ratio(o.regular_cv_max, cv)),
                               1.0 - std::pow(2.0, -(d - o.regular_min_times + 2))});
      r.reason =
          format("regular switching: %.0f residence times with cv %.3g (exponential: 1)", d, cv);
      return r;
    }
    const double c_not_regular =
        d >= o.regular_min_times ? margin_confidence(ratio(cv, o.regular_cv_max)) : 1.0;
    if (r.switches >= 1) {
      r.regime = RegimeLabel::kBistable;
      const double ck = 1.0 - std::pow(2.0, -r.switches);
      r.confidence = std::min({cq, ck, c_not_osc, c_not_regular});
      r.reason = format(
          "80 %% of the grains on one side %.3g of the time, %.0f switches, no spectral peak "
          "(peak / plateau %.3g)",
          r.decided_fraction, r.switches, r.peak_ratio);
    } else {
      r.regime = RegimeLabel::kAsymmetric;
      r.confidence = std::min(cq, c_not_osc);
      r.reason = format("80 %% of the grains on one side %.3g of the time, no switch (mean x %.3g)",
                        r.decided_fraction, m);
    }
    return r;
  }
  const double am = std::fabs(m);
  if (am >= o.mean_min && am >= 2.0 * s) {
    r.regime = RegimeLabel::kAsymmetric;
    r.confidence = std::min({margin_confidence(ratio(am, o.mean_min)),
                             margin_confidence(ratio(am, 2.0 * s)), c_not_osc});
    r.reason = format("mean x %.3g away from 0 by more than 2 std (std %.3g)", m, s);
    return r;
  }
  r.regime = RegimeLabel::kSymmetric;
  // Margin of |m| below its bound: the larger of mean_min and 2 s.
  const double bound = std::max(o.mean_min, 2.0 * s);
  r.confidence = std::min({margin_confidence(ratio(bound, am)),
                           margin_confidence(ratio(o.decided_min, r.decided_fraction)), c_not_osc});
  r.reason = format(
      "mean x %.3g: within %.3g of 0 (the larger of the floor %.3g and twice the std %.3g); "
      "80 %% of the grains on one side %.3g of the time",
      m, bound, o.mean_min, s, r.decided_fraction);
  return r;
}

SeriesRegime classify_regime(const OccupationSeries& series, int mu,
                             const SeriesRegimeOptions& options, bool use_cycles) {
  if (series.compartments != 2)
    throw std::invalid_argument("regime: the series has " + std::to_string(series.compartments) +
                                " compartments; the regime needs 2");
  if (mu < 0) mu = series.species - 1;
  return classify_regime(series_clock(series, use_cycles), left_fraction(series, mu), options);
}

}  // namespace gran
