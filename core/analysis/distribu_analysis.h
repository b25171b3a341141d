// The measurements the paper makes on its long `distribu` run (Section V:
// figresidence, figpdv, figprofili, figdeltaE), as typed results of pure
// functions. Each takes what one run or several pooled runs (seeds) produced:
// residence intervals (core/analysis/residence.h), the full/empty record
// (core/analysis/full_empty.h), profiles and the centre-of-mass histogram
// (core/edmd/observables.h). gransim reproduce writes them out; the drive study's
// scorecard (core/analysis/scorecard.h) judges them.
#pragma once

#include <string>
#include <vector>

#include "core/analysis/full_empty.h"
#include "core/analysis/krouskop_talbot.h"
#include "core/edmd/observables.h"
#include "core/analysis/profiles.h"
#include "core/analysis/residence.h"
#include "core/analysis/velocity_fit.h"

namespace gran {

// ----------------------------------------------------------- residence

/// Residence times pooled over runs. Each run contributes its complete
/// intervals and its exposure in the sense of fit_exponential's
/// kLastRightCensored (from its first switch to its end), so the pooled
/// maximum-likelihood mean is sum(S_i)/sum(d_i) with the exact (Garwood)
/// interval of core/analysis/residence.h.
///
/// Exponential goodness of fit: the complete times in k equiprobable bins of
/// Exp(mean), k = min(10, n/5) so that every expected count is at least 5,
/// chi^2 = sum (O - E)^2/E on k - 2 degrees of freedom (one fitted
/// parameter); computed when k >= 3 (n >= 15), else NaN.
struct ResidenceStats {
  int runs = 0;
  std::vector<double> times;  ///< complete times of every run, in run order
  ExponentialFit fit;         ///< pooled: complete, exposure, mean, ci, cv, sample_mean
  double median = 0.0;        ///< of the complete times (NaN if none)
  int gof_bins = 0;
  double gof_chi2 = 0.0;  ///< NaN when not computed
  double gof_p = 0.0;     ///< P(chi^2 >= observed) on gof_bins - 2 dof; NaN when not computed
};

ResidenceStats pooled_residence(const std::vector<std::vector<ResidenceInterval>>& runs,
                                double confidence = 0.95);

// ------------------------------------------------------- centre of mass

/// The shape of the centre-of-mass x histogram (distribu panel B): the
/// largest bin left and right of the middle, and the mean of the bins within
/// 1/40 of the range of the middle. Double-peaked when that middle mean is
/// below half the smaller peak.
struct CentreOfMassShape {
  double peak_left = 0.0, peak_right = 0.0, middle = 0.0;
  bool double_peaked = false;
};

/// Throws std::invalid_argument on fewer than 40 bins.
CentreOfMassShape centre_of_mass_shape(const Histogram& com_x);

// ------------------------------------------------------------ velocities

/// One rescaled v_x distribution and its fit to f(u) = A/(e^{beta u^lambda} +
/// e^{-beta u^lambda}) (core/analysis/velocity_fit.h).
struct VelocityStats {
  double v_rms = 0.0;   ///< cm/s, NaN when too few samples
  double samples = 0.0;
  bool fitted = false;
  VelocityFit fit;
  std::string fit_error;  ///< why not fitted
  RescaledDistribution distribution;
};

/// figpdv: per side (kFull, kEmpty) and species, and both species together in
/// the full compartment (the paper's one "full" curve: each rescaled by its own
/// v_rms, then fitted together).
struct VelocityMeasures {
  VelocityStats side[2][2];  ///< [side][species]
  VelocityStats full_both;
};

/// Needs at least `min_samples` tallies per histogram to rescale and fit.
VelocityMeasures velocity_measures(const FullEmptyRecord& record, double min_samples = 100.0);

// -------------------------------------------------------------- profiles
// figprofili's statements: core/analysis/profiles.h (ProfileClaims).

// --------------------------------------------------------- energy balance

/// figdeltaE: dK1 against N~ from the full windows (core/analysis/krouskop_talbot.h),
/// in every reading of eq. f21 and of the weights, the claims judged in
/// `reading` (the default: the reduced mass, per participant). Bins with
/// fewer than `min_windows` windows, and N~ = 0, are left out of the claims.
/// The claim (scorecard item 12): dK1 > 0 in every qualifying bin, and a rank
/// correlation of dK1 with N~ of at most -0.5 over at least 4 bins.
struct EnergyClaims {
  std::vector<KTBin> bins;  ///< every N~ present
  KTReading reading;        ///< of the claims
  int qualifying = 0;       ///< bins used by the claims
  /// Per reading [mu][count]: qualifying bins with dK1 > 0, and the rank
  /// correlation of N~ and dK1 over them (NaN for fewer than 3).
  int positive_by[2][2] = {};
  double spearman_by[2][2] = {};

  int positive(KTReading r) const { return positive_by[int(r.mu)][int(r.count)]; }
  double spearman(KTReading r) const { return spearman_by[int(r.mu)][int(r.count)]; }
  int positive() const { return positive(reading); }
  double spearman() const { return spearman(reading); }
  /// Light grains gain energy: dK1 > 0 in every qualifying bin (at least one).
  bool light_gains() const { return qualifying > 0 && positive() == qualifying; }
  /// The gain grows as N~ falls: rank correlation <= -0.5 over at least 4 bins.
  bool gain_grows_as_light_count_falls() const;
};

EnergyClaims energy_claims(const std::vector<FullCompartmentSample>& windows, double m1, double m2,
                           double r, KTReading reading = {}, int min_windows = 10);

/// Spearman's rank correlation of x and y (ties get their mean rank); NaN
/// for fewer than 3 pairs or a constant series.
double spearman_correlation(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace gran
