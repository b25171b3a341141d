// The regularized lower incomplete gamma function and chi-square quantiles,
// used for the exact confidence interval of the mean of exponential
// residence times (core/analysis/residence.h).
//
// P(a, x) = gamma(a, x) / Gamma(a) = (1/Gamma(a)) int_0^x t^(a-1) e^-t dt.
// For x < a + 1 the power series
//   P(a, x) = e^-x x^a / Gamma(a + 1) sum_k x^k / ((a + 1)...(a + k)),
// otherwise Q = 1 - P by the continued fraction (modified Lentz)
//   Q(a, x) = e^-x x^a / Gamma(a) * 1/(x + 1 - a - 1(1 - a)/(x + 3 - a - ...)).
// The chi-square CDF with k degrees of freedom is P(k/2, x/2); its quantile
// is found by bisection, which is slow (about 200 evaluations) but cannot fail.
#pragma once

namespace gran {

/// Regularized lower incomplete gamma P(a, x); a > 0, x >= 0 (else throws).
double regularized_gamma_p(double a, double x);

/// CDF of the chi-square distribution with `dof` > 0 degrees of freedom.
double chi_square_cdf(double x, double dof);

/// The x with chi_square_cdf(x, dof) = p, p in (0, 1) (else throws).
double chi_square_quantile(double p, double dof);

}  // namespace gran
