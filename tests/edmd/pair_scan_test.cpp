// The SIMD pair kernel (core/edmd/pair_scan.h) against the scalar loop of
// disk_disk() it replaces, bit for bit, and against a brute-force stepper:
// random batches of every length around the lane widths (1..8 doubles), with
// grazing, touching, overlapping, separating and tied candidates mixed in.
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
  PairBatch view() const {
    return {dx.data(), dz.data(), dvx.data(), dvz.data(), contact.data(), dx.size()};
  }
};

// What predict_scan() did before the kernel: disk_disk() on each candidate
// in order, the first strictly earlier one kept.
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
    const EarliestContact got = earliest_contact(b.view(), t0);
    // Exactly equal times, not near: the kernel promises the same rounding.
    ASSERT_EQ(got.time, want.time) << "round " << round << " n " << b.size();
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
    ++tested;
  }
  hwy::SetSupportedTargetsForTest(0);  // back to the machine's own
  std::printf("pair kernel dispatched: %s\n", pair_scan_target());
  EXPECT_GE(tested, 2);  // at least the baseline and one wider set
}

TEST(PairScan, AnEmptyBatchAndOneOfNoMeetingsGiveNever) {
  EXPECT_EQ(earliest_contact(Batch{}.view(), 3.0).time, kNever);
  Batch b;
  for (int k = 0; k < 13; ++k) b.add(2.0 + k, 0.0, 1.0, 0.0, 0.5);  // all separating
  EXPECT_EQ(earliest_contact(b.view(), 3.0).time, kNever);
}

TEST(PairScan, EqualTimesInDifferentLanesKeepTheFirstCandidate) {
  // Nine copies of one approaching pair: every lane of every width holds
  // the same time; the answer is candidate 0. Then only the last one, 8,
  // meets (a tail lane on 4- and 8-wide vectors).
  Batch same;
  for (int k = 0; k < 9; ++k) same.add(3.0, 0.0, -1.0, 0.0, 1.0);
  EarliestContact e = earliest_contact(same.view(), 10.0);
  EXPECT_EQ(e.time, 12.0);
  EXPECT_EQ(e.k, 0u);
  Batch last;
  for (int k = 0; k < 8; ++k) last.add(3.0, 0.0, 1.0, 0.0, 1.0);
  last.add(3.0, 0.0, -1.0, 0.0, 1.0);
  e = earliest_contact(last.view(), 0.0);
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
    const EarliestContact e = earliest_contact(b.view(), 0.0);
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
