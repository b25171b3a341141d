// WHAT happens at an event: the restitution law and the velocity updates.
//
// DERIVATIONS
//
// Restitution (paper, Section II): alpha(Vn) = 1 - (1 - r)(|Vn|/v0)^(3/4) for
//   |Vn| < v0, r for |Vn| >= v0 (continuous at v0), or alpha = r (constant law).
//   x^(3/4) is computed as sqrt(x sqrt(x)).
//
// Disk-disk (eq. trasforma): n = (r2 - r1)/|r2 - r1|, v12 = v1 - v2,
//   Vn = n.v12 (> 0 when approaching), mu_ab = m_a/(m_a + m_b),
//     v1' = v1 - mu21 (1 + alpha) Vn n,   v2' = v2 + mu12 (1 + alpha) Vn n.
//   Momentum is conserved exactly by construction; the normal relative
//   velocity becomes -alpha Vn; the kinetic energy lost is
//     dE = (1 - alpha^2) m1 m2/(m1 + m2) Vn^2 / 2,
//   returned from this closed form (no difference of large numbers).
//
// Base (flat, normal +z, velocity vb): in the base frame vz - vb -> -e (vz - vb):
//     vz' = vb - e (vz - vb)  (e = 1: elastic in its own frame).
//   e is restitution.base_law's: 1, the constant restitution.base, or the
//   paper's alpha(|vz - vb|) (the law "the same for all types of collision").
//   Lab kinetic energy change m (vz'^2 - vz^2)/2 = injected - dissipated with
//     dissipated = m (1 - e^2)(vz - vb)^2 / 2  (the loss in the base frame),
//     injected   = m (vz'^2 - vz^2)/2 + dissipated  (the work of the base).
//
// Walls and barrier (fixed, elastic): faces flip vx, the top wall and the
//   barrier's flat top flip vz, a point (end point or corner) reflects the
//   velocity about the line from the point to the centre:
//     n = (c - P)/|c - P|,  v' = v - 2 (v.n) n.
#pragma once

#include <cmath>

#include "core/edmd/config.h"
#include "core/edmd/predict.h"

namespace gran {

/// alpha(|Vn|) of the restitution law: the paper's velocity-dependent form
/// with cutoff v0 > 0, or the constant r. vn_abs >= 0.
inline double restitution(const RestitutionDef& law, double vn_abs, double v0) {
  if (law.law == RestitutionLaw::kConstant || vn_abs >= v0) {
    return law.r;
  }
  const double x = vn_abs / v0;
  return 1.0 - (1.0 - law.r) * std::sqrt(x * std::sqrt(x));
}

/// Restitution e of a grain-base collision at normal speed |Vn| in the base's
/// frame: 1 (elastic), law.base (constant), or the paper's alpha(|Vn|) with the
/// disks' r and cutoff v0 (velocity_dependent, whatever the disks' own law).
inline double base_restitution(const RestitutionDef& law, double vn_abs, double v0) {
  switch (law.base_law) {
    case BaseLaw::kElastic: return 1.0;
    case BaseLaw::kConstant: return law.base;
    case BaseLaw::kVelocityDependent: {
      RestitutionDef paper = law;
      paper.law = RestitutionLaw::kVelocityDependent;
      return restitution(paper, vn_abs, v0);
    }
  }
  return 1.0;
}

/// Applies eq. (trasforma) with the given alpha along the unit normal (nx, nz)
/// pointing from disk 1 to disk 2; returns the kinetic energy lost (>= 0 when
/// approaching and alpha <= 1). Does nothing (returns 0) if not approaching.
inline double collide_disks_alpha(double m1, double m2, double nx, double nz, double alpha,
                                  double& v1x, double& v1z, double& v2x, double& v2z) {
  const double vn = nx * (v1x - v2x) + nz * (v1z - v2z);
  if (vn <= 0.0) {
    return 0.0;
  }
  const double inv_m = 1.0 / (m1 + m2);
  const double k = (1.0 + alpha) * vn;
  const double k1 = m2 * inv_m * k;  // mu21 (1 + alpha) Vn
  const double k2 = m1 * inv_m * k;  // mu12 (1 + alpha) Vn
  v1x -= k1 * nx;
  v1z -= k1 * nz;
  v2x += k2 * nx;
  v2z += k2 * nz;
  return 0.5 * (1.0 - alpha * alpha) * m1 * m2 * inv_m * vn * vn;
}

/// Collides disks 1 and 2 at contact (dx, dz) = r2 - r1 with the law's alpha
/// of their normal relative speed (cutoff v0); returns the energy lost. No
/// change (returns 0) if they are not approaching or dx = dz = 0.
inline double collide_disks(const RestitutionDef& law, double v0, double m1, double m2, double dx,
                            double dz, double& v1x, double& v1z, double& v2x, double& v2z) {
  const double d = std::sqrt(dx * dx + dz * dz);
  if (!(d > 0.0)) {
    return 0.0;
  }
  const double nx = dx / d, nz = dz / d;
  const double vn = nx * (v1x - v2x) + nz * (v1z - v2z);
  if (vn <= 0.0) {
    return 0.0;
  }
  return collide_disks_alpha(m1, m2, nx, nz, restitution(law, vn, v0), v1x, v1z, v2x, v2z);
}

/// Energy bookkeeping of a base collision (erg).
struct BaseEnergy {
  double injected = 0.0;    ///< work done by the base on the disk
  double dissipated = 0.0;  ///< loss in the base frame, (1 - e^2) m (vz - vb)^2 / 2
};

/// Reflects vz off the base moving at vb with restitution e in the base frame:
/// vz' = vb - e (vz - vb). Mass m for the energies. Does nothing if the disk
/// is not approaching the base (vz >= vb).
inline BaseEnergy collide_base(double m, double vb, double e, double& vz) {
  const double rel = vz - vb;
  if (rel >= 0.0) {
    return {};
  }
  const double vz_new = vb - e * rel;
  BaseEnergy out;
  out.dissipated = 0.5 * m * (1.0 - e * e) * rel * rel;
  // (vz'^2 - vz^2) = (vz' - vz)(vz' + vz): both factors are accurate.
  out.injected = 0.5 * m * (vz_new - vz) * (vz_new + vz) + out.dissipated;
  vz = vz_new;
  return out;
}

/// Elastic reflection off a fixed flat wall or face: the component normal to
/// it flips (pass vx for side walls/faces, vz for the top wall/flat top).
inline void reflect_wall(double& v_normal) {
  v_normal = -v_normal;
}

/// Elastic reflection off a fixed point (barrier end point or corner) at
/// (px, pz) touching the disk centred at (x, z): v' = v - 2 (v.n) n with n
/// from the point to the centre. Does nothing if not approaching.
inline void reflect_point(double x, double z, double px, double pz, double& vx, double& vz) {
  const double dx = x - px, dz = z - pz;
  const double d2 = dx * dx + dz * dz;
  const double vn = vx * dx + vz * dz;  // |d| (v.n)
  if (vn >= 0.0 || !(d2 > 0.0)) {
    return;
  }
  const double k = 2.0 * vn / d2;
  vx -= k * dx;
  vz -= k * dz;
}

/// Elastic collision of a disk centred at (x, z) with the barrier part `part`
/// (from disk_barrier): faces flip vx, the flat top flips vz, end point and
/// corners reflect about the point. kNone does nothing.
void collide_barrier(const BarrierGeom& barrier, BarrierPart part, double x, double z, double& vx,
                     double& vz);

}  // namespace gran
