#include "core/analysis/calibration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace gran {

namespace {
bool usable(const CalibrationPoint& p) {
  if (!(p.scale > 0.0) || !std::isfinite(p.scale)) return false;
  for (double v : p.v)
    if (!(v > 0.0) || !std::isfinite(v)) return false;
  return true;
}
}  // namespace

double calibration_cost(const CalibrationPoint& p, const std::array<double, 4>& paper) {
  double j = 0.0;
  for (int k = 0; k < 4; ++k) {
    const double d = std::log(p.v[k] / paper[k]);
    j += d * d;
  }
  return j;
}

CalibrationFit fit_calibration(const std::vector<CalibrationPoint>& in,
                               const std::array<double, 4>& paper, double span) {
  if (!(span > 1.0)) throw std::invalid_argument("fit_calibration: span must be > 1");
  for (double p : paper)
    if (!(p > 0.0)) throw std::invalid_argument("fit_calibration: the paper's numbers must be > 0");
  CalibrationFit fit;
  fit.scale = std::numeric_limits<double>::quiet_NaN();
  std::vector<CalibrationPoint> pts;
  for (const CalibrationPoint& p : in)
    if (usable(p)) pts.push_back(p);
  std::sort(pts.begin(), pts.end(),
            [](const CalibrationPoint& a, const CalibrationPoint& b) { return a.scale < b.scale; });
  if (pts.size() < 3) {
    fit.why = "fewer than 3 measured scales";
    return fit;
  }
  std::size_t best = 0;
  for (std::size_t i = 1; i < pts.size(); ++i)
    if (calibration_cost(pts[i], paper) < calibration_cost(pts[best], paper)) best = i;
  fit.bracketed = best > 0 && best + 1 < pts.size();
  // The points within a factor span of the best one, at least its three nearest.
  const double s_best = pts[best].scale;
  std::vector<const CalibrationPoint*> use;
  use.reserve(pts.size());
  for (const CalibrationPoint& p : pts) use.push_back(&p);
  std::sort(use.begin(), use.end(), [&](const CalibrationPoint* a, const CalibrationPoint* b) {
    return std::fabs(std::log(a->scale / s_best)) < std::fabs(std::log(b->scale / s_best));
  });
  std::size_t keep = 3;
  while (keep < use.size() &&
         std::fabs(std::log(use[keep]->scale / s_best)) <= std::log(span) + 1e-12)
    ++keep;
  use.resize(keep);
  fit.points_used = static_cast<int>(use.size());
  const double n = static_cast<double>(use.size());
  double mx = 0.0;
  for (const CalibrationPoint* p : use) mx += std::log(p->scale) / n;
  double sxx = 0.0;
  for (const CalibrationPoint* p : use) sxx += (std::log(p->scale) - mx) * (std::log(p->scale) - mx);
  double num = 0.0, den = 0.0;
  for (int k = 0; k < 4; ++k) {
    double my = 0.0, sxy = 0.0;
    for (const CalibrationPoint* p : use) my += std::log(p->v[k]) / n;
    for (const CalibrationPoint* p : use) sxy += (std::log(p->scale) - mx) * (std::log(p->v[k]) - my);
    const double b = sxy / sxx;
    const double a = my - b * mx;  // ln v_k = a + b ln s
    num += b * (a - std::log(paper[k]));
    den += b * b;
  }
  if (!(den > 0.0)) {
    fit.why = "the speeds do not change with the scale";
    return fit;
  }
  fit.scale = std::exp(-num / den);
  return fit;
}

}  // namespace gran
