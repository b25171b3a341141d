// The results the paper prints, once, each with the figure or the passage
// that prints it (Costantini, Paolotti, Cattuto, Marini Bettolo Marconi,
// Physica A 347, 411 (2005); labels of its LaTeX source). A figure's
// parameters are its preset's (presets/*.json, from the caption); these are
// what the paper measured, which the scorecard, the claims, the reports and
// the plots compare with. A number here is never typed again elsewhere: text
// that quotes one is built from it (paper_*_text below).
#pragma once

#include <array>
#include <string>

#include "core/analysis/velocity_fit.h"

namespace gran {

/// figpdv and the text above it (Sec. 4): the velocity distributions of
/// distribu's run.
struct PaperVelocities {
  /// figpdv's caption: v_x^rms [full, empty][light, heavy], cm/s.
  double rms[2][2] = {{38.29, 22.12}, {59.44, 32.40}};
  /// The text's fits f(u) = A / (e^{beta u^lambda} + e^{-beta u^lambda}):
  /// A_f, beta_f, lambda_f for both species in the full compartment ...
  VelocityLaw full_both{0.9, 1.38, 1.14};
  /// ... and A_e, beta_e, lambda_e of species 1 and 2 in the empty one.
  VelocityLaw empty[2] = {{0.8, 1.1, 1.35}, {1.03, 1.6, 0.98}};
  /// The four v_x^rms in the calibration's order (core/analysis/calibration.h):
  /// full light, full heavy, empty light, empty heavy.
  std::array<double, 4> speeds() const { return {rms[0][0], rms[0][1], rms[1][0], rms[1][1]}; }
};

/// distribu, Sec. 4 ("The average residence time is about 6 10^3 T and the
/// distribution ... exponential"): in driving periods.
inline constexpr double kPaperMeanResidenceCycles = 6000.0;

/// "6e3": the mean residence time as the text writes it (another value in
/// the same form, e.g. a rule's).
std::string paper_residence_text(double cycles = kPaperMeanResidenceCycles);
/// "A 0.9, beta 1.38, lambda 1.14".
std::string paper_law_text(const VelocityLaw& law);

}  // namespace gran
