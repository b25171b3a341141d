// WHEN: pure functions giving the time offset to a disk's next event.
//
// Every predictor takes a disk's state at its own local time (centre x, z,
// velocity vx, vz) and returns dt >= 0 to the event, or kNever. Free flight
// under gravity g (acceleration -g along z) is exact:
//     x(t) = x + vx t,    z(t) = z + vz t - g t^2 / 2.
// No predictor ever returns a negative time. "Approaching" is decided by the
// sign of the derivative of the gap at the event, so a pair that is touching
// (or overlapping by round-off) and approaching gets dt = 0, and a pair that
// is touching and separating does not collide again.
//
// DERIVATIONS
//
// disk_disk: both disks feel the same g, so the relative motion is linear:
//   r(t) = dr + dv t.  Contact when |r(t)|^2 = c^2 (c = (s1 + s2)/2):
//   |dv|^2 t^2 + 2 b t + (|dr|^2 - c^2) = 0,  b = dr.dv.
//   Only approaching pairs (b < 0). With C = |dr|^2 - c^2 and
//   disc = b^2 - |dv|^2 C, the earlier root is taken in the cancellation-free
//   form t = C / (-b + sqrt(disc)) (the two roots have product C/|dv|^2).
//   C <= 0 (touching/overlap) with b < 0 gives 0; disc < 0 is a miss.
//
// line_x: x(t) = line is linear, t = (line - x)/vx. The caller passes the line
//   that lies ahead in the direction of vx (right boundary when vx > 0); a
//   centre already beyond it (round-off) gives 0; vx = 0 gives kNever.
//
// level_z: z + vz t - g t^2/2 = level, i.e. (g/2) t^2 - vz t + (level - z) = 0,
//   disc = vz^2 - 2 g (level - z). Roots t- <= t+; z'(t-) >= 0, z'(t+) <= 0.
//   direction +1 (crossing upward) takes t- = 2 (level - z)/(vz + sqrt(disc))
//   (needs vz > 0, disc >= 0); direction -1 (crossing downward) takes t+,
//   written as (vz + sqrt(disc))/g for vz >= 0 and 2 (z - level)/(sqrt(disc)
//   - vz) for vz < 0 (no cancellation in either). "Beyond" rules: a centre
//   already on the far side of the level and moving in `direction` gives 0;
//   below the level, moving up, with disc < 0 (can only happen by round-off
//   or because it is already beyond) and direction -1 gives the apex time
//   vz/g, when it starts moving down while beyond. g = 0 is the linear case.
//
// disk_point: the distance of the centre to a fixed point P,
//   D(t) = |p(t) - P|^2 - c^2,  p(t) - P = (dx + vx t, dz + vz t - g t^2/2),
//   is a quartic in t. We never form its coefficients. We evaluate it and its
//   derivatives from the state:
//     D'(t)  = 2 (p - P).v(t),             v(t) = (vx, vz - g t),
//     D''(t) = 2 (|v(t)|^2 - g (p_z - P_z))
//            = 3 g^2 t^2 - 6 g vz t + 2 (vx^2 + vz^2 - g dz)   (a quadratic).
//   The roots of D'' (closed form, t = vz/g +- sqrt(3 vz^2 - 6 vx^2 + 6 g dz)
//   / (3 g)) cut the window into at most 3 pieces on which D' is monotone, so
//   each piece holds at most one root of D' (a local minimum or maximum of D),
//   found by safeguarded Newton/bisection on the bracket. That cuts the window
//   into at most 4 pieces on which D is monotone. The event is the first
//   decreasing piece whose start has D <= 0 (dt = its start) or whose end has
//   D <= 0 (dt = the root inside, by safeguarded Newton/bisection). A grazing
//   tangency is a local minimum of D with D <= 0: it is a piece end, so it is
//   never missed; a minimum with D > 0 by any margin is a true miss. An exact
//   tangency (minimum D = 0, so D' = 0 there) has zero approach speed and is
//   not an event: a reflection would change nothing. A convex piece whose end
//   tangents cross above zero cannot reach D <= 0 and is skipped without
//   root finding (the common case after the cheap rejection).
//   Cheap rejection first: the x-window |dx + vx t| <= c (linear) and the
//   z-range of the parabola over that window must both meet the contact band,
//   within [0, horizon]; only then the ladder above runs.
//
// disk_barrier: a barrier is the rectangle |x - xb| <= w/2, z <= h (w = 0 is a
//   zero-thickness wall). The set of centre positions touching it is the
//   rectangle grown by the radius R; its boundary is: the two faces
//   x = xb -+ (w/2 + R) for z <= h, the flat top z = h + R for |x - xb| <= w/2,
//   and circle arcs of radius R around the top corners (xb -+ w/2, h) (one
//   end point when w = 0). Each face event is line_x with the check z(t) <= h;
//   the top is level_z(direction -1) with the check |x(t) - xb| <= w/2; the
//   corners are disk_point with the full circle (the full circle lies inside
//   the grown set, so its first hit is never earlier than the true first hit
//   of the boundary, and equals it when the first hit is on the arc). The
//   earliest of these is the event. A disk sees the left face only from
//   x < xb - w/2 moving right, the right face only from x > xb + w/2 moving
//   left; the top only while falling.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "core/util/never.h"

namespace gran {

/// Time to the contact of two disks moving relative to each other in a straight
/// line: dr = r2 - r1, dv = v2 - v1, contact = (sigma1 + sigma2)/2. kNever
/// unless approaching (dr.dv < 0) and they meet; 0 if already within contact
/// and approaching.
inline double disk_disk(double dx, double dz, double dvx, double dvz, double contact) {
  const double b = dx * dvx + dz * dvz;
  if (b >= 0.0) {
    return kNever;
  }
  const double c = dx * dx + dz * dz - contact * contact;
  if (c <= 0.0) {
    return 0.0;
  }
  const double a = dvx * dvx + dvz * dvz;
  const double disc = b * b - a * c;
  if (disc < 0.0) {
    return kNever;
  }
  return c / (std::sqrt(disc) - b);
}

/// Time for the centre to reach x = line, where `line` is the line ahead of it
/// in the direction of vx (walls: the contact position, i.e. wall -+ radius).
/// 0 if the centre is already beyond it; kNever if vx == 0.
inline double line_x(double x, double vx, double line) {
  if (vx == 0.0) {
    return kNever;
  }
  const double dt = (line - x) / vx;
  return dt > 0.0 ? dt : 0.0;
}

/// Earliest time the centre z + vz t - g t^2/2 reaches `level` moving up
/// (direction +1) or down (direction -1). 0 if already beyond the level and
/// moving in `direction`; kNever if it never does. g >= 0.
inline double level_z(double z, double vz, double g, double level, int direction) {
  const double d = level - z;  // > 0: level above the centre
  if (direction > 0) {
    if (d <= 0.0) {
      return vz > 0.0 ? 0.0 : kNever;  // beyond (above) it
    }
    if (vz <= 0.0) {
      return kNever;
    }
    const double disc = vz * vz - 2.0 * g * d;
    if (disc < 0.0) {
      return kNever;  // apex below the level
    }
    return 2.0 * d / (vz + std::sqrt(disc));
  }
  if (d >= 0.0) {  // at or below the level: beyond it for a downward crossing
    if (vz < 0.0) {
      return 0.0;
    }
    if (g <= 0.0) {
      return kNever;  // g = 0, not falling: stays put or rises
    }
    const double disc = vz * vz - 2.0 * g * d;
    if (disc < 0.0) {
      return vz / g;  // never back above: starts falling at the apex
    }
    return (vz + std::sqrt(disc)) / g;
  }
  // above the level (d < 0): the downward crossing is the larger root
  if (g <= 0.0) {
    return vz < 0.0 ? d / vz : kNever;
  }
  const double disc = vz * vz - 2.0 * g * d;  // > vz^2 since d < 0
  const double s = std::sqrt(disc);
  return vz >= 0.0 ? (vz + s) / g : -2.0 * d / (s - vz);
}

/// Earliest time in [0, horizon] at which a centre on its parabola comes
/// within `contact` of the fixed point (px, pz) while approaching it (a quartic
/// in t, found by bracketing on monotone pieces, grazing tangencies included).
/// 0 if already within contact and approaching; kNever if none by `horizon`.
double disk_point(double x, double z, double vx, double vz, double g, double px, double pz,
                  double contact, double horizon = kNever);

/// A barrier standing on the base: the rectangle |x - x_centre| <= thickness/2,
/// z <= height (thickness 0: a zero-thickness wall with one top end point).
struct BarrierGeom {
  double x = 0.0;          ///< centre line, cm
  double height = 0.0;     ///< top, cm, from z = 0
  double thickness = 0.0;  ///< cm; 0 is a wall of zero thickness
};

/// Which part of a barrier a disk touches. kTopEnd is the end point of a
/// zero-thickness barrier; kTop is the flat top of a thick one.
enum class BarrierPart : std::uint8_t {
  kNone,
  kLeftFace,
  kRightFace,
  kTop,
  kLeftCorner,
  kRightCorner,
  kTopEnd,
};
const char* to_string(BarrierPart part);

/// Next barrier event: the time and the part touched.
struct BarrierHit {
  double dt = kNever;
  BarrierPart part = BarrierPart::kNone;
};

/// Earliest contact in [0, horizon] of a disk of `radius` with the barrier:
/// faces (only while the centre is at z <= height at contact), the flat top
/// (thick barriers, centre over it) and the top end point / two top corners.
/// part == kNone and dt == kNever if none.
BarrierHit disk_barrier(double x, double z, double vx, double vz, double g, double radius,
                        const BarrierGeom& barrier, double horizon = kNever);

/// The fixed point of a point-like barrier part (kTopEnd, kLeftCorner,
/// kRightCorner): its coordinates, for the point reflection in collide.h.
void barrier_point(const BarrierGeom& barrier, BarrierPart part, double& px, double& pz);

}  // namespace gran
