// The SIMD pair kernel (core/edmd/pair_scan.h) against the scalar loop of
// state_at() and disk_disk() it replaces, bit for bit, and against a
// brute-force stepper: random batches of every length around the lane widths
// (1..8 doubles), with grazing, touching, overlapping, separating and tied
// candidates mixed in, and disks on their parabolas at earlier local times.
#include "core/edmd/pair_scan.h"

#include <gtest/gtest.h>
#include <hwy/targets.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "core/edmd/predict.h"
#include "core/edmd/system.h"

namespace gran {
namespace {

struct Batch {
  std::vector<double> dx, dz, dvx, dvz, contact;
  void add(double x, double z, double vx, double vz, double c) {
    dx.push_back(x);
    dz.push_back(z);
    dvx.push_back(vx);
    dvz.push_back(vz);
    contact.push_back(c);
  }
  std::size_t size() const { return dx.size(); }
};

// The kernel on a batch of offsets and relative velocities: candidates at
// those positions and velocities at t0 itself (so state_at() moves none)
// around a disk at rest at the origin with radius 0 (so the contact is the
// candidate's radius), the disk itself not among them (self = n). The
// arrays' padding (kTrajectoryPad) holds a candidate that overlaps the disk
// and approaches it, the earliest of all if it were one: it must not be.
EarliestContact kernel(const Batch& b, double t0) {
  const std::size_t n = b.size(), padded = padded_size(n);
  auto pad = [&](std::vector<double> v, double hostile) {
    v.resize(padded, hostile);
    return v;
  };
  const std::vector<double> x = pad(b.dx, 0.1), z = pad(b.dz, 0.0), vx = pad(b.dvx, -1.0),
                            vz = pad(b.dvz, 0.0), t = pad(std::vector<double>(n, t0), t0),
                            r = pad(b.contact, 1.0);
  return earliest_contact_all({x.data(), z.data(), vx.data(), vz.data(), t.data(), r.data(), n},
                              {0.0, 0.0, 0.0, 0.0, 0.0, n}, t0, 981.0);
}

// What predict_scan() does through the cell lists: disk_disk() on each
// candidate in order, the first strictly earlier one kept.
EarliestContact scalar_loop(const Batch& b, double t0) {
  EarliestContact best;
  for (std::size_t k = 0; k < b.size(); ++k) {
    const double te = t0 + disk_disk(b.dx[k], b.dz[k], b.dvx[k], b.dvz[k], b.contact[k]);
    if (te < best.time) best = {te, k};
  }
  return best;
}

// One random candidate of a kind chosen by `kind`: the cases the branches
// of disk_disk() separate, and the grazing ones where round-off decides.
void add_candidate(Batch& b, std::mt19937_64& rng, int kind) {
  std::uniform_real_distribution<double> pos(-3.0, 3.0), vel(-2.0, 2.0), rad(0.2, 0.8);
  const double c = rad(rng);
  double dvx = vel(rng), dvz = vel(rng);
  switch (kind % 6) {
    case 0:  // anywhere
      b.add(pos(rng), pos(rng), dvx, dvz, c);
      break;
    case 1: {  // grazing: impact parameter within 1e-9 of contact, either side
      const double s = std::hypot(dvx, dvz), nx = -dvz / s, nz = dvx / s;
      const double p = c * (1.0 + (kind % 12 < 6 ? 1e-9 : -1e-9));
      b.add(-3.0 * dvx + p * nx, -3.0 * dvz + p * nz, dvx, dvz, c);
      break;
    }
    case 2: {  // touching exactly or overlapping by round-off, approaching or not
      const double a = pos(rng);
      const double d = c * (kind % 12 < 6 ? 1.0 : 1.0 - 1e-13);
      b.add(d * std::cos(a), d * std::sin(a), dvx, dvz, c);
      break;
    }
    case 3:  // at rest relative to the disk: a = 0, never meets
      b.add(pos(rng) + 2.0, pos(rng), 0.0, 0.0, c);
      break;
    case 4:  // separating head-on (b > 0)
      b.add(2.0, 0.0, 1.0, dvz * 1e-3, c);
      break;
    default:  // tangential motion at contact (b = 0 exactly)
      b.add(c, 0.0, 0.0, dvz, c);
      break;
  }
}

// The kernel as dispatched now against the loop; the count of batches that
// meet and of ties, so the caller can see the comparison was not vacuous.
void compare_with_the_loop(int& met, int& ties) {
  std::mt19937_64 rng(20261224);
  std::uniform_int_distribution<int> kind(0, 11);
  met = 0;
  ties = 0;
  for (int round = 0; round < 4000; ++round) {
    Batch b;
    const std::size_t n = static_cast<std::size_t>(round % 41);  // every tail length
    for (std::size_t k = 0; k < n; ++k) add_candidate(b, rng, kind(rng));
    // Ties: a copy of an earlier candidate later in the batch, so the first
    // must win, as the loop's strict "earlier" keeps it.
    if (n > 2 && round % 3 == 0) {
      const std::size_t src = static_cast<std::size_t>(round) % (n - 1);
      b.add(b.dx[src], b.dz[src], b.dvx[src], b.dvz[src], b.contact[src]);
      ++ties;
    }
    const double t0 = round % 2 == 0 ? 0.0 : 1234.5678 * round;
    const EarliestContact want = scalar_loop(b, t0);
    const EarliestContact got = kernel(b, t0);
    // Exactly equal times, not near: the kernel promises the same rounding.
    ASSERT_EQ(got.time, want.time) << "round " << round << " n " << b.size();
    if (want.time < kNever) {
      ASSERT_EQ(got.k, want.k) << "round " << round;
      ++met;
    }
  }
}

// earliest_contact_all() against what predict_scan() does through the cell
// lists: each other disk moved to t_now by System::state_at(), gathered in
// index order, disk_disk() on each. Disks at local times before t_now, under
// gravity, some touching the disk now.
void compare_all_pairs_with_the_loop(int& met) {
  std::mt19937_64 rng(424242);
  std::uniform_real_distribution<double> pos(0.0, 10.0), vel(-50.0, 50.0), age(0.0, 0.05);
  met = 0;
  for (int round = 0; round < 1500; ++round) {
    const std::uint32_t n = 1 + static_cast<std::uint32_t>(round % 41);
    System sys;
    sys.g = round % 4 == 0 ? 0.0 : 981.0;
    sys.species_props = {{1.0, 0.25}, {2.0, 0.4}};
    sys.resize(n);
    const double t_now = 10.0 + round;
    for (std::uint32_t j = 0; j < n; ++j) {
      Kinematics& k = sys.kin[j];
      k = {pos(rng),
           pos(rng),
           vel(rng),
           vel(rng),
           t_now - age(rng),
           0,
           static_cast<std::uint16_t>(j % 2)};
    }
    const std::uint32_t self = static_cast<std::uint32_t>(round) % n;
    const Kinematics me = sys.state_at(self, t_now);
    if (n > 2 && round % 5 == 0) {  // a partner touching the disk now, moving in
      const std::uint32_t j = (self + 1) % n;
      const double c = sys.radius(self) + sys.radius(j);
      sys.kin[j] = {me.x + c, me.z, me.vx - 1.0, me.vz, t_now, 0, sys.kin[j].species};
    }
    EarliestContact want;
    for (std::uint32_t j = 0; j < n; ++j) {
      if (j == self) continue;
      const Kinematics o = sys.state_at(j, t_now);
      const double te = t_now + disk_disk(o.x + 0.0 - me.x, o.z + 0.0 - me.z, o.vx - me.vx,
                                          o.vz - me.vz, sys.radius(self) + sys.radius(j));
      if (te < want.time) want = {te, j};
    }
    // Padded (kTrajectoryPad) with a disk overlapping this one and
    // approaching it, which must not be taken for a candidate.
    const std::size_t padded = padded_size(n);
    std::vector<double> x(padded, me.x + 0.1), z(padded, me.z), vx(padded, me.vx - 1.0),
        vz(padded, me.vz), t(padded, t_now), r(padded, 1.0);
    for (std::uint32_t j = 0; j < n; ++j) {
      x[j] = sys.kin[j].x;
      z[j] = sys.kin[j].z;
      vx[j] = sys.kin[j].vx;
      vz[j] = sys.kin[j].vz;
      t[j] = sys.kin[j].t;
      r[j] = sys.radius(j);
    }
    const EarliestContact got =
        earliest_contact_all({x.data(), z.data(), vx.data(), vz.data(), t.data(), r.data(), n},
                             {me.x, me.z, me.vx, me.vz, sys.radius(self), self}, t_now, sys.g);
    ASSERT_EQ(got.time, want.time) << "round " << round << " n " << n;
    if (want.time < kNever) {
      ASSERT_EQ(got.k, want.k) << "round " << round;
      ++met;
    }
  }
}

TEST(PairScan, SameEventAsTheScalarLoopBitForBitOnEveryInstructionSet) {
  // Each instruction set this machine has and the build compiled, one at a
  // time (Highway's test mock), so a machine that dispatches to another one
  // than this gets the same events too.
  const std::int64_t all = hwy::SupportedTargets();
  int tested = 0;
  for (std::int64_t t = 1; t > 0 && t <= all; t <<= 1) {
    if ((all & t) == 0) continue;
    hwy::SetSupportedTargetsForTest(t);
    // A set the library supports but this build did not compile the kernel
    // for falls back to another: only those it runs on count.
    if (std::string(pair_scan_target()) != hwy::TargetName(t)) continue;
    std::printf("pair kernel on %s\n", pair_scan_target());
    int met = 0, ties = 0;
    compare_with_the_loop(met, ties);
    EXPECT_GT(met, 2000) << hwy::TargetName(t);  // most batches meet: not a comparison of kNever's
    EXPECT_GT(ties, 1000) << hwy::TargetName(t);
    int met_all = 0;
    compare_all_pairs_with_the_loop(met_all);
    EXPECT_GT(met_all, 300) << hwy::TargetName(t);
    ++tested;
  }
  hwy::SetSupportedTargetsForTest(0);  // back to the machine's own
  std::printf("pair kernel dispatched: %s\n", pair_scan_target());
  EXPECT_GE(tested, 2);  // at least the baseline and one wider set
}

TEST(PairScan, AnEmptyBatchAndOneOfNoMeetingsGiveNever) {
  EXPECT_EQ(kernel(Batch{}, 3.0).time, kNever);
  Batch b;
  for (int k = 0; k < 13; ++k) b.add(2.0 + k, 0.0, 1.0, 0.0, 0.5);  // all separating
  EXPECT_EQ(kernel(b, 3.0).time, kNever);
}

TEST(PairScan, EqualTimesInDifferentLanesKeepTheFirstCandidate) {
  // Nine copies of one approaching pair: every lane of every width holds
  // the same time; the answer is candidate 0. Then only the last one, 8,
  // meets (a tail lane on 4- and 8-wide vectors).
  Batch same;
  for (int k = 0; k < 9; ++k) same.add(3.0, 0.0, -1.0, 0.0, 1.0);
  EarliestContact e = kernel(same, 10.0);
  EXPECT_EQ(e.time, 12.0);
  EXPECT_EQ(e.k, 0u);
  Batch last;
  for (int k = 0; k < 8; ++k) last.add(3.0, 0.0, 1.0, 0.0, 1.0);
  last.add(3.0, 0.0, -1.0, 0.0, 1.0);
  e = kernel(last, 0.0);
  EXPECT_EQ(e.time, 2.0);
  EXPECT_EQ(e.k, 8u);
}

TEST(PairScan, TheEarliestContactHasNoOverlapBeforeIt) {
  // Brute force: step every candidate of the batch in steps of 1e-4 s up to
  // the time found. None may overlap by more than 1e-6 cm before it (a
  // candidate that met earlier, at relative speeds up to 2.8 cm/s, goes
  // deeper than that within a step, unless it only grazes), and the chosen
  // one touches at it (1e-9 cm: the root's round-off, as in predict_test).
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pos(-3.0, 3.0), vel(-2.0, 2.0);
  int met = 0;
  for (int round = 0; round < 300; ++round) {
    Batch b;
    for (int k = 0; k < 30; ++k) {
      double x = pos(rng), z = pos(rng);
      if (x * x + z * z < 0.5 * 0.5) x += 2.0;  // start apart
      b.add(x, z, vel(rng), vel(rng), 0.5);
    }
    const EarliestContact e = kernel(b, 0.0);
    const double horizon = e.time < kNever ? e.time : 5.0;
    const int steps = static_cast<int>(horizon / 1e-4) + 1;
    for (std::size_t k = 0; k < b.size(); ++k) {
      for (int s = 0; s < steps; ++s) {
        const double t = s * 1e-4;
        const double gap = std::hypot(b.dx[k] + b.dvx[k] * t, b.dz[k] + b.dvz[k] * t) - 0.5;
        ASSERT_GT(gap, -1e-6) << "round " << round << ": candidate " << k << " overlaps at " << t
                              << " before the earliest contact " << e.time;
      }
    }
    if (e.time < kNever) {
      const std::size_t k = e.k;
      const double gap = std::hypot(b.dx[k] + b.dvx[k] * e.time, b.dz[k] + b.dvz[k] * e.time) - 0.5;
      EXPECT_NEAR(gap, 0.0, 1e-9) << "round " << round;
      ++met;
    }
  }
  EXPECT_GT(met, 200);
}

}  // namespace
}  // namespace gran
