// The disk-disk tests of one prediction against every other disk in one
// pass over structure-of-arrays data, with SIMD chosen at run time (Google
// Highway: libhwy-dev). The engine uses it when few disks share a closed box
// (no grid: every pair is tested, and there are no cell crossings).
//
// Written as a loop of state_at() and disk_disk() calls, each test is a
// chain of branches (approaching? overlapping? a miss?) that the CPU
// mispredicts about half the time, after a gather through the 48-byte
// records. Here the trajectories are arrays: earliest_contact_all() moves
// every candidate to now on its parabola and computes its root with the
// same operations as disk_disk(), lane by lane, selects with masks instead
// of branches, and keeps the earliest.
//
// Same result as the scalar loop, bit for bit: each lane performs
// state_at()'s and disk_disk()'s IEEE operations in their order (sqrt and
// division are correctly rounded in every instruction set; the file is
// compiled with -ffp-contract=off, so no multiply-add is fused), compares
// t_now + dt as the loop does, and at equal times keeps the first candidate,
// as the loop's strict "earlier than" does. tests/edmd/pair_scan_test.cpp
// holds this against the loop on random, grazing, touching and tied
// candidates, on every instruction set the machine has.
//
// Why Highway and not xsimd (both are Debian packages): Highway compiles the
// kernel once per instruction set (SSSE3, SSE4, AVX2, AVX-512) and picks the
// best one the machine has when first called, so one portable binary uses
// AVX-512 where it exists. xsimd 8 picks its instruction set when compiling
// (-march), which a package built for any x86-64 cannot do.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/util/never.h"

namespace gran {

/// The earliest contact: its time t_now + dt and the partner.
struct EarliestContact {
  double time = kNever;  ///< kNever when no candidate meets the disk
  std::size_t k = 0;     ///< the partner's index; the first one at that time
};

/// The arrays of TrajectoryArrays are padded: readable up to n rounded up to
/// a multiple of this (more doubles than any x86 vector holds), so that the
/// last vector is a whole load. What the padding holds is never a candidate.
inline constexpr std::size_t kTrajectoryPad = 16;
inline constexpr std::size_t padded_size(std::size_t n) {
  return (n + kTrajectoryPad - 1) / kTrajectoryPad * kTrajectoryPad;
}

/// Every disk's trajectory as structure of arrays: the state at the disk's
/// own time t (as System::kin holds it) and its radius, each array padded
/// to padded_size(n). The engine keeps this copy when it tests all pairs (a
/// box with no grid to speak of).
struct TrajectoryArrays {
  const double* x = nullptr;
  const double* z = nullptr;
  const double* vx = nullptr;
  const double* vz = nullptr;
  const double* t = nullptr;
  const double* r = nullptr;
  std::size_t n = 0;
};

/// The disk being predicted: its state at t_now, its radius and its index
/// (which is no candidate of its own).
struct ScanDisk {
  double x = 0.0, z = 0.0, vx = 0.0, vz = 0.0, r = 0.0;
  std::size_t self = 0;
};

/// The earliest contact of `disk` with every other disk of `all` (self
/// may be >= all.n: then none is left out), each moved to t_now on its
/// parabola as System::state_at() does (gravity g), with disk_disk()'s root
/// on the offsets partner minus disk: the same as that loop in index order,
/// bit for bit.
EarliestContact earliest_contact_all(const TrajectoryArrays& all, const ScanDisk& disk,
                                     double t_now, double g);

/// The instruction set earliest_contact_all() runs with on this machine.
const char* pair_scan_target();

}  // namespace gran
