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
  cell_.assign(n, kNone);
}

void CellGrid::insert(std::uint32_t i, std::uint32_t cell) {
  next_[i] = head_[cell];
  head_[cell] = i;
  cell_[i] = cell;
}

void CellGrid::remove(std::uint32_t i) {
  const std::uint32_t c = cell_[i];
  if (c == kNone) return;
  // Singly linked: the link that points at i is found from the cell's head.
  // A cell holds about one disk and a third on average (the adaptive side
  // aims at 0.35 cellmates), so the walk is short, and a disk costs 4 bytes
  // less than with a back link.
  std::uint32_t* link = &head_[c];
  while (*link != i) {
    if (*link == kNone) return;  // not in its cell's list (never, the grid is consistent)
    link = &next_[*link];
  }
  *link = next_[i];
  next_[i] = kNone;
  cell_[i] = kNone;
}

std::size_t CellGrid::memory_bytes() const {
  return (head_.capacity() + next_.capacity() + cell_.capacity()) *
         sizeof(std::uint32_t);
}

}  // namespace gran
