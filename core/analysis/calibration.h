// The calibration of a drive's one free number, drive.scale, to the paper's
// printed numbers: figpdv's four v_x^rms (full and empty compartment, light
// and heavy grains; Section V). The printed numbers calibrate; the paper's
// claims then validate on other seeds (server/cli/reproduce/fidelity_study.h).
//
// Least squares of the log ratios: the scale s* minimises
//   J(s) = sum_k (ln v_k(s) - ln p_k)^2
// over the measured points (s_i, v_k(s_i)). Near its minimum each v_k is a
// power law of s to a good approximation (a hotter gas for a stronger base),
// so around the point of least J the fit takes the points within a factor
// `span` of its scale (at least three), fits ln v_k = a_k + b_k ln s to each
// by least squares, and minimises J on those lines:
//   ln s* = -sum_k b_k (a_k - ln p_k) / sum_k b_k^2.
// Exact when the speeds are power laws; the caller then runs s* itself and
// reports the residuals measured there, not the ones of the lines.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace gran {

/// One measured scale: the four speeds in a fixed order (the paper's).
struct CalibrationPoint {
  double scale = 0.0;
  std::array<double, 4> v{};  ///< > 0 (a point with a speed that is not is skipped)
};

struct CalibrationFit {
  double scale = 0.0;     ///< s*, NaN when not found (see why)
  bool bracketed = false;  ///< the point of least J has measured points on both sides
  int points_used = 0;
  std::string why;  ///< empty when scale is finite
};

/// J(s) of a point against `paper` (> 0 each).
double calibration_cost(const CalibrationPoint& p, const std::array<double, 4>& paper);

/// The fit above. Throws std::invalid_argument unless span > 1 and the
/// paper's numbers are > 0.
CalibrationFit fit_calibration(const std::vector<CalibrationPoint>& points,
                               const std::array<double, 4>& paper, double span = 1.5);

}  // namespace gran
