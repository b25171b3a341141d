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
  // negative, 0/0): the masks below replace it, nothing traps.
  const V root = hn::Div(c, hn::Sub(hn::Sqrt(disc), b));
  V dt = hn::IfThenElse(hn::Lt(disc, zero), never, root);
  dt = hn::IfThenElse(hn::Le(c, zero), zero, dt);
  dt = hn::IfThenElse(hn::Ge(b, zero), never, dt);
  return hn::Add(t0, dt);
}

EarliestContact EarliestContactImpl(const PairBatch& batch, double t0_scalar) {
  const hn::ScalableTag<double> d;
  using V = hn::Vec<decltype(d)>;
  const std::size_t lanes = hn::Lanes(d);
  const V t0 = hn::Set(d, t0_scalar);
  const V never = hn::Set(d, kNever);
  const V step = hn::Set(d, static_cast<double>(lanes));
  // Per lane: the earliest time and the first index reaching it (indices
  // as doubles, exact below 2^53).
  V best = never;
  V best_k = hn::Zero(d);
  V k = hn::Iota(d, 0.0);
  std::size_t i = 0;
  for (; i + lanes <= batch.n; i += lanes) {
    const V te = contact_times(d, hn::LoadU(d, batch.dx + i), hn::LoadU(d, batch.dz + i),
                               hn::LoadU(d, batch.dvx + i), hn::LoadU(d, batch.dvz + i),
                               hn::LoadU(d, batch.contact + i), t0);
    const auto earlier = hn::Lt(te, best);  // strict: the first index keeps a tie
    best = hn::IfThenElse(earlier, te, best);
    best_k = hn::IfThenElse(earlier, k, best_k);
    k = hn::Add(k, step);
  }
  if (i < batch.n) {
    const auto in = hn::FirstN(d, batch.n - i);
    V te =
        contact_times(d, hn::MaskedLoad(in, d, batch.dx + i), hn::MaskedLoad(in, d, batch.dz + i),
                      hn::MaskedLoad(in, d, batch.dvx + i), hn::MaskedLoad(in, d, batch.dvz + i),
                      hn::MaskedLoad(in, d, batch.contact + i), t0);
    te = hn::IfThenElse(in, te, never);
    const auto earlier = hn::Lt(te, best);
    best = hn::IfThenElse(earlier, te, best);
    best_k = hn::IfThenElse(earlier, k, best_k);
  }
  // The earliest over the lanes; among the lanes that reach it, the first
  // index (each lane holds its own first).
  const V time = hn::MinOfLanes(d, best);
  const V first = hn::MinOfLanes(d, hn::IfThenElse(hn::Eq(best, time), best_k, hn::Set(d, 9e15)));
  EarliestContact out;
  out.time = hn::GetLane(time);
  out.k = out.time == kNever ? 0 : static_cast<std::size_t>(hn::GetLane(first));
  return out;
}

std::int64_t TargetImpl() {
  return HWY_TARGET;
}

}  // namespace HWY_NAMESPACE
}  // namespace gran
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace gran {

HWY_EXPORT(EarliestContactImpl);
HWY_EXPORT(TargetImpl);

EarliestContact earliest_contact(const PairBatch& batch, double t0) {
  return HWY_DYNAMIC_DISPATCH(EarliestContactImpl)(batch, t0);
}

const char* pair_scan_target() {
  return hwy::TargetName(HWY_DYNAMIC_DISPATCH(TargetImpl)());
}

}  // namespace gran
#endif  // HWY_ONCE
