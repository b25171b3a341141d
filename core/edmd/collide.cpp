// Collision rules that need the barrier geometry; the rest is inline in
// core/edmd/collide.h (derivations there).
#include "core/edmd/collide.h"

namespace gran {

void collide_barrier(const BarrierGeom& barrier, BarrierPart part, double x, double z, double& vx,
                     double& vz) {
  switch (part) {
    case BarrierPart::kNone: return;
    case BarrierPart::kLeftFace:
      if (vx > 0.0) {
        reflect_wall(vx);
      }
      return;
    case BarrierPart::kRightFace:
      if (vx < 0.0) {
        reflect_wall(vx);
      }
      return;
    case BarrierPart::kTop:
      if (vz < 0.0) {
        reflect_wall(vz);
      }
      return;
    case BarrierPart::kLeftCorner:
    case BarrierPart::kRightCorner:
    case BarrierPart::kTopEnd: {
      double px = 0.0, pz = 0.0;
      barrier_point(barrier, part, px, pz);
      reflect_point(x, z, px, pz, vx, vz);
      return;
    }
  }
}

}  // namespace gran
