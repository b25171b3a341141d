// Compiled once per instruction set by Highway's foreach_target.h (see
// pair_scan.h); built with -ffp-contract=off (core/edmd/CMakeLists.txt).
#include "core/edmd/pair_scan.h"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "core/edmd/pair_scan.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
// foreach_target.h must come first: it includes this file once per target.
#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace gran {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// disk_disk() of predict.h, lane by lane, as t0 + dt (kNever: +inf).
template <class D, class V>
HWY_INLINE V contact_times(D d, V dx, V dz, V dvx, V dvz, V contact, V t0) {
  const V zero = hn::Zero(d);
  const V never = hn::Set(d, kNever);
  const V b = hn::Add(hn::Mul(dx, dvx), hn::Mul(dz, dvz));
  const V c = hn::Sub(hn::Add(hn::Mul(dx, dx), hn::Mul(dz, dz)), hn::Mul(contact, contact));
  const V a = hn::Add(hn::Mul(dvx, dvx), hn::Mul(dvz, dvz));
  const V disc = hn::Sub(hn::Mul(b, b), hn::Mul(a, c));
  // Lanes that a branch of disk_disk() leaves compute garbage (a sqrt of a
  // negative, 0/0): the masks below replace it, nothing traps. (Skipping
  // the sqrt and the division in vectors where no lane needs them was
  // measured 14 % slower on panels4-C: the branch is mispredicted.)
  const V root = hn::Div(c, hn::Sub(hn::Sqrt(disc), b));
  V dt = hn::IfThenElse(hn::Lt(disc, zero), never, root);
  dt = hn::IfThenElse(hn::Le(c, zero), zero, dt);
  dt = hn::IfThenElse(hn::Ge(b, zero), never, dt);
  return hn::Add(t0, dt);
}

// The per-lane earliest (best, best_k) reduced to the earliest over the
// lanes and the first index reaching it (each lane holds its own first).
// No candidate at all is answered first: Highway 1.0's MinOfLanes on its
// EMU128 target (the portable one clang builds) starts from the largest
// finite double, so a vector of kNever came back as 1.8e308. (Reducing the
// stored lanes by hand instead made panels4-C 1.14x slower.)
template <class D, class V>
HWY_INLINE EarliestContact reduce_earliest(D d, V best, V best_k) {
  const V never = hn::Set(d, kNever);
  if (hn::AllTrue(d, hn::Eq(best, never))) return {};
  const V time = hn::MinOfLanes(d, best);
  const V first = hn::MinOfLanes(d, hn::IfThenElse(hn::Eq(best, time), best_k, hn::Set(d, 9e15)));
  EarliestContact out;
  out.time = hn::GetLane(time);
  out.k = static_cast<std::size_t>(hn::GetLane(first));
  return out;
}

EarliestContact EarliestContactAllImpl(const TrajectoryArrays& all, const ScanDisk& disk,
                                       double t_now_scalar, double g_scalar) {
  const hn::ScalableTag<double> d;
  using V = hn::Vec<decltype(d)>;
  const std::size_t lanes = hn::Lanes(d);
  const V t_now = hn::Set(d, t_now_scalar);
  const V g = hn::Set(d, g_scalar);
  const V half_g = hn::Set(d, 0.5 * g_scalar);  // state_at()'s 0.5 * g, rounded alike
  const V kx = hn::Set(d, disk.x), kz = hn::Set(d, disk.z);
  const V kvx = hn::Set(d, disk.vx), kvz = hn::Set(d, disk.vz), kr = hn::Set(d, disk.r);
  const V self = hn::Set(d, static_cast<double>(disk.self));
  const V never = hn::Set(d, kNever);
  const V step = hn::Set(d, static_cast<double>(lanes));
  V best = never;
  V best_k = hn::Zero(d);
  V k = hn::Iota(d, 0.0);
  const V n = hn::Set(d, static_cast<double>(all.n));
  // Whole vectors up to n rounded up: the arrays are padded (kTrajectoryPad)
  // and a lane from n on is never a candidate. (Not MaskedLoad: Highway
  // 1.0's on SSE4 and AVX2 loads the whole vector and masks after, reading
  // past unpadded arrays; nor a copy of the tail: that made panels4-C 1.3x
  // slower.) A lane: the partner moved to t_now as System::state_at() does,
  // the offsets predict_scan() gathers, disk_disk()'s root; never for the
  // disk itself.
  for (std::size_t i = 0; i < all.n; i += lanes) {
    const V x = hn::LoadU(d, all.x + i), z = hn::LoadU(d, all.z + i);
    const V vx = hn::LoadU(d, all.vx + i), vz = hn::LoadU(d, all.vz + i);
    const V dt = hn::Sub(t_now, hn::LoadU(d, all.t + i));
    const V ox = hn::Add(x, hn::Mul(vx, dt));
    const V oz = hn::Add(z, hn::Mul(hn::Sub(vz, hn::Mul(half_g, dt)), dt));
    const V ovz = hn::Sub(vz, hn::Mul(g, dt));
    V te = contact_times(d, hn::Sub(ox, kx), hn::Sub(oz, kz), hn::Sub(vx, kvx), hn::Sub(ovz, kvz),
                         hn::Add(kr, hn::LoadU(d, all.r + i)), t_now);
    te = hn::IfThenElse(hn::Or(hn::Eq(k, self), hn::Ge(k, n)), never, te);
    const auto earlier = hn::Lt(te, best);
    best = hn::IfThenElse(earlier, te, best);
    best_k = hn::IfThenElse(earlier, k, best_k);
    k = hn::Add(k, step);
  }
  return reduce_earliest(d, best, best_k);
}

std::int64_t TargetImpl() {
  return HWY_TARGET;
}

}  // namespace HWY_NAMESPACE
}  // namespace gran
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace gran {

HWY_EXPORT(EarliestContactAllImpl);
HWY_EXPORT(TargetImpl);

EarliestContact earliest_contact_all(const TrajectoryArrays& all, const ScanDisk& disk,
                                     double t_now, double g) {
  return HWY_DYNAMIC_DISPATCH(EarliestContactAllImpl)(all, disk, t_now, g);
}

const char* pair_scan_target() {
  return hwy::TargetName(HWY_DYNAMIC_DISPATCH(TargetImpl)());
}

}  // namespace gran
#endif  // HWY_ONCE
