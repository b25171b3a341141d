// Bracketed root finding shared by the predictors (core/edmd/predict.cpp) and the
// base contact (core/edmd/drive.cpp). Internal to core: header-only, templates on
// plain functors (no std::function, no allocation).
//
// DERIVATION (first approach on a piece)
// On a piece [p, q] where f' is monotone (the caller cuts the time axis at the
// zeros of f''), f' has at most one zero r. So f is monotone on [p, r] and on
// [r, q] (or on all of [p, q]). The first time in [p, q] at which f <= 0 while
// f decreases (a gap closing) is then:
//   - the start u of the first decreasing stretch, if f(u) <= 0 already;
//   - else the root of f inside the decreasing stretch [u, w], if f(w) <= 0;
//   - else none in this piece.
// A tangency (grazing) is a minimum of f, i.e. an end w of a decreasing
// stretch: f(w) <= 0 is tested directly, so it is never stepped over.
// On a convex stretch (f' rising through 0) f lies above its end tangents, so
// if their crossing is above 0 there is no contact and no root is sought; on
// a stretch with a maximum, f(q) > 0 already rules a contact out.
// Each root is found by safeguarded Newton: a Newton step from the latest
// point when it stays inside the bracket and shrinks fast enough, a bisection
// otherwise (Numerical Recipes' rtsafe), to a bracket of a few ulps.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/edmd/predict.h"

namespace gran::detail {

/// A function value and its derivative.
struct FD {
  double f;
  double df;
};

/// A function value and its first two derivatives.
struct FD2 {
  double f;
  double d1;
  double d2;
};

/// Root of a monotone fn (returning FD) on [xl, xh] given fl = f(xl) and
/// fh = f(xh) of opposite signs (or one of them zero). Converges to a few ulps.
template <class Fn>
inline double safe_newton(Fn&& fn, double xl, double xh, double fl, double fh) {
  if (fl == 0.0) {
    return xl;
  }
  if (fh == 0.0) {
    return xh;
  }
  double a = xl, b = xh;  // invariant: f(a) < 0 < f(b)
  if (fl > 0.0) {
    std::swap(a, b);
  }
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  // Converged when the step is a few ulps of the root or of the bracket's
  // width: below that, f is round-off and Newton would only jitter (a
  // one-sided Newton approach leaves the bracket wide, so the test is on the
  // step, not on the bracket alone).
  const double w0 = std::abs(xh - xl);
  const double tol_abs = 4.0 * kEps * w0 + std::numeric_limits<double>::denorm_min();
  // start at the secant point: inside the bracket for a monotone f
  double x = xl + (xh - xl) * (fl / (fl - fh));
  if (!(x > std::min(xl, xh) && x < std::max(xl, xh))) {
    x = 0.5 * (xl + xh);
  }
  double dx_old = w0;
  double dx = dx_old;
  FD v = fn(x);
  for (int it = 0; it < 100; ++it) {
    if (v.f == 0.0) {
      return x;
    }
    if (v.f < 0.0) {
      a = x;
    } else {
      b = x;
    }
    const double lo = std::min(a, b), hi = std::max(a, b);
    const double tol = 2.0 * kEps * (std::abs(lo) + std::abs(hi)) + tol_abs;
    if (hi - lo <= tol) {
      return x;
    }
    double xn = 0.0;
    bool bisect = !(v.df != 0.0);
    if (!bisect) {
      xn = x - v.f / v.df;
      if (std::abs(xn - x) <= tol) {
        return xn;  // converged (x may sit on the bracket's end)
      }
      bisect = !(xn > lo && xn < hi) || std::abs(2.0 * v.f) > std::abs(dx_old * v.df);
    }
    dx_old = dx;
    if (bisect) {
      xn = lo + 0.5 * (hi - lo);
    }
    dx = xn - x;
    if (xn == x) {
      return x;
    }
    x = xn;
    v = fn(x);
  }
  return x;
}

/// First time in [p, q] at which f <= 0 while f is decreasing (see the
/// derivation above), or kNever. fn returns FD2; f' must be monotone on [p, q];
/// vp = fn(p) and vq = fn(q) are passed in (consecutive pieces share them).
template <class Fn>
inline double first_approach_on_piece(Fn&& fn, double p, double q, const FD2& vp, const FD2& vq) {
  auto f_fd = [&fn](double t) {
    const FD2 v = fn(t);
    return FD{v.f, v.d1};
  };
  auto d_fd = [&fn](double t) {
    const FD2 v = fn(t);
    return FD{v.d1, v.d2};
  };
  auto decreasing = [&](double u, double fu, double w, double fw) {
    if (fu <= 0.0) {
      return u;
    }
    if (fw > 0.0) {
      return kNever;
    }
    return safe_newton(f_fd, u, w, fu, fw);
  };
  if (vp.d1 < 0.0 && vq.d1 > 0.0) {  // a minimum of f at r; f is convex here
    if (vp.f <= 0.0) {
      return p;
    }
    // f lies above both end tangents: their crossing bounds the minimum from
    // below. Positive: no contact on this piece (the common, cheap case).
    const double ts = (vq.f - vp.f - vq.d1 * q + vp.d1 * p) / (vp.d1 - vq.d1);
    if (vp.f + vp.d1 * (std::min(std::max(ts, p), q) - p) > 0.0 &&
        vq.f + vq.d1 * (std::min(std::max(ts, p), q) - q) > 0.0) {
      return kNever;
    }
    const double r = safe_newton(d_fd, p, q, vp.d1, vq.d1);
    return decreasing(p, vp.f, r, fn(r).f);
  }
  if (vp.d1 > 0.0 && vq.d1 < 0.0) {  // a maximum of f at r; f decreases after it
    if (vq.f > 0.0) {
      return kNever;  // f > f(q) > 0 on [r, q]
    }
    const double r = safe_newton(d_fd, p, q, vp.d1, vq.d1);
    return decreasing(r, fn(r).f, q, vq.f);
  }
  if (vp.d1 <= 0.0 && vq.d1 <= 0.0 && !(vp.d1 == 0.0 && vq.d1 == 0.0)) {
    return decreasing(p, vp.f, q, vq.f);
  }
  return kNever;  // increasing (or flat) on the whole piece
}

/// The same, evaluating the ends itself.
template <class Fn>
inline double first_approach_on_piece(Fn&& fn, double p, double q) {
  return first_approach_on_piece(fn, p, q, fn(p), fn(q));
}

}  // namespace gran::detail
