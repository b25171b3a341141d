// Exact base motion and disk-base contacts. Derivations: core/edmd/drive.h.
#include "core/edmd/drive.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/edmd/root_find.h"

namespace gran {

namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

inline double frac(double p) {
  return p - std::floor(p);
}

/// Waveform value w(f) in [-1, 1] at phase fraction f in [0, 1).
inline double wave(Waveform w, double f) {
  switch (w) {
    case Waveform::kTriangle:
      if (f < 0.25) {
        return 4.0 * f;
      }
      if (f < 0.75) {
        return 2.0 - 4.0 * f;
      }
      return 4.0 * f - 4.0;
    case Waveform::kSawtooth: {
      double s = f + 0.5;
      if (s >= 1.0) {
        s -= 1.0;
      }
      return 2.0 * s - 1.0;
    }
    case Waveform::kSine: return std::sin(kTwoPi * f);
    case Waveform::kNone: return 0.0;
  }
  return 0.0;
}

/// dw/df at phase fraction f (right derivative at kinks).
inline double wave_slope(Waveform w, double f) {
  switch (w) {
    case Waveform::kTriangle: return (f >= 0.25 && f < 0.75) ? -4.0 : 4.0;
    case Waveform::kSawtooth: return 2.0;
    case Waveform::kSine: return kTwoPi * std::cos(kTwoPi * f);
    case Waveform::kNone: return 0.0;
  }
  return 0.0;
}

/// Earliest s >= 0 at which the concave gap c + b s - g s^2/2 closes while
/// closing (see "Triangle and sawtooth" in drive.h), or kNever.
inline double quadratic_gap_close(double c, double b, double g) {
  if (c <= 0.0) {
    if (b < 0.0) {
      return 0.0;
    }
    if (g <= 0.0) {
      return kNever;
    }
    const double disc = b * b + 2.0 * g * c;
    if (disc < 0.0) {
      return b / g;  // never opens: closes when it turns to approach
    }
    return (b + std::sqrt(disc)) / g;
  }
  if (g <= 0.0) {
    return b < 0.0 ? -c / b : kNever;
  }
  const double sq = std::sqrt(b * b + 2.0 * g * c);
  return b < 0.0 ? -2.0 * c / (b - sq) : (b + sq) / g;
}

}  // namespace

BaseMotion BaseMotion::from(const DriveDef& drive) {
  BaseMotion b;
  b.waveform = drive.waveform;
  b.amplitude = drive.effective_amplitude();
  b.frequency = drive.frequency;
  return b;
}

double BaseMotion::z(double t) const {
  if (waveform == Waveform::kNone) {
    return offset;
  }
  return offset + amplitude * wave(waveform, frac(phase(t)));
}

double BaseMotion::v(double t) const {
  if (waveform == Waveform::kNone) {
    return 0.0;
  }
  return amplitude * frequency * wave_slope(waveform, frac(phase(t)));
}

double BaseMotion::z_min() const {
  return waveform == Waveform::kNone ? offset : offset - amplitude;
}

double BaseMotion::z_max() const {
  return waveform == Waveform::kNone ? offset : offset + amplitude;
}

double BaseMotion::max_speed() const {
  switch (waveform) {
    case Waveform::kTriangle: return 4.0 * amplitude * frequency;
    case Waveform::kSawtooth: return 2.0 * amplitude * frequency;
    case Waveform::kSine: return kTwoPi * amplitude * frequency;
    case Waveform::kNone: return 0.0;
  }
  return 0.0;
}

BaseMotion BaseMotion::retuned(double t, double new_amplitude, double new_frequency) const {
  if (!(new_amplitude >= 0.0) || !std::isfinite(new_amplitude)) {
    throw std::invalid_argument("drive.amplitude = " + std::to_string(new_amplitude) +
                                ": must be >= 0 and finite");
  }
  if (waveform != Waveform::kNone && (!(new_frequency > 0.0) || !std::isfinite(new_frequency))) {
    throw std::invalid_argument("drive.frequency = " + std::to_string(new_frequency) +
                                ": must be > 0 and finite");
  }
  BaseMotion out = *this;
  out.amplitude = new_amplitude;
  out.frequency = new_frequency;
  out.t0 = t;
  const double zt = z(t);
  if (waveform == Waveform::kNone || new_amplitude == 0.0) {
    out.offset = zt;
    out.phase0 = 0.0;
    return out;
  }
  const bool rising = v(t) >= 0.0;
  double u = (zt - offset) / new_amplitude;  // wanted w(f)
  if (waveform == Waveform::kSawtooth && u >= 1.0) {
    u = -1.0;  // the sawtooth's top is its drop: restart from the bottom instead
    out.offset = zt + new_amplitude;
  } else if (u > 1.0 || u < -1.0) {
    u = u > 1.0 ? 1.0 : -1.0;  // start at the nearest extreme; offset takes the rest
    out.offset = zt - new_amplitude * u;
  }
  double f = 0.0;
  switch (waveform) {
    case Waveform::kTriangle:
      if (u == 1.0) {
        f = 0.25;  // top: about to fall
      } else if (u == -1.0) {
        f = 0.75;  // bottom: about to rise
      } else {
        f = rising ? u / 4.0 : (2.0 - u) / 4.0;
      }
      break;
    case Waveform::kSawtooth:  // w = 2 frac(f + 1/2) - 1, u in [-1, 1)
      f = 0.5 * (u + 1.0) - 0.5;
      break;
    case Waveform::kSine: {
      const double a = std::asin(u) / kTwoPi;  // in [-1/4, 1/4]
      f = rising ? a : 0.5 - a;
      break;
    }
    case Waveform::kNone: break;
  }
  out.phase0 = frac(f);
  return out;
}

BaseContact next_base_contact(double z, double vz, double g, double t_now, const BaseMotion& base,
                              double radius, double t_horizon) {
  BaseContact out;
  const double horizon = t_horizon - t_now;
  if (!(horizon >= 0.0)) {
    return out;
  }
  const double b0 = z - radius;  // disk bottom at t_now

  // Static base (none, or no amplitude/frequency): a level, found by level_z.
  if (base.waveform == Waveform::kNone || base.amplitude == 0.0 || base.frequency == 0.0) {
    const double tau = level_z(b0, vz, g, base.z(t_now), -1);
    if (tau <= horizon) {
      out = {t_now + tau, 0.0};
    }
    return out;
  }

  // Windows: the times the bottom is at or below the top of the band.
  const double zhi = base.z_max();
  double win_lo[2], win_hi[2];
  int nwin = 0;
  if (b0 <= zhi) {
    const double e1 = level_z(b0, vz, g, zhi, +1);
    win_lo[nwin] = 0.0;
    win_hi[nwin++] = std::min(e1, horizon);
    if (e1 < horizon) {
      const double d2 = level_z(b0, vz, g, zhi, -1);
      if (d2 <= horizon) {
        win_lo[nwin] = d2;
        win_hi[nwin++] = horizon;
      }
    }
  } else {
    const double d2 = level_z(b0, vz, g, zhi, -1);
    if (d2 <= horizon) {
      win_lo[nwin] = d2;
      win_hi[nwin++] = horizon;
    }
  }
  // The last window ends at the horizon, not at the time the bottom passes the
  // lowest base height: the search below always ends at a contact before (or,
  // after a round-off overlap, shortly after) that time, so it terminates.

  const double nu = base.frequency, amp = base.amplitude;

  if (base.waveform == Waveform::kSine) {
    const double w = kTwoPi * nu;
    const double aw2 = amp * w * w;
    const double f_now = frac(base.phase(t_now));
    auto fn = [&](double tau) {
      const double phi = kTwoPi * (f_now + nu * tau);
      const double sn = std::sin(phi), cs = std::cos(phi);
      return detail::FD2{z + tau * (vz - 0.5 * g * tau) - radius - (base.offset + amp * sn),
                         vz - g * tau - amp * w * cs, -g + aw2 * sn};
    };
    const double ratio = g / aw2;
    const bool has_breaks = ratio < 1.0;
    const double a1 = has_breaks ? std::asin(ratio) / kTwoPi : 0.0;
    const double a2 = 0.5 - a1;
    // Break j (zeros of G'') at phase floor(j/2) + (j even ? a1 : a2), relative to f_now.
    auto break_tau = [&](double j) {
      const double n = std::floor(0.5 * j);
      const double b = n + ((j - 2.0 * n) == 0.0 ? a1 : a2);
      return (b - f_now) / nu;
    };
    for (int k = 0; k < nwin; ++k) {
      const double s = win_lo[k], e = win_hi[k];
      if (!has_breaks) {
        // G' is monotone everywhere, but the window may be unbounded (a disk
        // at rest has no other event to bound it): search it one period at a
        // time, so every piece is finite; the disk's bottom passes below the
        // band after finitely many, and a contact is found by then.
        const double period = 1.0 / nu;
        double p = s;
        detail::FD2 vp = fn(p);
        for (;;) {
          const double q = std::min(e, p + period);
          const detail::FD2 vq = fn(q);
          const double tau = detail::first_approach_on_piece(fn, p, q, vp, vq);
          if (tau < kNever) {
            out = {t_now + tau, amp * w * std::cos(kTwoPi * (f_now + nu * tau))};
            return out;
          }
          if (!(q < e)) break;
          p = q;
          vp = vq;
        }
        continue;
      }
      const double u = f_now + nu * s;
      const double n = std::floor(u), r = u - n;
      double j = 2.0 * n + (r < a1 ? 0.0 : (r < a2 ? 1.0 : 2.0));
      double p = s;
      detail::FD2 vp = fn(p);
      for (;; j += 1.0) {
        const double q = std::min(e, std::max(p, break_tau(j)));
        const detail::FD2 vq = fn(q);
        const double tau = detail::first_approach_on_piece(fn, p, q, vp, vq);
        if (tau < kNever) {
          out = {t_now + tau, amp * w * std::cos(kTwoPi * (f_now + nu * tau))};
          return out;
        }
        p = q;
        vp = vq;
        if (!(p < e)) {
          break;
        }
      }
    }
    return out;
  }

  // Triangle (segments of half a period between kinks at phase 1/4 + k/2,
  // falling for even k) and sawtooth (one period between drops at 1/2 + k).
  const bool tri = base.waveform == Waveform::kTriangle;
  const double seg_len = tri ? 0.5 : 1.0;  // in periods
  const double inv_nu = 1.0 / nu;
  const double q_first = tri ? 0.25 : 0.5;  // phase of segment 0's start
  for (int k = 0; k < nwin; ++k) {
    const double s = win_lo[k], e = win_hi[k];
    const double p_s = base.phase(t_now + s);
    // start one segment early: the floor may round either way at a kink
    double seg = std::floor((p_s - q_first) / seg_len) - 1.0;
    // segment k starts at t0 + (q_first + k seg_len - phase0)/nu; each end is
    // computed once and handed on, so consecutive segments share it exactly
    auto seg_start = [&](double kseg) {
      return base.t0 + (q_first + kseg * seg_len - base.phase0) * inv_nu - t_now;
    };
    double tau_a = seg_start(seg);
    for (;; seg += 1.0) {
      const double tau_b = seg_start(seg + 1.0);
      if (tau_a > e) {
        break;
      }
      const double lo = std::max(s, tau_a), hi = std::min(e, tau_b);
      if (lo <= hi) {
        double z_start, v_seg;
        if (tri) {
          const bool falling = std::fmod(std::abs(seg), 2.0) == 0.0;
          z_start = base.offset + (falling ? amp : -amp);
          v_seg = (falling ? -4.0 : 4.0) * amp * nu;
        } else {
          z_start = base.offset - amp;
          v_seg = 2.0 * amp * nu;
        }
        const double c = z + lo * (vz - 0.5 * g * lo) - radius - (z_start + v_seg * (lo - tau_a));
        const double b = vz - g * lo - v_seg;
        const double ds = quadratic_gap_close(c, b, g);
        // At the segment's end only a strictly closing gap counts: a gap that
        // merely stops opening there (a resting disk at a kink) closes in the next.
        if (lo + ds < hi || (lo + ds == hi && b - g * ds < 0.0)) {
          out = {t_now + lo + ds, v_seg};
          return out;
        }
      }
      if (!(tau_b < e)) {
        break;
      }
      tau_a = tau_b;
    }
  }
  return out;
}

}  // namespace gran
