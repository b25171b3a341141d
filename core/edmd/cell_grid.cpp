#include "core/edmd/cell_grid.h"

namespace gran {

void CellGrid::build(std::uint32_t n, double x0, double cx, std::uint32_t nx, bool periodic_x,
                     double z0, double cz, std::uint32_t nz, bool periodic_z) {
  x0_ = x0;
  cx_ = cx;
  nx_ = nx;
  periodic_x_ = periodic_x;
  z0_ = z0;
  cz_ = cz;
  nz_ = nz;
  periodic_z_ = periodic_z;
  tiles_x_ = (nx + kTileMask) >> kTileShift;
  const std::uint32_t tiles_z = (nz + kTileMask) >> kTileShift;
  head_.assign(static_cast<std::size_t>(tiles_x_) * tiles_z * kTile * kTile, kNone);
  next_.assign(n, kNone);
  prev_.assign(n, kNone);
  cell_.assign(n, kNone);
}

void CellGrid::insert(std::uint32_t i, std::uint32_t cell) {
  const std::uint32_t h = head_[cell];
  next_[i] = h;
  prev_[i] = kNone;
  if (h != kNone) prev_[h] = i;
  head_[cell] = i;
  cell_[i] = cell;
}

void CellGrid::remove(std::uint32_t i) {
  const std::uint32_t c = cell_[i];
  if (c == kNone) return;
  if (prev_[i] != kNone) {
    next_[prev_[i]] = next_[i];
  } else {
    head_[c] = next_[i];
  }
  if (next_[i] != kNone) prev_[next_[i]] = prev_[i];
  next_[i] = prev_[i] = kNone;
  cell_[i] = kNone;
}

std::size_t CellGrid::memory_bytes() const {
  return (head_.capacity() + next_.capacity() + prev_.capacity() + cell_.capacity()) *
         sizeof(std::uint32_t);
}

}  // namespace gran
