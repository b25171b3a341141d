// Predictors that do not fit inline: the disk-point quartic and the barrier.
// The derivations are in core/edmd/predict.h; the root finding in core/edmd/root_find.h.
#include "core/edmd/predict.h"

#include <algorithm>
#include <cmath>

#include "core/edmd/root_find.h"

namespace gran {

namespace {

/// Times t with |d + v t| <= c (a linear window); false if empty/never.
inline bool linear_window(double d, double v, double c, double& lo, double& hi) {
  if (v == 0.0) {
    if (std::abs(d) > c) {
      return false;
    }
    lo = -kNever;
    hi = kNever;
    return true;
  }
  const double t1 = (-c - d) / v, t2 = (c - d) / v;
  lo = std::min(t1, t2);
  hi = std::max(t1, t2);
  return true;
}

}  // namespace

double disk_point(double x, double z, double vx, double vz, double g, double px, double pz,
                  double contact, double horizon) {
  const double dx = x - px, dz = z - pz;
  const double c = contact;
  const double d0 = dx * dx + dz * dz - c * c;
  const double dd0 = dx * vx + dz * vz;
  if (d0 <= 0.0) {
    if (dd0 < 0.0) {
      return 0.0;  // touching/overlapping and approaching
    }
  }
  // Cheap rejection: the x-window where |x - px| <= c ...
  double ta = 0.0, tb = 0.0;
  if (!linear_window(dx, vx, c, ta, tb)) {
    return kNever;
  }
  ta = std::max(ta, 0.0);
  tb = std::min(tb, horizon);
  if (!(ta <= tb)) {
    return kNever;  // the common case near a barrier: not in x within the horizon
  }
  // ... and the z-window where the parabola is within the band |z - pz| <= c.
  if (g > 0.0) {
    // enters the band from below at level_z(+1), leaves it downward for good at level_z(-1)
    if (dz < -c) {
      ta = std::max(ta, level_z(dz, vz, g, -c, +1));
    }
    tb = std::min(tb, level_z(dz, vz, g, -c, -1));
  } else {
    double zlo = 0.0, zhi = 0.0;
    if (!linear_window(dz, vz, c, zlo, zhi)) {
      return kNever;
    }
    ta = std::max(ta, zlo);
    tb = std::min(tb, zhi);
  }
  if (!(ta <= tb) || !(tb < kNever)) {
    return kNever;  // empty, or stationary relative motion
  }
  // z range of the parabola over [ta, tb] must reach down to pz + c
  auto zrel = [&](double t) { return dz + t * (vz - 0.5 * g * t); };
  double zmin = std::min(zrel(ta), zrel(tb));
  if (zmin > c) {
    return kNever;
  }

  auto fn = [&](double t) {
    const double rx = dx + vx * t;
    const double rz = zrel(t);
    const double wz = vz - g * t;
    return detail::FD2{rx * rx + rz * rz - c * c, 2.0 * (rx * vx + rz * wz),
                       2.0 * (vx * vx + wz * wz - g * rz)};
  };
  // Cut [ta, tb] at the zeros of D'' = 3 g^2 t^2 - 6 g vz t + 2 (vx^2 + vz^2 - g dz).
  double cuts[4];
  int n = 0;
  cuts[n++] = ta;
  if (g > 0.0) {
    const double disc = 3.0 * vz * vz - 6.0 * vx * vx + 6.0 * g * dz;
    if (disc > 0.0) {
      const double mid = vz / g, half = std::sqrt(disc) / (3.0 * g);
      const double r1 = mid - half, r2 = mid + half;
      if (r1 > ta && r1 < tb) {
        cuts[n++] = r1;
      }
      if (r2 > ta && r2 < tb) {
        cuts[n++] = r2;
      }
    }
  }
  cuts[n++] = tb;
  detail::FD2 va = fn(cuts[0]);
  for (int i = 0; i + 1 < n; ++i) {
    const detail::FD2 vb = fn(cuts[i + 1]);
    const double t = detail::first_approach_on_piece(fn, cuts[i], cuts[i + 1], va, vb);
    if (t < kNever) {
      return t;
    }
    va = vb;
  }
  return kNever;
}

const char* to_string(BarrierPart part) {
  switch (part) {
    case BarrierPart::kNone: return "none";
    case BarrierPart::kLeftFace: return "left_face";
    case BarrierPart::kRightFace: return "right_face";
    case BarrierPart::kTop: return "top";
    case BarrierPart::kLeftCorner: return "left_corner";
    case BarrierPart::kRightCorner: return "right_corner";
    case BarrierPart::kTopEnd: return "top_end";
  }
  return "unknown";
}

void barrier_point(const BarrierGeom& barrier, BarrierPart part, double& px, double& pz) {
  const double hw = 0.5 * barrier.thickness;
  pz = barrier.height;
  switch (part) {
    case BarrierPart::kLeftCorner: px = barrier.x - hw; break;
    case BarrierPart::kRightCorner: px = barrier.x + hw; break;
    default: px = barrier.x; break;
  }
}

BarrierHit disk_barrier(double x, double z, double vx, double vz, double g, double radius,
                        const BarrierGeom& barrier, double horizon) {
  const double hw = 0.5 * barrier.thickness;
  const double xl = barrier.x - hw, xr = barrier.x + hw, h = barrier.height;
  BarrierHit best;
  best.dt = horizon;  // candidates must beat this; reset to kNever if none
  auto z_at = [&](double t) { return z + t * (vz - 0.5 * g * t); };
  auto consider = [&](double t, BarrierPart part) {
    if (t <= best.dt && (best.part == BarrierPart::kNone || t < best.dt)) {
      best.dt = t;
      best.part = part;
    }
  };
  // Faces: only while the centre is at or below the top at contact.
  if (x < xl && vx > 0.0) {
    const double t = line_x(x, vx, xl - radius);
    if (t <= best.dt && z_at(t) <= h) {
      consider(t, BarrierPart::kLeftFace);
    }
  } else if (x > xr && vx < 0.0) {
    const double t = line_x(x, vx, xr + radius);
    if (t <= best.dt && z_at(t) <= h) {
      consider(t, BarrierPart::kRightFace);
    }
  }
  if (hw > 0.0) {
    // Flat top: falling onto z = h + R with the centre over it.
    const double t = level_z(z, vz, g, h + radius, -1);
    if (t <= best.dt && std::abs(x + vx * t - barrier.x) <= hw) {
      consider(t, BarrierPart::kTop);
    }
    const double tl = disk_point(x, z, vx, vz, g, xl, h, radius, best.dt);
    if (tl < kNever) {
      consider(tl, BarrierPart::kLeftCorner);
    }
    const double tr = disk_point(x, z, vx, vz, g, xr, h, radius, best.dt);
    if (tr < kNever) {
      consider(tr, BarrierPart::kRightCorner);
    }
  } else {
    const double t = disk_point(x, z, vx, vz, g, barrier.x, h, radius, best.dt);
    if (t < kNever) {
      consider(t, BarrierPart::kTopEnd);
    }
  }
  if (best.part == BarrierPart::kNone) {
    best.dt = kNever;
  }
  return best;
}

}  // namespace gran
