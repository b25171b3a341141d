// The disk-disk tests of one prediction in one pass over structure-of-arrays
// data, with SIMD chosen at run time (Google Highway: libhwy-dev).
//
// A prediction tests its disk against every candidate of its neighbourhood.
// Written as a loop of disk_disk() calls, each test is a chain of branches
// (approaching? overlapping? a miss?) that the CPU mispredicts about half
// the time. Here the caller first gathers the candidates' offsets and
// relative velocities into arrays; earliest_contact() then computes every
// candidate's root with the same operations as disk_disk(), lane by lane,
// selects with masks instead of branches, and keeps the earliest.
//
// Same result as the scalar loop, bit for bit: each lane performs
// disk_disk()'s IEEE operations in its order (sqrt and division are
// correctly rounded in every instruction set; the file is compiled with
// -ffp-contract=off, so no multiply-add is fused), compares t0 + dt as the
// loop does, and at equal times keeps the first candidate, as the loop's
// strict "earlier than" does. tests/edmd/pair_scan_test.cpp holds this
// against disk_disk() on random, grazing, touching and tied candidates.
//
// Why Highway and not xsimd (both are Debian packages): Highway compiles the
// kernel once per instruction set (SSE2/SSSE3/SSE4, AVX2, AVX-512) and picks
// the best one the machine has when first called, so one portable binary
// uses AVX-512 where it exists. xsimd 8 picks its instruction set when
// compiling (-march), which a package built for any x86-64 cannot do.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/util/never.h"

namespace gran {

/// The candidates of one prediction: partner minus disk, offsets dx, dz and
/// relative velocity dvx, dvz, and the contact distance (sum of radii).
struct PairBatch {
  const double* dx = nullptr;
  const double* dz = nullptr;
  const double* dvx = nullptr;
  const double* dvz = nullptr;
  const double* contact = nullptr;
  std::size_t n = 0;
};

/// The earliest contact of a batch: the time t0 + dt and the candidate.
struct EarliestContact {
  double time = kNever;  ///< kNever when no candidate meets the disk
  std::size_t k = 0;     ///< index into the batch; the first one at that time
};

/// The earliest t0 + disk_disk(dx[k], dz[k], dvx[k], dvz[k], contact[k])
/// over the batch, and the first k that reaches it.
EarliestContact earliest_contact(const PairBatch& batch, double t0);

/// The instruction set earliest_contact() runs with on this machine.
const char* pair_scan_target();

}  // namespace gran
