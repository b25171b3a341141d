// Base motion (core/edmd/drive.h): the waveforms' shape, continuity and speeds,
// retuning, and next_base_contact against hand-solved cases, constructed
// turning-point and grazing cases, a brute-force fine time stepper on
// thousands of random cases for all four waveforms, and long bouncing runs
// that must never leave a disk below the base.
#include "core/edmd/drive.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "core/edmd/collide.h"

namespace gran {
namespace {

constexpr double kPi = 3.14159265358979323846;

BaseMotion make(Waveform w, double a, double nu, double phase0 = 0.0, double t0 = 0.0) {
  BaseMotion b;
  b.waveform = w;
  b.amplitude = a;
  b.frequency = nu;
  b.phase0 = phase0;
  b.t0 = t0;
  return b;
}

// ---------------------------------------------------------------- motion

TEST(Drive, TriangleShapeAndSpeeds) {
  const double a = 0.2, nu = 47.0, T = 1.0 / nu;
  const BaseMotion b = make(Waveform::kTriangle, a, nu);
  EXPECT_DOUBLE_EQ(b.z(0.0), 0.0);
  EXPECT_NEAR(b.z(0.25 * T), a, 1e-15);
  EXPECT_NEAR(b.z(0.5 * T), 0.0, 1e-15);
  EXPECT_NEAR(b.z(0.75 * T), -a, 1e-15);
  EXPECT_DOUBLE_EQ(b.z_max(), a);
  EXPECT_DOUBLE_EQ(b.z_min(), -a);
  EXPECT_DOUBLE_EQ(b.max_speed(), 4.0 * a * nu);
  // speed +-4 A nu: up on (-1/4, 1/4), down on (1/4, 3/4)
  EXPECT_DOUBLE_EQ(b.v(0.1 * T), 4.0 * a * nu);
  EXPECT_DOUBLE_EQ(b.v(0.4 * T), -4.0 * a * nu);
  EXPECT_DOUBLE_EQ(b.v(0.9 * T), 4.0 * a * nu);
}

TEST(Drive, SawtoothShapeAndDrop) {
  const double a = 0.2, nu = 47.0, T = 1.0 / nu;
  const BaseMotion b = make(Waveform::kSawtooth, a, nu);
  EXPECT_DOUBLE_EQ(b.z(0.0), 0.0);
  EXPECT_DOUBLE_EQ(b.v(0.3 * T), 2.0 * a * nu);
  // rises through the stroke 2A, then returns instantly at phase 1/2
  EXPECT_NEAR(b.z(0.5 * T * (1.0 - 1e-12)), a, 1e-12);
  EXPECT_NEAR(b.z(0.5 * T), -a, 1e-15);
  EXPECT_DOUBLE_EQ(b.max_speed(), 2.0 * a * nu);
}

TEST(Drive, SineShape) {
  const double a = 0.2, nu = 47.0, T = 1.0 / nu;
  const BaseMotion b = make(Waveform::kSine, a, nu);
  for (double f : {0.0, 0.1, 0.25, 0.6, 0.9}) {
    EXPECT_NEAR(b.z(f * T), a * std::sin(2.0 * kPi * f), 1e-15) << f;
    EXPECT_NEAR(b.v(f * T), 2.0 * kPi * nu * a * std::cos(2.0 * kPi * f), 1e-11) << f;
  }
  const BaseMotion none = make(Waveform::kNone, a, nu);
  EXPECT_EQ(none.z(0.3), 0.0);
  EXPECT_EQ(none.v(0.3), 0.0);
}

TEST(Drive, MotionIsContinuousAndItsDerivativeIsV) {
  // |z(t + h) - z(t)| <= max_speed h everywhere (except the sawtooth's drop),
  // and the finite difference equals v away from kinks.
  for (Waveform w : {Waveform::kTriangle, Waveform::kSawtooth, Waveform::kSine}) {
    const double a = 0.2, nu = 47.0;
    const BaseMotion b = make(w, a, nu, 0.137, 0.01);
    const double h = 2e-6;  // 20000 steps: about two periods
    int drops = 0;
    for (int k = 0; k < 20000; ++k) {
      const double t = 3.0 + k * h;  // away from t = 0
      const double dz = b.z(t + h) - b.z(t);
      if (w == Waveform::kSawtooth && dz < -a) {
        ++drops;  // the instantaneous return
        continue;
      }
      // round-off in z at t ~ 3 s is ~1e-15 cm; max_speed h ~ 8e-5 cm
      EXPECT_LE(std::abs(dz), b.max_speed() * h * (1.0 + 1e-9) + 1e-13) << to_string(w) << t;
      const double fd = dz / h;
      const double vm = b.v(t + 0.5 * h);
      // on a linear piece the finite difference is v to round-off (~1e-15/h);
      // for the sine it is off by ~ (A w^2)(w h)^2/24 relative, tiny; only
      // steps across a kink may differ
      if (std::abs(fd - vm) > 1e-6 * b.max_speed()) {
        EXPECT_EQ(w, Waveform::kTriangle) << t;
        const double f1 = b.phase(t) - std::floor(b.phase(t));
        const double f2 = b.phase(t + h) - std::floor(b.phase(t + h));
        const bool crosses_kink = (f1 < 0.25) != (f2 < 0.25) || (f1 < 0.75) != (f2 < 0.75);
        EXPECT_TRUE(crosses_kink) << t;
      }
    }
    if (w == Waveform::kSawtooth) {
      EXPECT_GE(drops, 1);
    }
  }
}

TEST(Drive, RetunedKeepsHeightAndDirection) {
  for (Waveform w : {Waveform::kTriangle, Waveform::kSawtooth, Waveform::kSine}) {
    const BaseMotion b = make(w, 0.2, 47.0, 0.3, 0.0);
    for (double t : {0.01, 0.0173, 0.029, 0.5}) {
      // larger amplitude: the height is always reachable, direction kept
      const BaseMotion r = b.retuned(t, 0.4, 31.0);
      EXPECT_NEAR(r.z(t), b.z(t), 1e-14) << to_string(w) << " " << t;
      EXPECT_EQ(r.v(t) >= 0.0, b.v(t) >= 0.0) << to_string(w) << " " << t;
      EXPECT_EQ(r.offset, 0.0);
      // much smaller amplitude: starts at the nearest extreme, offset takes the rest
      const BaseMotion s = b.retuned(t, 1e-3, 60.0);
      EXPECT_NEAR(s.z(t), b.z(t), 1e-14) << to_string(w) << " " << t;
    }
  }
  EXPECT_THROW(make(Waveform::kSine, 0.2, 47.0).retuned(0.0, -1.0, 47.0), std::invalid_argument);
  EXPECT_THROW(make(Waveform::kSine, 0.2, 47.0).retuned(0.0, 0.1, 0.0), std::invalid_argument);
}

// ---------------------------------------------------------------- contacts, hand-solved

TEST(Drive, ContactOnStaticBaseIsFreeFall) {
  const BaseMotion b = make(Waveform::kNone, 0.0, 0.0);
  // bottom 2 cm above, at rest, g = 1: t = 2
  const BaseContact c = next_base_contact(2.25, 0.0, 1.0, 10.0, b, 0.25, 100.0);
  EXPECT_NEAR(c.t, 12.0, 1e-14);
  EXPECT_EQ(c.vb, 0.0);
  // horizon before it: none
  EXPECT_EQ(next_base_contact(2.25, 0.0, 1.0, 10.0, b, 0.25, 11.0).t, kNever);
}

TEST(Drive, ContactOnTriangleHandSolved) {
  // g = 0, A = 1, nu = 1; bottom at 2 falling at 1: misses the falling base,
  // meets it rising on [3/4, 5/4] T: 2 - t = -1 + 4 (t - 3/4) -> t = 1.2
  const BaseMotion b = make(Waveform::kTriangle, 1.0, 1.0);
  const BaseContact c = next_base_contact(2.5, -1.0, 0.0, 0.0, b, 0.5, kNever);
  EXPECT_NEAR(c.t, 1.2, 1e-14);
  EXPECT_DOUBLE_EQ(c.vb, 4.0);
}

TEST(Drive, ContactOnSawtoothHandSolved) {
  // g = 0, A = 1, nu = 1; z_b = 2 t on [-1/2, 1/2); bottom at 1.5 at rest:
  // the base rises to 1 and drops before reaching it; the next rise from -1
  // at t = 1/2 reaches 1.5 never (top is 1): no contact ever for a disk above A
  const BaseMotion b = make(Waveform::kSawtooth, 1.0, 1.0);
  EXPECT_EQ(next_base_contact(2.0, 0.0, 0.0, 0.0, b, 0.5, 10.0).t, kNever);
  // bottom at 0.5 at rest: met at t = 0.25 (z_b = 2 t)
  const BaseContact c = next_base_contact(1.0, 0.0, 0.0, 0.0, b, 0.5, 10.0);
  EXPECT_NEAR(c.t, 0.25, 1e-15);
  EXPECT_DOUBLE_EQ(c.vb, 2.0);
  // bottom at 0.9, moving up at 1.9 (slower than the base's 2): caught before the drop,
  // 0.9 + 1.9 t = 2 t -> t = 9 > 0.5: not before the drop; after it the base
  // starts again from -1 at t = 0.5: 0.9 + 1.9 t = -1 + 2 (t - 0.5) -> t = 29,
  // but the disk leaves the band (bottom > 1) at t = 1/19 first: never.
  EXPECT_EQ(next_base_contact(1.4, 1.9, 0.0, 0.0, b, 0.5, 100.0).t, kNever);
}

TEST(Drive, ContactOnSineHandSolved) {
  // g = 0, A = 1, nu = 1/(2 pi) (w = 1): z_b = sin t. Bottom at rest at
  // height 0.5: sin t = 0.5 at t = pi/6
  const BaseMotion b = make(Waveform::kSine, 1.0, 1.0 / (2.0 * kPi));
  const BaseContact c = next_base_contact(1.0, 0.0, 0.0, 0.0, b, 0.5, 10.0);
  EXPECT_NEAR(c.t, kPi / 6.0, 1e-14);
  EXPECT_NEAR(c.vb, std::cos(kPi / 6.0), 1e-14);
}

// A weak sine (g > A w^2: G'' never changes sign) and no other event to bound
// the search (horizon kNever): a disk falling from rest still meets the base.
// Found by a granular bed at rest that fell through such a base.
TEST(Drive, WeakSineWithAnUnboundedHorizonIsStillHit) {
  const BaseMotion b = make(Waveform::kSine, 0.002, 47.0);  // A w^2 = 174 < 981
  const double z = 1.25, radius = 0.25;                     // bottom 1 cm above the band
  const BaseContact c = next_base_contact(z, 0.0, 981.0, 0.0, b, radius, kNever);
  ASSERT_LT(c.t, kNever);
  // Free fall of 1 cm +- the amplitude: t = sqrt(2 (1 -+ 0.002)/g).
  EXPECT_GT(c.t, std::sqrt(2.0 * 0.998 / 981.0));
  EXPECT_LT(c.t, std::sqrt(2.0 * 1.002 / 981.0));
  // At the contact the bottom touches the base.
  const double zc = z - 0.5 * 981.0 * c.t * c.t - radius;
  EXPECT_NEAR(zc, b.z(c.t), 1e-12);
}

// ---------------------------------------------------------------- turning points

TEST(Drive, TriangleTurningUpIntoARestingDiskIsAContactNow) {
  // A disk moving down with the falling base, touching it, at the instant the
  // base turns up (phase 3/4): the base moves into it at once.
  const double a = 0.2, nu = 47.0, g = 981.0, r = 0.25;
  const BaseMotion b = make(Waveform::kTriangle, a, nu);
  const double t_turn = 0.75 / nu;
  const BaseContact c = next_base_contact(-a + r, -4.0 * a * nu, g, t_turn, b, r, 1.0);
  EXPECT_EQ(c.t, t_turn);
  EXPECT_DOUBLE_EQ(c.vb, 4.0 * a * nu);
  // without gravity, a disk riding down with the base from before the turn
  // is met exactly at the turn (with gravity it presses on it at once)
  const double dt = 1e-6;
  const double zb = b.z(t_turn - dt);
  const BaseContact c2 = next_base_contact(zb + r, -4.0 * a * nu, 0.0, t_turn - dt, b, r, 1.0);
  EXPECT_NEAR(c2.t, t_turn, 1e-15);
  EXPECT_DOUBLE_EQ(c2.vb, 4.0 * a * nu);
  const BaseContact c3 = next_base_contact(zb + r, -4.0 * a * nu, g, t_turn - dt, b, r, 1.0);
  EXPECT_NEAR(c3.t, t_turn - dt, 1e-15);
  EXPECT_DOUBLE_EQ(c3.vb, -4.0 * a * nu);
}

TEST(Drive, TriangleTurningDownReleasesADisk) {
  // A disk launched with the rising base at the top kink: the base turns down,
  // the disk flies; its next contact is after a real flight, not now.
  const double a = 0.2, nu = 47.0, g = 981.0, r = 0.25;
  const BaseMotion b = make(Waveform::kTriangle, a, nu);
  const double t_top = 0.25 / nu;
  const double v = 4.0 * a * nu;
  const BaseContact c = next_base_contact(a + r, v, g, t_top, b, r, 10.0);
  ASSERT_LT(c.t, kNever);
  EXPECT_GT(c.t - t_top, 0.25 / nu);  // at least a quarter period of flight
}

TEST(Drive, TouchingAndSeparatingDoesNotRecollide) {
  for (Waveform w : {Waveform::kTriangle, Waveform::kSawtooth, Waveform::kSine, Waveform::kNone}) {
    const BaseMotion b = make(w, 0.2, 47.0, 0.0, 0.0);
    for (double t : {0.001, 0.0071, 0.013, 0.0199}) {
      const double r = 0.25, g = 981.0;
      // just collided: touching (or overlapping by round-off) and moving away at 5 cm/s
      for (double eps : {0.0, -1e-15, 1e-15}) {
        const double z = b.z(t) + r + eps;
        const double vz = b.v(t) + 5.0;
        const BaseContact c = next_base_contact(z, vz, g, t, b, r, 10.0);
        EXPECT_GT(c.t - t, 1e-4) << to_string(w) << " t=" << t << " eps=" << eps;
      }
    }
  }
}

// ---------------------------------------------------------------- grazing

TEST(Drive, SineGrazingTangencyIsNeverMissed) {
  // The disk bottom tangent to the sine near its top, where the base
  // decelerates faster than g (A w^2 > g): the gap has a local minimum 0.
  const double a = 0.2, nu = 47.0, g = 981.0, r = 0.25, w = 2.0 * kPi * nu;
  const BaseMotion b = make(Waveform::kSine, a, nu);
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> phase(0.15, 0.35);
  int tested = 0;
  for (int i = 0; i < 500; ++i) {
    const double ts = phase(rng) / nu + 3.0;  // tangency time
    const double ab = -a * w * w * std::sin(w * ts);
    if (-g - ab <= 0.0) continue;  // no local minimum there
    // state at ts: bottom on the base, same velocity; back-propagate 2 ms
    const double tback = 2e-3;
    const double vz_s = b.v(ts), zs = b.z(ts) + r;
    const double vz0 = vz_s + g * tback;
    const double z0 = zs - vz0 * tback + 0.5 * g * tback * tback;
    const double t0 = ts - tback;
    if (z0 - r <= b.z(t0)) continue;  // it would have to start in contact
    ++tested;
    const BaseContact hit = next_base_contact(z0 + 1e-9, vz0, g, t0, b, r + 2e-9, 10.0);
    ASSERT_LT(hit.t, kNever) << i;
    EXPECT_LT(std::abs(hit.t - ts), 1e-4) << "grazing contact missed " << i;
    const BaseContact miss = next_base_contact(z0 + 1e-9, vz0, g, t0, b, r, 10.0);
    if (miss.t < kNever) {
      EXPECT_GT(std::abs(miss.t - ts), 1e-5) << "phantom contact " << i;
    }
  }
  EXPECT_GT(tested, 200);
}

TEST(Drive, TriangleGrazingAtTheTopKinkIsNeverMissed) {
  // The gap's minima on a triangle are at the top kinks (the base turns down):
  // a bottom passing exactly through (t_k, A) with a speed between -4A nu and
  // 4A nu touches it there. Lowered by 1e-9 it must hit; raised it must not.
  const double a = 0.2, nu = 47.0, g = 981.0, r = 0.25;
  const BaseMotion b = make(Waveform::kTriangle, a, nu);
  const double tk = 10.25 / nu;
  for (double vk : {-30.0, -5.0, 0.0, 5.0, 30.0}) {
    const double tback = 1e-3;
    const double vz0 = vk + g * tback;
    const double z0 = (a + r) - vz0 * tback + 0.5 * g * tback * tback;
    const BaseContact hit = next_base_contact(z0 - 1e-9, vz0, g, tk - tback, b, r, 10.0);
    EXPECT_LT(std::abs(hit.t - tk), 1e-8) << vk;
    const BaseContact miss = next_base_contact(z0 + 1e-9, vz0, g, tk - tback, b, r, 10.0);
    EXPECT_GT(miss.t - tk, 1e-4) << vk;
  }
}

// ---------------------------------------------------------------- brute force

/// Gap of the disk bottom above the base: > 0 apart.
struct GapFn {
  const BaseMotion& b;
  double z, vz, g, t0, r;
  double operator()(double t) const {
    const double s = t - t0;
    return z + vz * s - 0.5 * g * s * s - r - b.z(t);
  }
};

TEST(Drive, ContactsMatchBruteForceForAllWaveforms) {
  const double a = 0.2, nu = 47.0, g = 981.0, r = 0.25;
  std::mt19937_64 rng(8080);
  std::uniform_real_distribution<double> height(-0.2, 1.5), vel(-150.0, 150.0), when(0.0, 1.0);
  for (Waveform w : {Waveform::kTriangle, Waveform::kSawtooth, Waveform::kSine, Waveform::kNone}) {
    const BaseMotion b = make(w, a, nu, 0.21, 0.0);
    int hits = 0;
    for (int i = 0; i < 1500; ++i) {
      const double t_now = 5.0 + when(rng);
      const double zb = b.z(t_now);
      const double z = std::max(zb, 0.0) + height(rng) + r + 1e-6;
      const double vz = vel(rng);
      if (z - r <= zb) continue;
      const double horizon = t_now + 0.4;
      const BaseContact c = next_base_contact(z, vz, g, t_now, b, r, horizon);
      const GapFn gap{b, z, vz, g, t_now, r};
      // brute force: 40000 steps over 0.4 s (h = 1e-5 s, relative speeds below
      // ~600 cm/s move 6e-3 cm per step): an overlap deeper than 1e-2 cm between
      // two samples before the predicted time would be a missed contact.
      const double t_end = (c.t < kNever) ? c.t : horizon;
      const int steps = 40000;
      bool overlap_before = false;
      for (int k = 0; k < steps; ++k) {
        const double t = t_now + (t_end - t_now) * k / steps;
        if (gap(t) < -1e-9) {
          overlap_before = true;
          ADD_FAILURE() << to_string(w) << " case " << i << ": overlap " << gap(t) << " at t=" << t
                        << " before predicted " << c.t;
          break;
        }
      }
      if (overlap_before) continue;
      if (c.t < kNever) {
        ++hits;
        EXPECT_GE(c.t, t_now);
        EXPECT_LE(c.t, horizon);
        // at the contact the gap is closed (to round-off: z ~ 1 cm, speeds ~1e2)
        const double gl = gap(c.t);
        if (w == Waveform::kSawtooth) {
          // the base just before a drop sits at +A: use the left limit if c.t is a drop
          EXPECT_TRUE(std::abs(gl) < 1e-10 || std::abs(gl - 2.0 * a) < 1e-10) << i << " " << gl;
        } else {
          EXPECT_NEAR(gl, 0.0, 1e-10) << to_string(w) << " case " << i;
        }
        // approaching in the base frame
        const double vd = vz - g * (c.t - t_now);
        EXPECT_LT(vd - c.vb, 1e-9) << to_string(w) << " case " << i;
      }
    }
    EXPECT_GT(hits, 500) << to_string(w);
  }
}

// ---------------------------------------------------------------- long bouncing runs

TEST(Drive, BouncingDiskNeverEndsBelowTheBase) {
  // One disk bouncing on each vibrated base for many collisions, elastic and
  // inelastic in the base frame; between contacts the gap sampled finely must
  // never be negative beyond round-off.
  const double a = 0.2, nu = 47.0, g = 981.0, r = 0.25, m = 1.0;
  for (Waveform w : {Waveform::kTriangle, Waveform::kSawtooth, Waveform::kSine, Waveform::kNone}) {
    // e = 1 and 0.7 from t = 0; e = 1 from t = 2000 s (late absolute times)
    for (const double t_start : {0.0, 2000.0})
      for (double e : {1.0, 0.7}) {
        if (t_start > 0.0 && e < 1.0) continue;
        const BaseMotion b = make(w, a, nu);
        double t = t_start, z = 1.0 + r, vz = 0.0;
        int contacts = 0;
        double worst = 0.0;
        for (int n = 0; n < 3000; ++n) {
          const BaseContact c = next_base_contact(z, vz, g, t, b, r, t + 10.0);
          ASSERT_LT(c.t, kNever) << to_string(w) << " e=" << e << " after " << n;
          const double dt = c.t - t;
          ASSERT_GE(dt, 0.0);
          const GapFn gap{b, z, vz, g, t, r};
          // Round-off allowance: absolute times carry ulp(t), which moves the
          // disk by |v| ulp(t) and the base by max_speed ulp(t) (at t = 2000 s
          // and 2000 cm/s: ~1e-9 cm); plus 1e-12 cm for z ~ 1 cm itself.
          const double vmax = std::abs(vz) + g * dt + b.max_speed();
          const double allow = 1e-12 + 4.0 * vmax * std::numeric_limits<double>::epsilon() * c.t;
          for (int k = 1; k <= 64; ++k) {
            worst = std::min(worst, gap(t + dt * k / 64.0) / allow);
          }
          z += vz * dt - 0.5 * g * dt * dt;
          vz -= g * dt;
          t = c.t;
          collide_base(m, c.vb, e, vz);
          ++contacts;
          if (w == Waveform::kNone && e < 1.0 && vz < 1e-3) break;  // collapse on a static base
          if (vz > 2000.0) break;  // the sawtooth pumps energy without bound: flights get long
        }
        EXPECT_GT(contacts, 20) << to_string(w);  // 0.7 on a static base collapses after ~30
        // worst overlap in units of the round-off allowance
        EXPECT_GT(worst, -1.0) << to_string(w) << " e=" << e << " from t=" << t_start;
      }
  }
}

}  // namespace
}  // namespace gran
