#include "core/analysis/velocity_fit.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>
#include <unsupported/Eigen/NonLinearOptimization>

#include "core/util/task.h"

namespace gran {

namespace {

// f(u) computed without overflow: A e^-z / (1 + e^-2z).
double law_value(double u, double A, double beta, double lambda) {
  const double z = beta * std::pow(std::fabs(u), lambda);
  const double e = std::exp(-z);
  return A * e / (1.0 + e * e);
}

struct Point {
  double u, y, e;
};

struct LawFunctor {
  using Scalar = double;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;

  const std::vector<Point>* points;
  int inputs() const { return 3; }
  int values() const { return static_cast<int>(points->size()); }

  // x = (ln A, ln beta, ln lambda).
  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& fvec) const {
    const double A = std::exp(x[0]), beta = std::exp(x[1]), lambda = std::exp(x[2]);
    for (int i = 0; i < values(); ++i) {
      const Point& p = (*points)[i];
      fvec[i] = (law_value(p.u, A, beta, lambda) - p.y) / p.e;
    }
    return 0;
  }
  int df(const Eigen::VectorXd& x, Eigen::MatrixXd& fjac) const {
    const double A = std::exp(x[0]), beta = std::exp(x[1]), lambda = std::exp(x[2]);
    for (int i = 0; i < values(); ++i) {
      const Point& p = (*points)[i];
      double dA, db, dl;
      derivatives(p.u, A, beta, lambda, dA, db, dl);
      fjac(i, 0) = A * dA / p.e;
      fjac(i, 1) = beta * db / p.e;
      fjac(i, 2) = lambda * dl / p.e;
    }
    return 0;
  }
  static void derivatives(double u, double A, double beta, double lambda, double& dA, double& db,
                          double& dl) {
    const double au = std::fabs(u);
    const double f = law_value(u, A, beta, lambda);
    const double ul = std::pow(au, lambda);
    const double z = beta * ul;
    const double th = std::tanh(z);
    dA = f / A;
    db = -f * th * ul;
    dl = au > 0.0 ? -f * th * z * std::log(au) : 0.0;
  }
};

const char* status_text(int info) {
  switch (info) {
    case Eigen::LevenbergMarquardtSpace::ImproperInputParameters:
      return "improper input parameters";
    case Eigen::LevenbergMarquardtSpace::RelativeReductionTooSmall:
      return "relative reduction of chi2 below ftol";
    case Eigen::LevenbergMarquardtSpace::RelativeErrorTooSmall:
      return "relative change of parameters below xtol";
    case Eigen::LevenbergMarquardtSpace::RelativeErrorAndReductionTooSmall:
      return "chi2 and parameters converged";
    case Eigen::LevenbergMarquardtSpace::CosinusTooSmall: return "gradient orthogonal to residuals";
    case Eigen::LevenbergMarquardtSpace::TooManyFunctionEvaluation:
      return "too many function evaluations";
    case Eigen::LevenbergMarquardtSpace::FtolTooSmall: return "ftol too small";
    case Eigen::LevenbergMarquardtSpace::XtolTooSmall: return "xtol too small";
    case Eigen::LevenbergMarquardtSpace::GtolTooSmall: return "gtol too small";
    default: return "unknown";
  }
}

void fill_density(RescaledDistribution& d) {
  d.density.resize(d.counts.size());
  d.error.resize(d.counts.size());
  for (std::size_t i = 0; i < d.counts.size(); ++i) {
    d.density[i] = d.counts[i] / (d.samples * d.du);
    d.error[i] = std::sqrt(d.counts[i]) / (d.samples * d.du);
  }
}

}  // namespace

double VelocityLaw::operator()(double u) const {
  return law_value(u, A, beta, lambda);
}

RescaledDistribution rescale_samples(const std::vector<double>& vx, int bins, double u_max) {
  if (vx.size() < 2)
    throw std::invalid_argument("velocity samples: " + std::to_string(vx.size()) +
                                " given, at least 2 are needed");
  if (bins < 2) throw std::invalid_argument("bins = " + std::to_string(bins) + ": must be >= 2");
  if (!(u_max > 0.0))
    throw std::invalid_argument("u_max = " + std::to_string(u_max) + ": must be > 0");
  double s2 = 0.0;
  for (std::size_t i = 0; i < vx.size(); ++i) {
    if (!std::isfinite(vx[i]))
      throw std::invalid_argument("velocity sample " + std::to_string(i) + " is not finite");
    s2 += vx[i] * vx[i];
  }
  RescaledDistribution d;
  d.samples = static_cast<double>(vx.size());
  d.v_rms = std::sqrt(s2 / d.samples);
  if (!(d.v_rms > 0.0))
    throw std::invalid_argument("velocity samples: all are 0, no rms to rescale by");
  d.du = 2.0 * u_max / bins;
  d.u.resize(bins);
  d.counts.assign(bins, 0.0);
  for (int k = 0; k < bins; ++k) d.u[k] = -u_max + (k + 0.5) * d.du;
  for (double v : vx) {
    const double u = v / d.v_rms;
    if (u < -u_max || u >= u_max) continue;
    const int k = static_cast<int>(std::floor((u + u_max) / d.du));
    if (k >= 0 && k < bins) d.counts[k] += 1.0;
  }
  fill_density(d);
  return d;
}

RescaledDistribution rescale_histogram(const Histogram& h, double outside) {
  const int bins = static_cast<int>(h.counts.size());
  if (bins < 2)
    throw std::invalid_argument("histogram: " + std::to_string(bins) +
                                " bins, at least 2 are needed");
  if (!(h.hi > h.lo))
    throw std::invalid_argument("histogram: hi = " + std::to_string(h.hi) +
                                " must exceed lo = " + std::to_string(h.lo));
  const double w = (h.hi - h.lo) / bins;
  double n = 0.0, s2 = 0.0;
  for (int k = 0; k < bins; ++k) {
    const double c = h.counts[k];
    if (!(c >= 0.0) || !std::isfinite(c))
      throw std::invalid_argument("histogram: counts[" + std::to_string(k) +
                                  "] = " + std::to_string(c) + ", must be finite and >= 0");
    const double v = h.lo + (k + 0.5) * w;
    n += c;
    s2 += c * v * v;
  }
  if (!(n > 0.0)) throw std::invalid_argument("histogram: no counts");
  if (!(outside >= 0.0))
    throw std::invalid_argument("histogram: outside = " + std::to_string(outside) +
                                ", must be >= 0");
  RescaledDistribution d;
  d.samples = n + outside;
  d.v_rms = std::sqrt(s2 / n);
  if (!(d.v_rms > 0.0)) throw std::invalid_argument("histogram: all counts at v = 0, no rms");
  d.du = w / d.v_rms;
  d.u.resize(bins);
  for (int k = 0; k < bins; ++k) d.u[k] = (h.lo + (k + 0.5) * w) / d.v_rms;
  d.counts = h.counts;
  fill_density(d);
  return d;
}

VelocityFit fit_velocity_law(const RescaledDistribution& dist, const VelocityLaw& initial,
                             double min_count) {
  if (!(initial.A > 0.0 && initial.beta > 0.0 && initial.lambda > 0.0))
    throw std::invalid_argument("initial A, beta, lambda must all be > 0");
  std::vector<Point> pts;
  for (std::size_t i = 0; i < dist.u.size(); ++i)
    if (dist.counts[i] >= min_count && dist.counts[i] > 0.0)
      pts.push_back({dist.u[i], dist.density[i], dist.error[i]});
  if (pts.size() < 4)
    throw std::invalid_argument("velocity fit: " + std::to_string(pts.size()) +
                                " bins with at least " + std::to_string(min_count) +
                                " counts, at least 4 are needed");
  LawFunctor functor{&pts};
  Eigen::VectorXd x(3);
  x << std::log(initial.A), std::log(initial.beta), std::log(initial.lambda);
  Eigen::LevenbergMarquardt<LawFunctor> lm(functor);
  lm.parameters.maxfev = 2000;
  lm.parameters.ftol = 1e-12;
  lm.parameters.xtol = 1e-12;
  const int info = lm.minimize(x);

  VelocityFit fit;
  fit.law = {std::exp(x[0]), std::exp(x[1]), std::exp(x[2])};
  fit.status = status_text(info);
  fit.converged = info >= 1 && info <= 4;
  fit.evaluations = static_cast<int>(lm.nfev);
  fit.bins_used = static_cast<int>(pts.size());
  fit.dof = fit.bins_used - 3;
  Eigen::MatrixXd J(pts.size(), 3);
  fit.chi2 = 0.0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Point& p = pts[i];
    const double r = (fit.law(p.u) - p.y) / p.e;
    fit.chi2 += r * r;
    double dA, db, dl;
    LawFunctor::derivatives(p.u, fit.law.A, fit.law.beta, fit.law.lambda, dA, db, dl);
    J(i, 0) = dA / p.e;
    J(i, 1) = db / p.e;
    J(i, 2) = dl / p.e;
  }
  const Eigen::Matrix3d C = (J.transpose() * J).inverse();
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) fit.covariance[a][b] = C(a, b);
  fit.A_err = std::sqrt(C(0, 0));
  fit.beta_err = std::sqrt(C(1, 1));
  fit.lambda_err = std::sqrt(C(2, 2));
  return fit;
}

LawMoments velocity_law_moments(double beta, double lambda) {
  if (!(beta > 0.0 && lambda > 0.0))
    throw std::invalid_argument("velocity_law_moments: beta and lambda must be > 0");
  // Substitute u = s^p with p = max(2/lambda, 1), so that beta u^lambda =
  // beta s^q with q = max(2, lambda) (smooth at s = 0) and du = p s^(p-1) ds
  // (p >= 1: no endpoint singularity); integrate s over [0, S] by composite
  // Simpson, S where beta S^q = 60 (e^-60 ~ 1e-26: negligible tail).
  const double p = std::max(2.0 / lambda, 1.0);
  const double q = lambda * p;
  const double S = std::pow(60.0 / beta, 1.0 / q);
  const int n = 20000;
  const double h = S / n;
  double n0 = 0.0, n2 = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double s = i * h;
    const double wgt = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    const double u = std::pow(s, p);
    const double jac = p * std::pow(s, p - 1.0);  // p - 1 >= 0; pow(0, 0) = 1
    const double g = 1.0 / (2.0 * std::cosh(beta * std::pow(s, q)));
    n0 += wgt * g * jac;
    n2 += wgt * g * jac * u * u;
  }
  // Both sides of the real line: factor 2.
  return {2.0 * n0 * h / 3.0, 2.0 * n2 * h / 3.0};
}

namespace {

/// The sum of the histograms (same bins).
Histogram sum_of(const std::vector<Histogram>& hs) {
  Histogram total = hs.front();
  for (std::size_t k = 1; k < hs.size(); ++k) {
    if (hs[k].counts.size() != total.counts.size()) {
      throw std::invalid_argument("blocked_fit_errors: blocks have different bins");
    }
    for (std::size_t b = 0; b < total.counts.size(); ++b) total.counts[b] += hs[k].counts[b];
    total.underflow += hs[k].underflow;
    total.overflow += hs[k].overflow;
  }
  return total;
}

/// Jackknife errors of (A, beta, lambda) over the blocks.
BlockLevel jackknife(const std::vector<Histogram>& blocks, double looks, const VelocityLaw& initial,
                     double min_count) {
  const std::size_t k = blocks.size();
  const Histogram total = sum_of(blocks);
  std::vector<std::array<double, 3>> theta(k);
  for (std::size_t i = 0; i < k; ++i) {
    task_checkpoint(static_cast<double>(i) / static_cast<double>(k));
    Histogram rest = total;
    for (std::size_t b = 0; b < rest.counts.size(); ++b) rest.counts[b] -= blocks[i].counts[b];
    rest.underflow -= blocks[i].underflow;
    rest.overflow -= blocks[i].overflow;
    const VelocityFit f = fit_velocity_law(rescale_histogram(rest, rest.underflow + rest.overflow),
                                           initial, min_count);
    theta[i] = {f.law.A, f.law.beta, f.law.lambda};
  }
  double err[3] = {};
  for (int p = 0; p < 3; ++p) {
    double mean = 0.0;
    for (const auto& t : theta) mean += t[p];
    mean /= static_cast<double>(k);
    double ss = 0.0;
    for (const auto& t : theta) ss += (t[p] - mean) * (t[p] - mean);
    err[p] = std::sqrt((static_cast<double>(k) - 1.0) / static_cast<double>(k) * ss);
  }
  return {static_cast<int>(k), looks, err[0], err[1], err[2]};
}

}  // namespace

BlockedErrors blocked_fit_errors(const std::vector<Histogram>& blocks, double looks_per_block,
                                 const VelocityLaw& initial, double min_count) {
  if (blocks.size() < static_cast<std::size_t>(kMinJackknifeBlocks)) {
    throw std::invalid_argument("blocked errors need at least " +
                                std::to_string(kMinJackknifeBlocks) + " time blocks, got " +
                                std::to_string(blocks.size()));
  }
  BlockedErrors out;
  std::vector<Histogram> level = blocks;
  double looks = looks_per_block;
  while (level.size() >= static_cast<std::size_t>(kMinJackknifeBlocks)) {
    out.levels.push_back(jackknife(level, looks, initial, min_count));
    // Merge neighbours; an odd last block is left out of the next level.
    std::vector<Histogram> merged;
    for (std::size_t i = 0; i + 1 < level.size(); i += 2) merged.push_back(sum_of({level[i], level[i + 1]}));
    level = std::move(merged);
    looks *= 2.0;
  }
  const BlockLevel& last = out.levels.back();
  out.A_err = last.A_err;
  out.beta_err = last.beta_err;
  out.lambda_err = last.lambda_err;
  if (out.levels.size() >= 2) {
    // The finer level may not lie significantly below the coarser one: by
    // more than two standard deviations of the coarser error estimate.
    const BlockLevel& finer = out.levels[out.levels.size() - 2];
    const double rel = 1.0 / std::sqrt(2.0 * (last.blocks - 1.0));
    auto agrees = [&](double fine, double coarse) { return fine >= coarse * (1.0 - 2.0 * rel); };
    out.plateau = agrees(finer.A_err, last.A_err) && agrees(finer.beta_err, last.beta_err) &&
                  agrees(finer.lambda_err, last.lambda_err);
  }
  return out;
}

}  // namespace gran
