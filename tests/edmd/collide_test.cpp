// Collision rules (core/edmd/collide.h): the restitution law's values, eq.
// (trasforma) with unequal masses (momentum, normal velocity, the
// (1 - alpha^2) energy loss), the base reflection in the base frame with its
// energy split, and the elastic wall/point/barrier reflections.
#include "core/edmd/collide.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace gran {
namespace {

TEST(Collide, RestitutionLawValues) {
  RestitutionDef law;
  law.law = RestitutionLaw::kVelocityDependent;
  law.r = 0.85;
  const double v0 = 22.15;
  EXPECT_DOUBLE_EQ(restitution(law, 0.0, v0), 1.0);  // elastic at vanishing speed
  EXPECT_NEAR(restitution(law, 0.5 * v0, v0), 1.0 - 0.15 * std::pow(0.5, 0.75), 1e-15);
  EXPECT_NEAR(restitution(law, v0, v0), 0.85, 1e-15);  // continuous at v0
  EXPECT_NEAR(restitution(law, v0 * (1.0 - 1e-12), v0), 0.85, 1e-12);
  EXPECT_DOUBLE_EQ(restitution(law, 2.0 * v0, v0), 0.85);
  // monotone non-increasing in |Vn|
  double prev = 1.0;
  for (int k = 0; k <= 100; ++k) {
    const double a = restitution(law, 0.02 * k * v0, v0);
    EXPECT_LE(a, prev + 1e-15);
    prev = a;
  }
  law.law = RestitutionLaw::kConstant;
  law.r = 0.9;
  for (double vn : {0.0, 0.5 * v0, v0, 2.0 * v0}) EXPECT_DOUBLE_EQ(restitution(law, vn, v0), 0.9);
}

TEST(Collide, DiskDiskHeadOnUnequalMassesHandSolved) {
  // m1 = 1 at rest, m2 = 3 coming at -2 along x, alpha = 0.5 (constant)
  RestitutionDef law;
  law.law = RestitutionLaw::kConstant;
  law.r = 0.5;
  double v1x = 0.0, v1z = 0.0, v2x = -2.0, v2z = 0.0;
  const double lost = collide_disks(law, 1.0, 1.0, 3.0, 1.0, 0.0, v1x, v1z, v2x, v2z);
  // Vn = n.v12 = 2; v1' = 0 - (3/4)(1.5)(2) = -2.25; v2' = -2 + (1/4)(1.5)(2) = -1.25
  EXPECT_DOUBLE_EQ(v1x, -2.25);
  EXPECT_DOUBLE_EQ(v2x, -1.25);
  EXPECT_EQ(v1z, 0.0);
  EXPECT_EQ(v2z, 0.0);
  // (1 - alpha^2) mu Vn^2 / 2 = 0.75 * 0.75 * 4 / 2
  EXPECT_DOUBLE_EQ(lost, 0.75 * 0.75 * 2.0);
}

TEST(Collide, DiskDiskConservesMomentumAndLosesTheFormulaEnergy) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0), mass(0.05, 0.6), vel(-80.0, 80.0);
  RestitutionDef law;  // the paper's velocity-dependent law, r = 0.85
  const double v0 = 22.15;
  int collided = 0;
  for (int i = 0; i < 5000; ++i) {
    const double m1 = mass(rng), m2 = (i % 3 == 0) ? 8.0 * m1 : mass(rng);
    const double dx = u(rng), dz = u(rng);
    double v1x = vel(rng), v1z = vel(rng), v2x = vel(rng), v2z = vel(rng);
    const double d = std::hypot(dx, dz);
    const double nx = dx / d, nz = dz / d;
    const double vn = nx * (v1x - v2x) + nz * (v1z - v2z);
    const double vt = -nz * (v1x - v2x) + nx * (v1z - v2z);
    const double px = m1 * v1x + m2 * v2x, pz = m1 * v1z + m2 * v2z;
    const double e_before = 0.5 * m1 * (v1x * v1x + v1z * v1z) + 0.5 * m2 * (v2x * v2x + v2z * v2z);
    const double lost = collide_disks(law, v0, m1, m2, dx, dz, v1x, v1z, v2x, v2z);
    const double e_after = 0.5 * m1 * (v1x * v1x + v1z * v1z) + 0.5 * m2 * (v2x * v2x + v2z * v2z);
    // scale of the round-off: momenta ~ 50 g cm/s, energies ~ 2e3 erg
    EXPECT_NEAR(m1 * v1x + m2 * v2x, px, 1e-12 * (std::abs(px) + 50.0)) << i;
    EXPECT_NEAR(m1 * v1z + m2 * v2z, pz, 1e-12 * (std::abs(pz) + 50.0)) << i;
    if (vn <= 0.0) {  // separating: untouched
      EXPECT_EQ(lost, 0.0);
      EXPECT_EQ(e_after, e_before);
      continue;
    }
    ++collided;
    const double alpha = restitution(law, vn, v0);
    const double vn_after = nx * (v1x - v2x) + nz * (v1z - v2z);
    const double vt_after = -nz * (v1x - v2x) + nx * (v1z - v2z);
    EXPECT_NEAR(vn_after, -alpha * vn, 1e-12 * 200.0) << i;  // velocities ~1e2
    EXPECT_NEAR(vt_after, vt, 1e-12 * 200.0) << i;           // tangential unchanged
    const double mu = m1 * m2 / (m1 + m2);
    EXPECT_NEAR(lost, 0.5 * (1.0 - alpha * alpha) * mu * vn * vn, 1e-12 * (lost + 1.0)) << i;
    EXPECT_NEAR(e_before - e_after, lost, 1e-11 * (e_before + 1.0)) << i;
    EXPECT_GE(lost, 0.0);
  }
  EXPECT_GT(collided, 2000);
}

TEST(Collide, ElasticDisksConserveEnergy) {
  RestitutionDef law;
  law.law = RestitutionLaw::kConstant;
  law.r = 1.0;
  double v1x = 3.0, v1z = -1.0, v2x = -2.0, v2z = 0.5;
  const double m1 = 0.06545, m2 = 0.5236;
  const double e0 = 0.5 * m1 * (v1x * v1x + v1z * v1z) + 0.5 * m2 * (v2x * v2x + v2z * v2z);
  const double lost = collide_disks(law, 1.0, m1, m2, 0.3, 0.4, v1x, v1z, v2x, v2z);
  const double e1 = 0.5 * m1 * (v1x * v1x + v1z * v1z) + 0.5 * m2 * (v2x * v2x + v2z * v2z);
  EXPECT_EQ(lost, 0.0);
  EXPECT_NEAR(e1, e0, 1e-15 * e0 * 10.0);
}

TEST(Collide, BaseReflectionIsElasticInTheBaseFrame) {
  // disk at -30 cm/s hits the base rising at 37.6 cm/s: in the base frame
  // -67.6 -> +67.6, so vz' = 37.6 + 67.6 = 105.2
  double vz = -30.0;
  const BaseEnergy en = collide_base(2.0, 37.6, 1.0, vz);
  EXPECT_NEAR(vz, 105.2, 1e-13);
  EXPECT_EQ(en.dissipated, 0.0);
  EXPECT_NEAR(en.injected, 0.5 * 2.0 * (105.2 * 105.2 - 30.0 * 30.0), 1e-10);
  // falling base (vb < 0) and a disk falling faster: the base takes energy
  vz = -50.0;
  const BaseEnergy en2 = collide_base(1.0, -37.6, 1.0, vz);
  EXPECT_NEAR(vz, -37.6 + 12.4, 1e-13);
  EXPECT_LT(en2.injected, 0.0);
  // not approaching in the base frame: untouched
  vz = 10.0;
  const BaseEnergy en3 = collide_base(1.0, 5.0, 1.0, vz);
  EXPECT_EQ(vz, 10.0);
  EXPECT_EQ(en3.injected, 0.0);
}

TEST(Collide, InelasticBaseSplitsInjectedAndDissipated) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> vel(-100.0, 100.0), ee(0.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    const double m = 0.3, vb = vel(rng), e = ee(rng);
    double vz = vb - std::abs(vel(rng)) - 1e-3;  // approaching
    const double vz0 = vz;
    const BaseEnergy en = collide_base(m, vb, e, vz);
    EXPECT_NEAR(vz - vb, -e * (vz0 - vb), 1e-12 * 200.0) << i;
    EXPECT_NEAR(en.dissipated, 0.5 * m * (1.0 - e * e) * (vz0 - vb) * (vz0 - vb), 1e-9) << i;
    // injected - dissipated = the kinetic energy change (energies ~ 1e4 erg)
    EXPECT_NEAR(en.injected - en.dissipated, 0.5 * m * (vz * vz - vz0 * vz0), 1e-9) << i;
  }
}

TEST(Collide, PointReflectionIsElasticAboutTheContactNormal) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> ang(0.0, 6.283185307179586), vel(-50.0, 50.0);
  for (int i = 0; i < 1000; ++i) {
    const double th = ang(rng);
    const double x = 2.0 + 0.25 * std::cos(th), z = 6.0 + 0.25 * std::sin(th);
    double vx = vel(rng), vz = vel(rng);
    const double nx = std::cos(th), nz = std::sin(th);
    const double vn = vx * nx + vz * nz, vt = -vx * nz + vz * nx;
    reflect_point(x, z, 2.0, 6.0, vx, vz);
    const double vn1 = vx * nx + vz * nz, vt1 = -vx * nz + vz * nx;
    if (vn < 0.0) {
      EXPECT_NEAR(vn1, -vn, 1e-12) << i;
    } else {
      EXPECT_NEAR(vn1, vn, 1e-12) << i;  // separating: untouched
    }
    EXPECT_NEAR(vt1, vt, 1e-12) << i;
  }
}

TEST(Collide, BarrierPartsReflectTheRightComponent) {
  const BarrierGeom b{10.0, 6.0, 1.0};
  double vx = 3.0, vz = -2.0;
  collide_barrier(b, BarrierPart::kLeftFace, 9.25, 3.0, vx, vz);
  EXPECT_EQ(vx, -3.0);
  EXPECT_EQ(vz, -2.0);
  collide_barrier(b, BarrierPart::kLeftFace, 9.25, 3.0, vx, vz);  // moving away: untouched
  EXPECT_EQ(vx, -3.0);
  collide_barrier(b, BarrierPart::kRightFace, 10.75, 3.0, vx, vz);  // into the right face
  EXPECT_EQ(vx, 3.0);
  collide_barrier(b, BarrierPart::kTop, 10.0, 6.25, vx, vz);
  EXPECT_EQ(vz, 2.0);
  // right corner (10.5, 6) hit along the diagonal: both components reverse
  const double s = 0.25 / std::sqrt(2.0);
  vx = -1.0;
  vz = -1.0;
  collide_barrier(b, BarrierPart::kRightCorner, 10.5 + s, 6.0 + s, vx, vz);
  EXPECT_NEAR(vx, 1.0, 1e-15);
  EXPECT_NEAR(vz, 1.0, 1e-15);
  double px = 0.0, pz = 0.0;
  barrier_point(b, BarrierPart::kLeftCorner, px, pz);
  EXPECT_EQ(px, 9.5);
  EXPECT_EQ(pz, 6.0);
  barrier_point(BarrierGeom{10.0, 6.0, 0.0}, BarrierPart::kTopEnd, px, pz);
  EXPECT_EQ(px, 10.0);
}

}  // namespace
}  // namespace gran
