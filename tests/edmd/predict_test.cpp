// Predictors (core/edmd/predict.h) against hand-solved cases and a brute-force
// fine time stepper on thousands of random cases (fixed seeds), with
// constructed grazing cases, for disk-disk, lines, levels, the disk-point
// quartic and the barrier.
#include "core/edmd/predict.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/edmd/collide.h"

namespace gran {
namespace {

// ---------------------------------------------------------------- helpers

struct Flight {
  double x, z, vx, vz, g;
  double xt(double t) const { return x + vx * t; }
  double zt(double t) const { return z + vz * t - 0.5 * g * t * t; }
  double vzt(double t) const { return vz - g * t; }
};

/// Brute force: the first sample time k*h in [0, t_end] at which gap(t) < -depth,
/// or kNever. gap < 0 means overlap.
template <class Gap>
double first_overlap_sample(Gap&& gap, double t_end, int steps, double depth) {
  const double h = t_end / steps;
  for (int k = 0; k <= steps; ++k) {
    const double t = k * h;
    if (gap(t) < -depth) return t;
  }
  return kNever;
}

/// The checks every predictor must pass against a gap function (gap > 0 apart):
/// the predicted time is a contact (|gap| small), approaching (gap decreasing
/// just before it, or touching already at 0), and no sample before it overlaps
/// by more than `depth`; kNever means no sample in [0, t_end] overlaps.
template <class Gap>
void check_against_brute_force(Gap&& gap, double predicted, double t_end, int steps, double depth,
                               double gap_tol, const char* what, int case_id) {
  if (predicted < kNever) {
    ASSERT_GE(predicted, 0.0) << what << " case " << case_id;
    if (predicted > 0.0) {
      EXPECT_NEAR(gap(predicted), 0.0, gap_tol)
          << what << " case " << case_id << " t=" << predicted;
    } else {
      EXPECT_LE(gap(0.0), gap_tol) << what << " case " << case_id;
    }
    const double before = first_overlap_sample(gap, std::min(predicted, t_end), steps, depth);
    EXPECT_EQ(before, kNever) << what << " case " << case_id << ": overlap at t=" << before
                              << " before the predicted t=" << predicted;
  } else {
    const double first = first_overlap_sample(gap, t_end, steps, depth);
    EXPECT_EQ(first, kNever) << what << " case " << case_id << ": missed an overlap at t=" << first;
  }
}

// ---------------------------------------------------------------- disk-disk

TEST(Predict, DiskDiskHeadOnHandSolved) {
  // gap 2 - 1 = 1 closed at relative speed 1
  EXPECT_DOUBLE_EQ(disk_disk(2.0, 0.0, -1.0, 0.0, 1.0), 1.0);
  // oblique: dr = (3, 4), dv = (-1, -1), contact 1 -> |dr + dv t| = 1:
  // 2 t^2 - 14 t + 24 = 0 -> t = 3 (earlier root; the later is 4)
  EXPECT_NEAR(disk_disk(3.0, 4.0, -1.0, -1.0, 1.0), 3.0, 1e-14);
}

TEST(Predict, DiskDiskTouchingApproachingIsZeroSeparatingIsNever) {
  EXPECT_EQ(disk_disk(1.0, 0.0, -1.0, 0.0, 1.0), 0.0);
  EXPECT_EQ(disk_disk(1.0 - 1e-12, 0.0, -1.0, 0.0, 1.0), 0.0);  // round-off overlap
  EXPECT_EQ(disk_disk(1.0, 0.0, 1.0, 0.0, 1.0), kNever);
  EXPECT_EQ(disk_disk(1.0 - 1e-12, 0.0, 1.0, 0.0, 1.0), kNever);
  EXPECT_EQ(disk_disk(1.0, 0.0, 0.0, 1.0, 1.0), kNever);  // tangential: not approaching
}

TEST(Predict, DiskDiskGrazingHitsAndMisses) {
  // passing at impact parameter b: hit iff b < contact
  const double contact = 1.0;
  for (double eps : {1e-3, 1e-6, 1e-9}) {
    const double hit = disk_disk(-5.0, contact * (1.0 - eps), 1.0, 0.0, contact);
    ASSERT_LT(hit, kNever) << eps;
    // tangency at t = 5; the hit is sqrt(1 - b^2) earlier
    const double b = contact * (1.0 - eps);
    EXPECT_NEAR(hit, 5.0 - std::sqrt(contact * contact - b * b), 1e-9) << eps;
    EXPECT_EQ(disk_disk(-5.0, contact * (1.0 + eps), 1.0, 0.0, contact), kNever) << eps;
  }
}

TEST(Predict, DiskDiskMatchesBruteForceOnRandomCases) {
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> pos(-3.0, 3.0), vel(-2.0, 2.0);
  const double contact = 0.5;
  int hits = 0;
  for (int i = 0; i < 3000; ++i) {
    double dx = pos(rng), dz = pos(rng), dvx = vel(rng), dvz = vel(rng);
    if (i % 10 == 0) {  // constructed grazing: impact parameter within 1e-7 of contact
      const double s = std::hypot(dvx, dvz);
      const double nx = -dvz / s, nz = dvx / s;  // normal to dv
      const double b = contact * (1.0 + ((i / 10) % 2 ? 1e-7 : -1e-7));
      dx = -4.0 * dvx + b * nx;
      dz = -4.0 * dvz + b * nz;
    }
    if (dx * dx + dz * dz <= contact * contact) continue;
    const double t = disk_disk(dx, dz, dvx, dvz, contact);
    auto gap = [&](double s) { return std::hypot(dx + dvx * s, dz + dvz * s) - contact; };
    // 20000 steps over 10 s: resolves overlaps deeper than ~(v h)^2/contact < 1e-5
    check_against_brute_force(gap, t, 10.0, 20000, 1e-5, 1e-9, "disk_disk", i);
    if (t < kNever) {
      ++hits;
      EXPECT_LT(dx * (dvx) + dz * dvz + t * (dvx * dvx + dvz * dvz), 1e-12) << "approaching " << i;
    }
  }
  EXPECT_GT(hits, 300);  // the sample really exercises contacts
}

// ---------------------------------------------------------------- lines and levels

TEST(Predict, LineXHandSolvedAndBeyondIsZero) {
  EXPECT_DOUBLE_EQ(line_x(1.0, 2.0, 5.0), 2.0);
  EXPECT_DOUBLE_EQ(line_x(5.0, -2.0, 1.0), 2.0);
  EXPECT_EQ(line_x(5.0 + 1e-13, 2.0, 5.0), 0.0);  // already beyond: now
  EXPECT_EQ(line_x(1.0, 0.0, 5.0), kNever);
}

TEST(Predict, LevelZHandSolved) {
  const double g = 2.0;
  // z = 0 + 4 t - t^2: reaches 3 going up at t = 1, going down at t = 3
  EXPECT_NEAR(level_z(0.0, 4.0, g, 3.0, +1), 1.0, 1e-15);
  EXPECT_NEAR(level_z(0.0, 4.0, g, 3.0, -1), 3.0, 1e-15);
  // apex at 4: the level 4 is touched (tangent) at t = 2, 5 never
  EXPECT_NEAR(level_z(0.0, 4.0, g, 4.0, +1), 2.0, 1e-7);
  EXPECT_EQ(level_z(0.0, 4.0, g, 5.0, +1), kNever);
  // falling from 3 at rest to 1: t = sqrt(2)
  EXPECT_NEAR(level_z(3.0, 0.0, g, 1.0, -1), std::sqrt(2.0), 1e-15);
  // beyond and moving through: now; beyond and moving back up under gravity:
  // the downward crossing after the apex
  EXPECT_EQ(level_z(3.0 + 1e-14, 1.0, g, 3.0, +1), 0.0);
  EXPECT_EQ(level_z(3.0 + 1e-14, -1.0, g, 3.0, +1), kNever);
  EXPECT_EQ(level_z(1.0 - 1e-14, -1.0, g, 1.0, -1), 0.0);
  EXPECT_NEAR(level_z(1.0, 2.0, g, 1.0, -1), 2.0, 1e-15);  // up and back down: 2 vz/g
  // g = 0: linear
  EXPECT_DOUBLE_EQ(level_z(0.0, 2.0, 0.0, 4.0, +1), 2.0);
  EXPECT_EQ(level_z(0.0, 2.0, 0.0, -4.0, -1), kNever);
  EXPECT_DOUBLE_EQ(level_z(0.0, -2.0, 0.0, -4.0, -1), 2.0);
}

TEST(Predict, LevelZMatchesBruteForceOnRandomCases) {
  std::mt19937_64 rng(777);
  std::uniform_real_distribution<double> pos(-2.0, 2.0), vel(-8.0, 8.0);
  for (int i = 0; i < 4000; ++i) {
    const double g = (i % 5 == 0) ? 0.0 : 9.81;
    const double z = pos(rng), vz = vel(rng), level = pos(rng);
    const int dir = (i % 2) ? +1 : -1;
    if ((z - level) * dir >= 0.0) continue;  // start on the near side
    const double t = level_z(z, vz, g, level, dir);
    // "gap" to the level on the near side; the crossing is where it vanishes
    auto gap = [&](double s) { return dir * (level - (z + vz * s - 0.5 * g * s * s)); };
    check_against_brute_force(gap, t, 4.0, 40000, 1e-6, 1e-12, "level_z", i);
    if (t < kNever) {
      EXPECT_GE(dir * (vz - g * t), -1e-12) << "moves in direction " << i;
    }
  }
}

// ---------------------------------------------------------------- disk-point quartic

double point_gap(const Flight& f, double px, double pz, double c, double t) {
  return std::hypot(f.xt(t) - px, f.zt(t) - pz) - c;
}

TEST(Predict, DiskPointFallingOntoPointHandSolved) {
  // straight down from 2 above, g = 2: distance 2 - t^2 = 1 at t = 1
  EXPECT_NEAR(disk_point(0.0, 2.0, 0.0, 0.0, 2.0, 0.0, 0.0, 1.0), 1.0, 1e-14);
  // g = 0, horizontal from x = -3 at speed 1: t = 2
  EXPECT_NEAR(disk_point(-3.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0), 2.0, 1e-14);
  // g = 0, rising beside the point at x offset 0.5: dz + t = -sqrt(0.75)
  EXPECT_NEAR(disk_point(-0.5, -3.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0), 3.0 - std::sqrt(0.75), 1e-14);
  // thrown up from below on the point's vertical, g = 2, vz = 4, start 5 below:
  // z(t) = -5 + 4 t - t^2 peaks at -1 at t = 2. With contact 1 + 1e-8 it is a
  // graze: (t - 2)^2 = 1e-8, t = 2 - 1e-4. With contact exactly 1 the touch has
  // zero approach speed and is not an event; with 1 - 1e-8 it misses.
  EXPECT_NEAR(disk_point(0.0, -5.0, 0.0, 4.0, 2.0, 0.0, 0.0, 1.0 + 1e-8), 2.0 - 1e-4, 1e-10);
  EXPECT_EQ(disk_point(0.0, -5.0, 0.0, 4.0, 2.0, 0.0, 0.0, 1.0 - 1e-8), kNever);
}

TEST(Predict, DiskPointTouchingApproachingIsZeroSeparatingDoesNotRecollide) {
  // touching from the left, moving right: now
  EXPECT_EQ(disk_point(-1.0, 0.0, 1.0, 0.0, 9.81, 0.0, 0.0, 1.0), 0.0);
  // reflect it off the point and predict again: no immediate re-collision
  double vx = 1.0, vz = 0.3;
  reflect_point(-1.0, 0.0, 0.0, 0.0, vx, vz);
  EXPECT_LT(vx, 0.0);
  const double t = disk_point(-1.0, 0.0, vx, vz, 9.81, 0.0, 0.0, 1.0);
  EXPECT_TRUE(t == kNever || t > 1e-3) << t;
  // overlapping by round-off and separating: not an event now
  const double t2 = disk_point(-1.0 + 1e-13, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
  EXPECT_EQ(t2, kNever);
}

/// A flight whose distance to P has a local minimum exactly `c` at time ts:
/// at ts the centre is at P + c n with n normal to the velocity.
Flight grazing_flight(double ts, double vx_s, double vz_s, double g, double c, double px, double pz,
                      bool other_side) {
  const double s = std::hypot(vx_s, vz_s);
  double nx = -vz_s / s, nz = vx_s / s;
  if (other_side) nx = -nx, nz = -nz;
  const double xs = px + c * nx, zs = pz + c * nz;
  Flight f;
  f.g = g;
  f.vx = vx_s;
  f.vz = vz_s + g * ts;
  f.x = xs - vx_s * ts;
  f.z = zs - f.vz * ts + 0.5 * g * ts * ts;
  return f;
}

TEST(Predict, DiskPointGrazingTangencyIsNeverMissed) {
  const double g = 981.0, c = 0.5;
  std::mt19937_64 rng(4242);
  std::uniform_real_distribution<double> vel(-60.0, 60.0), when(0.001, 0.2);
  int tested = 0;
  for (int i = 0; i < 2000; ++i) {
    const double ts = when(rng), vx = vel(rng), vz = vel(rng);
    const bool side = i % 2;
    const Flight f = grazing_flight(ts, vx, vz, g, c, 0.0, 0.0, side);
    // a local minimum needs D'' = 2 (|v|^2 - g (z - pz)) > 0 at ts
    const double nz = (side ? -1.0 : 1.0) * vx / std::hypot(vx, vz);
    if (vx * vx + vz * vz - g * c * nz <= 1.0) continue;
    if (std::hypot(f.x, f.z) <= c * 1.01) continue;  // started in contact: not this test
    ++tested;
    // a deeper contact (c + 1e-6): must be found, at or just before ts
    const double c_hit = c * (1.0 + 1e-6);
    const double t_hit = disk_point(f.x, f.z, f.vx, f.vz, g, 0.0, 0.0, c_hit);
    ASSERT_LT(t_hit, kNever) << "grazing contact missed, case " << i;
    EXPECT_LE(t_hit, ts + 1e-12) << i;
    EXPECT_NEAR(point_gap(f, 0.0, 0.0, c_hit, t_hit), 0.0, 1e-10) << i;
    // a slightly smaller contact misses near ts (may still hit earlier elsewhere)
    const double t_miss = disk_point(f.x, f.z, f.vx, f.vz, g, 0.0, 0.0, c * (1.0 - 1e-6));
    if (t_miss < kNever) {  // a real contact elsewhere on the parabola, not at ts
      EXPECT_GT(std::abs(t_miss - ts), 1e-4) << "phantom contact at the missed tangency " << i;
      EXPECT_NEAR(point_gap(f, 0.0, 0.0, c * (1.0 - 1e-6), t_miss), 0.0, 1e-10) << i;
    }
  }
  EXPECT_GT(tested, 1000);
}

TEST(Predict, DiskPointMatchesBruteForceOnRandomCases) {
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> pos(-2.0, 2.0), vel(-6.0, 6.0), uni(0.0, 1.0);
  const double c = 0.5;
  int hits = 0;
  for (int i = 0; i < 3000; ++i) {
    const double g = (i % 7 == 0) ? 0.0 : 9.81;
    Flight f{pos(rng), pos(rng), vel(rng), vel(rng), g};
    if (i % 4 == 0) {  // constructed near-grazing: tangent at a random time, radius -+1e-7
      const double ts = 0.05 + 0.5 * uni(rng);
      f = grazing_flight(ts, vel(rng), vel(rng), g, c * (1.0 + (i % 8 ? 1e-7 : -1e-7)), 0.0, 0.0,
                         uni(rng) < 0.5);
    }
    if (std::hypot(f.x, f.z) <= c) continue;
    const double horizon = 2.0;
    const double t = disk_point(f.x, f.z, f.vx, f.vz, g, 0.0, 0.0, c, horizon);
    auto gap = [&](double s) { return point_gap(f, 0.0, 0.0, c, s); };
    // 40000 steps over 2 s, speeds below ~30: overlaps deeper than ~1e-5 are seen
    check_against_brute_force(gap, t, horizon, 40000, 1e-5, 1e-9, "disk_point", i);
    if (t < kNever) {
      ++hits;
      EXPECT_LE(t, horizon);
      // approaching (or tangent) at the contact
      const double rx = f.xt(t), rz = f.zt(t);
      EXPECT_LE(rx * f.vx + rz * f.vzt(t), 1e-6) << i;
    }
  }
  EXPECT_GT(hits, 300);
}

TEST(Predict, DiskPointTakesTheEarliestOfSeveralRoots) {
  // g = 2; thrown up at x offset 0.8 (contact 1): it hits on the way up
  // (the way down would be a second, later root)
  const double t = disk_point(-0.8, -3.0, 0.0, 4.0, 2.0, 0.0, 0.0, 1.0);
  // z(t) = -3 + 4 t - t^2 = -0.6 -> t^2 - 4 t + 2.4 = 0 -> t = 2 - sqrt(1.6)
  EXPECT_NEAR(t, 2.0 - std::sqrt(1.6), 1e-13);
}

TEST(Predict, DiskPointRespectsHorizon) {
  EXPECT_EQ(disk_point(-3.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.9), kNever);
  EXPECT_NEAR(disk_point(-3.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 2.1), 2.0, 1e-14);
}

// ---------------------------------------------------------------- barrier

/// Distance from the centre to the barrier rectangle |x - xb| <= w/2, z <= h.
double barrier_distance(const BarrierGeom& b, double x, double z) {
  const double hw = 0.5 * b.thickness;
  const double ex = std::max({b.x - hw - x, 0.0, x - b.x - hw});
  const double ez = std::max(z - b.height, 0.0);
  return std::hypot(ex, ez);
}

TEST(Predict, BarrierFacesTopAndEndHandSolved) {
  const BarrierGeom wall{10.0, 6.0, 0.0};
  const double r = 0.25;
  // below the top, moving right: left face at x = 10 - r
  BarrierHit hit = disk_barrier(5.0, 2.0, 2.0, 0.0, 0.0, r, wall);
  EXPECT_EQ(hit.part, BarrierPart::kLeftFace);
  EXPECT_NEAR(hit.dt, (10.0 - r - 5.0) / 2.0, 1e-15);
  // from the right, moving left
  hit = disk_barrier(15.0, 2.0, -1.0, 0.0, 0.0, r, wall);
  EXPECT_EQ(hit.part, BarrierPart::kRightFace);
  EXPECT_NEAR(hit.dt, 15.0 - 10.0 - r, 1e-15);
  // moving away: none
  hit = disk_barrier(5.0, 2.0, -2.0, 0.0, 0.0, r, wall);
  EXPECT_EQ(hit.part, BarrierPart::kNone);
  EXPECT_EQ(hit.dt, kNever);
  // just above the top (centre at h + r/2): the end point, at dx = -sqrt(r^2 - r^2/4)
  hit = disk_barrier(5.0, 6.0 + 0.5 * r, 1.0, 0.0, 0.0, r, wall);
  EXPECT_EQ(hit.part, BarrierPart::kTopEnd);
  EXPECT_NEAR(hit.dt, 10.0 - std::sqrt(0.75) * r - 5.0, 1e-13);
  // well above: passes over
  hit = disk_barrier(5.0, 6.0 + 2.0 * r, 1.0, 0.0, 0.0, r, wall);
  EXPECT_EQ(hit.part, BarrierPart::kNone);

  const BarrierGeom thick{10.0, 6.0, 1.0};
  // falling onto the flat top from rest at height 1 above it: t = sqrt(2/g)
  hit = disk_barrier(10.2, 6.0 + r + 1.0, 0.0, 0.0, 2.0, r, thick);
  EXPECT_EQ(hit.part, BarrierPart::kTop);
  EXPECT_NEAR(hit.dt, 1.0, 1e-15);
  // falling just beside the left corner: onto the corner
  hit = disk_barrier(9.5 - 0.5 * r, 6.0 + 2.0, 0.0, 0.0, 2.0, r, thick);
  EXPECT_EQ(hit.part, BarrierPart::kLeftCorner);
  // centre height at contact h + sqrt(r^2 - r^2/4): 2 - t^2 = sqrt(0.75) r
  EXPECT_NEAR(hit.dt, std::sqrt(2.0 - std::sqrt(0.75) * r), 1e-13);
  // thick, from the right below the top: right face at 10.5 + r
  hit = disk_barrier(12.0, 1.0, -1.0, 0.0, 0.0, r, thick);
  EXPECT_EQ(hit.part, BarrierPart::kRightFace);
  EXPECT_NEAR(hit.dt, 12.0 - 10.5 - r, 1e-15);
}

TEST(Predict, BarrierMatchesBruteForceOnRandomCases) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> xs(6.0, 14.0), zs(0.5, 10.0), vel(-8.0, 8.0);
  const double r = 0.25, g = 9.81;
  int parts[7] = {0, 0, 0, 0, 0, 0, 0};
  for (int i = 0; i < 4000; ++i) {
    const BarrierGeom b{10.0, 6.0, (i % 2) ? 0.0 : 0.6};
    const double x = xs(rng), z = zs(rng), vx = vel(rng), vz = vel(rng);
    if (barrier_distance(b, x, z) <= r) continue;
    const double horizon = 1.5;
    const BarrierHit hit = disk_barrier(x, z, vx, vz, g, r, b, horizon);
    const Flight f{x, z, vx, vz, g};
    auto gap = [&](double s) { return barrier_distance(b, f.xt(s), f.zt(s)) - r; };
    check_against_brute_force(gap, hit.dt, horizon, 30000, 1e-5, 1e-9, "disk_barrier", i);
    parts[static_cast<int>(hit.part)]++;
    if (hit.dt < kNever) {
      EXPECT_NE(hit.part, BarrierPart::kNone);
      // the part is the one touched: faces at z <= h, top/corners above it
      const double zc = f.zt(hit.dt);
      if (hit.part == BarrierPart::kLeftFace || hit.part == BarrierPart::kRightFace) {
        EXPECT_LE(zc, b.height + 1e-12) << i;
      } else {
        EXPECT_GE(zc, b.height - 1e-12) << i;
      }
    }
  }
  // every part of both barriers is exercised
  for (BarrierPart p :
       {BarrierPart::kLeftFace, BarrierPart::kRightFace, BarrierPart::kTop,
        BarrierPart::kLeftCorner, BarrierPart::kRightCorner, BarrierPart::kTopEnd}) {
    EXPECT_GT(parts[static_cast<int>(p)], 10) << to_string(p);
  }
}

TEST(Predict, BarrierTouchingAfterReflectionDoesNotRecollide) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> xs(6.0, 14.0), zs(0.5, 10.0), vel(-8.0, 8.0);
  const double r = 0.25, g = 9.81;
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    const BarrierGeom b{10.0, 6.0, (i % 2) ? 0.0 : 0.6};
    double x = xs(rng), z = zs(rng), vx = vel(rng), vz = vel(rng);
    if (barrier_distance(b, x, z) <= r) continue;
    const BarrierHit hit = disk_barrier(x, z, vx, vz, g, r, b, 2.0);
    if (hit.dt == kNever) continue;
    // advance to the contact, collide, predict again
    const double t = hit.dt;
    x += vx * t;
    z += vz * t - 0.5 * g * t * t;
    vz -= g * t;
    collide_barrier(b, hit.part, x, z, vx, vz);
    const BarrierHit next = disk_barrier(x, z, vx, vz, g, r, b, 2.0);
    ++checked;
    // a re-collision with the same part right away would be a stuck pair;
    // a legitimately quick second contact (another corner/face) is > 1e-9 later
    EXPECT_TRUE(next.dt > 1e-9) << "case " << i << " part " << to_string(hit.part) << " then "
                                << to_string(next.part) << " at " << next.dt;
  }
  EXPECT_GT(checked, 500);
}

TEST(Predict, SingleDiskInABoxWithABarrierNeverPenetratesIt) {
  // One disk under gravity between walls x = 0 and 20, a floor z = 0 and a
  // ceiling z = 12, around a zero-thickness and a thick barrier, driven only
  // by these predictors and collide.h, for 20000 events each: between events
  // the barrier distance sampled finely never falls below the radius
  // (beyond round-off), and the clock never stalls.
  const double r = 0.25, g = 981.0;
  for (double w : {0.0, 0.8}) {
    const BarrierGeom b{10.0, 6.0, w};
    double x = 3.0, z = 8.0, vx = 47.0, vz = 13.0, t = 0.0;
    double worst = 1.0;
    int same_time = 0, parts_seen = 0;
    bool seen[7] = {};
    for (int n = 0; n < 20000; ++n) {
      double dt = kNever;
      int kind = -1;  // 0 left wall, 1 right wall, 2 floor, 3 ceiling, 4 barrier
      auto take = [&](double d, int k) {
        if (d < dt) dt = d, kind = k;
      };
      if (vx < 0.0) take(line_x(x, vx, r), 0);
      if (vx > 0.0) take(line_x(x, vx, 20.0 - r), 1);
      take(level_z(z, vz, g, r, -1), 2);
      take(level_z(z, vz, g, 12.0 - r, +1), 3);
      const BarrierHit hit = disk_barrier(x, z, vx, vz, g, r, b, dt);
      if (hit.part != BarrierPart::kNone && hit.dt <= dt) take(hit.dt, 4);
      ASSERT_LT(dt, kNever);
      for (int k = 1; k <= 16; ++k) {
        const double s = dt * k / 16.0;
        worst = std::min(worst, barrier_distance(b, x + vx * s, z + vz * s - 0.5 * g * s * s) - r);
      }
      x += vx * dt;
      z += vz * dt - 0.5 * g * dt * dt;
      vz -= g * dt;
      t += dt;
      same_time = dt == 0.0 ? same_time + 1 : 0;
      ASSERT_LT(same_time, 4) << "stuck at t=" << t;
      switch (kind) {
        case 0:
        case 1: reflect_wall(vx); break;
        case 2:
        case 3: reflect_wall(vz); break;
        default:
          collide_barrier(b, hit.part, x, z, vx, vz);
          if (!seen[static_cast<int>(hit.part)]) ++parts_seen;
          seen[static_cast<int>(hit.part)] = true;
      }
    }
    // round-off: positions ~10 cm, 2e4 events
    EXPECT_GT(worst, -1e-9) << "thickness " << w;
    EXPECT_GE(parts_seen, 3) << "thickness " << w;
  }
}

}  // namespace
}  // namespace gran
