// Horizontal velocity distributions rescaled by their rms value, and the fit
// of the paper's law (Section V, figpdv)
//   f(u) = A / (exp(beta |u|^lambda) + exp(-beta |u|^lambda)) = A / (2 cosh(beta |u|^lambda)),
// u = v_x / v_x^rms, v_x^rms = sqrt(<v_x^2>) (not centred: <v_x> = 0 by
// symmetry, and the paper rescales by the "mean squared value").
//
// Rescaled histogram. With n samples (or n counts) and bins of width du in
// u, density_i = counts_i / (n du), so that sum density du = 1 when no sample
// lies outside the range: this is v_rms P(v_x) = f(v_x / v_rms) of figpdv.
// The error of a bin is sqrt(counts_i) / (n du) (Poisson).
//
// Fit. Weighted nonlinear least squares, chi2 = sum_i ((f(u_i) - y_i)/e_i)^2
// over the bins with at least min_count counts (Neyman's chi2: the weights
// come from the data, so bins with few counts are left out rather than given
// huge weights), minimised by Eigen's Levenberg-Marquardt (MINPACK lmder) on
// (ln A, ln beta, ln lambda), which keeps the three positive. Errors: the
// covariance (J^T J)^-1 of the weighted residuals at the minimum, in (A, beta,
// lambda), unscaled (correct when the Poisson errors are the true ones; the
// reduced chi2 is reported to check that).
//
// Jacobian, z = beta |u|^lambda: df/dA = f/A, df/dbeta = -f tanh(z) |u|^lambda,
// df/dlambda = -f tanh(z) z ln|u|.
//
// Note: f normalised to 1 with unit variance fixes A and beta given lambda
// (velocity_law_moments gives int f/A du and int u^2 f/A du), so the three
// fitted parameters are not independent for a perfectly rescaled histogram.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "core/edmd/observables.h"

namespace gran {

struct VelocityLaw {
  double A = 0.9;
  double beta = 1.38;
  double lambda = 1.14;
  double operator()(double u) const;
};

struct RescaledDistribution {
  double v_rms = 0.0;           ///< in the samples' unit
  double samples = 0.0;         ///< n, all samples (also those outside the bins)
  double du = 0.0;              ///< bin width in u
  std::vector<double> u;        ///< bin centres
  std::vector<double> counts;   ///< raw tallies
  std::vector<double> density;  ///< counts / (n du)
  std::vector<double> error;    ///< sqrt(counts) / (n du)
};

/// Rescales raw v_x samples by their rms and bins u on [-u_max, u_max] with
/// `bins` bins. Throws std::invalid_argument on fewer than 2 samples, a
/// non-finite sample, all samples 0, bins < 2 or u_max <= 0.
RescaledDistribution rescale_samples(const std::vector<double>& vx, int bins = 60,
                                     double u_max = 6.0);

/// Rescales a raw histogram of v_x (the engine's Observables::vx): v_rms from
/// the bin centres (no Sheppard correction: its relative effect on v_rms^2 is
/// w^2/(12 v_rms^2) for bins of width w), bins kept as given, in u. `outside`
/// counts samples beyond [lo, hi): they enter n (the normalisation), not v_rms.
RescaledDistribution rescale_histogram(const Histogram& vx, double outside = 0.0);

struct VelocityFit {
  VelocityLaw law;
  double A_err = 0.0;
  double beta_err = 0.0;
  double lambda_err = 0.0;
  double covariance[3][3] = {};  ///< of (A, beta, lambda)
  double chi2 = 0.0;
  int bins_used = 0;
  int dof = 0;  ///< bins_used - 3
  int evaluations = 0;
  bool converged = false;
  std::string status;  ///< the MINPACK stopping reason
};

/// Fits f to the bins with at least min_count counts, from `initial`.
/// Throws std::invalid_argument when fewer than 4 bins qualify.
VelocityFit fit_velocity_law(const RescaledDistribution& dist, const VelocityLaw& initial = {},
                             double min_count = 5.0);

/// Errors of the fit that respect the correlation between looks: a
/// block jackknife. The run's v_x histogram is cut into K consecutive time
/// blocks of equal length (Observables::vx_blocks); the fit is repeated K
/// times on the sum of all blocks but one (each rescaled by its own v_rms,
/// which is part of the estimator), and
///   err^2 = (K - 1)/K sum_i (theta_i - mean theta)^2.
/// Looks close in time see the same grains in nearly the same state, and a
/// compartment stays full or empty for thousands of cycles, so the Poisson
/// errors of fit_velocity_law() are too small; blocks longer than the
/// correlation time are independent and the jackknife is then right.
/// Blocking (Flyvbjerg and Petersen, J. Chem. Phys. 91, 461, 1989): the
/// estimate is repeated with adjacent blocks merged pairwise while at least
/// kMinJackknifeBlocks remain. It grows with the block length until the
/// blocks outlast the correlations, then stays (the plateau). The error
/// reported is that of the longest blocks; `plateau` says whether the two
/// longest levels agree within the statistical uncertainty of an error from
/// K blocks, 1/sqrt(2 (K - 1)) relative. Without a plateau the reported error
/// is a lower bound: the run is too short for its correlation time.
inline constexpr int kMinJackknifeBlocks = 8;

struct BlockLevel {
  int blocks = 0;
  double looks_per_block = 0.0;
  double A_err = 0.0;
  double beta_err = 0.0;
  double lambda_err = 0.0;
};

struct BlockedErrors {
  std::vector<BlockLevel> levels;  ///< shortest blocks first
  double A_err = 0.0;              ///< of the longest blocks (levels.back())
  double beta_err = 0.0;
  double lambda_err = 0.0;
  bool plateau = false;
};

/// The block jackknife of fit_velocity_law(min_count, from `initial`) over
/// `blocks` (each a histogram of v_x over one time block of
/// `looks_per_block` looks, oldest first). Throws std::invalid_argument when
/// fewer than kMinJackknifeBlocks blocks are given or a leave-one-out fit
/// has too few bins.
BlockedErrors blocked_fit_errors(const std::vector<Histogram>& blocks, double looks_per_block,
                                 const VelocityLaw& initial = {}, double min_count = 5.0);

struct LawMoments {
  double norm = 0.0;    ///< int 1/(2 cosh(beta |u|^lambda)) du over the real line
  double second = 0.0;  ///< int u^2/(2 cosh(beta |u|^lambda)) du
};

/// The two moments of the law with A = 1, by quadrature (relative error < 1e-8).
LawMoments velocity_law_moments(double beta, double lambda);

}  // namespace gran
