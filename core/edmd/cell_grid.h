// The neighbour grid of the event-driven engine.
//
// The box is cut into nx x nz cells; a disk belongs to the cell holding its
// centre, and leaving a cell is an event (kCellLeft/Right/Down/Up), so a disk
// only ever predicts collisions against the disks of the 3 x 3 cells around
// its own: no O(N) work per event.
// The engine moves a disk to the next cell only once its centre is a tiny
// hysteresis (2.5e-10 diameter) beyond the boundary (core/edmd/simulation.cpp), so
// a centre may lie that far outside its cell; the cells' slack covers it.
//
// Geometry. Columns have width cx, rows height cz, both >= the largest
// diameter (times 1 + 1e-9 so that round-off in a centre's position never
// hides a contact two cells away). Column c covers [x0 + c cx, x0 + (c+1) cx);
// row r covers [z0 + r cz, z0 + (r+1) cz). In a direction with walls the
// first and last cells extend to -inf / +inf (there is no crossing out of the
// grid); in a periodic direction the cells tile [0, L) exactly and crossing
// the last boundary wraps around. Row 0's top is placed by the engine just
// above the highest point where a disk can touch the base, so only row-0
// disks look for base contacts.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

namespace gran {

class CellGrid {
 public:
  static constexpr std::uint32_t kNone = 0xffffffffu;

  /// nx columns of width cx from x0, nz rows of height cz from z0, for n disks.
  void build(std::uint32_t n, double x0, double cx, std::uint32_t nx, bool periodic_x,
             double z0, double cz, std::uint32_t nz, bool periodic_z);

  std::uint32_t nx() const { return nx_; }
  std::uint32_t nz() const { return nz_; }
  bool periodic_x() const { return periodic_x_; }
  bool periodic_z() const { return periodic_z_; }
  double x0() const { return x0_; }
  double z0() const { return z0_; }
  double cx() const { return cx_; }
  double cz() const { return cz_; }

  std::uint32_t column_of(double x) const { return clamp_index((x - x0_) / cx_, nx_); }
  std::uint32_t row_of(double z) const { return clamp_index((z - z0_) / cz_, nz_); }
  /// Cells are numbered in 8 x 8 tiles (tile-major, row-major inside a
  /// tile), so that a 3 x 3 neighbourhood mostly lies in one or two tiles:
  /// its cell heads and (the disks being numbered in cell order) its disks
  /// are close in memory.
  std::uint32_t cell_index(std::uint32_t col, std::uint32_t row) const {
    return (((row >> kTileShift) * tiles_x_ + (col >> kTileShift)) << (2 * kTileShift)) |
           ((row & kTileMask) << kTileShift) | (col & kTileMask);
  }
  std::uint32_t column(std::uint32_t cell) const {
    return ((cell >> (2 * kTileShift)) % tiles_x_) * kTile + (cell & kTileMask);
  }
  std::uint32_t row(std::uint32_t cell) const {
    return ((cell >> (2 * kTileShift)) / tiles_x_) * kTile + ((cell >> kTileShift) & kTileMask);
  }
  /// Number of cell slots (padded to whole tiles; slots outside nx x nz stay empty).
  std::uint32_t cell_count() const { return static_cast<std::uint32_t>(head_.size()); }

  /// Left/right boundary of a column, bottom/top of a row (may be +-inf for
  /// the outer cells of a direction with walls).
  double left(std::uint32_t col) const {
    return (col == 0 && !periodic_x_) ? -INFINITY : x0_ + col * cx_;
  }
  double right(std::uint32_t col) const {
    return (col + 1 == nx_ && !periodic_x_) ? INFINITY : x0_ + (col + 1) * cx_;
  }
  double bottom(std::uint32_t row) const {
    return (row == 0 && !periodic_z_) ? -INFINITY : z0_ + row * cz_;
  }
  double top(std::uint32_t row) const {
    return (row + 1 == nz_ && !periodic_z_) ? INFINITY : z0_ + (row + 1) * cz_;
  }

  void insert(std::uint32_t i, std::uint32_t cell);
  void remove(std::uint32_t i);
  void move(std::uint32_t i, std::uint32_t cell) {
    remove(i);
    insert(i, cell);
  }
  std::uint32_t cell_of(std::uint32_t i) const { return cell_[i]; }
  std::uint32_t head(std::uint32_t cell) const { return head_[cell]; }
  std::uint32_t next(std::uint32_t i) const { return next_[i]; }

  /// The neighbour walk of the engine (prediction, placement, invariants)
  /// visits the 3 x 3 cells around a disk's, rows -1..1 outer, columns -1..1
  /// inner, each cell's list in order (the order decides ties between equal
  /// event times, so it is part of the engine's bits):
  ///   for (int dr = -1; dr <= 1; ++dr) {
  ///     int rr, wrap_z;
  ///     if (!neighbour_row(row, dr, rr, wrap_z)) continue;
  ///     for (int dc = -1; dc <= 1; ++dc) {
  ///       int cc, wrap_x;
  ///       if (!neighbour_column(col, dc, cc, wrap_x)) continue;
  ///       for (j = head(cell_index(cc, rr)); j != kNone; j = next(j)) ...
  /// The engine's predict_scan() writes the loops itself: a callback per
  /// neighbour cost it 8-20 % (docs/architecture.md). These two decide which
  /// cells exist: false off the edge of a closed box; in a periodic one the
  /// index wraps and wrap = -1 (reached across the low edge: a disk listed
  /// there lies, seen from here, one box length below) or +1, else 0.
  bool neighbour_row(std::uint32_t row, int dr, int& rr, int& wrap) const {
    return wrap_index(static_cast<int>(row) + dr, nz_, periodic_z_, rr, wrap);
  }
  bool neighbour_column(std::uint32_t col, int dc, int& cc, int& wrap) const {
    return wrap_index(static_cast<int>(col) + dc, nx_, periodic_x_, cc, wrap);
  }

  /// The same walk for the callers off the hot path (placement, the
  /// invariants, the density the adaptive side sees): f(cc, rr, wrap_x,
  /// wrap_z) for the column and row of each of the 3 x 3 cells around (col,
  /// row) that exists, in the order above. predict_scan() keeps the loops written out (see above).
  template <class F>
  void for_each_neighbour_cell(std::uint32_t col, std::uint32_t row, F&& f) const {
    for (int dr = -1; dr <= 1; ++dr) {
      int rr = 0, wrap_z = 0;
      if (!neighbour_row(row, dr, rr, wrap_z)) continue;
      for (int dc = -1; dc <= 1; ++dc) {
        int cc = 0, wrap_x = 0;
        if (!neighbour_column(col, dc, cc, wrap_x)) continue;
        f(static_cast<std::uint32_t>(cc), static_cast<std::uint32_t>(rr), wrap_x, wrap_z);
      }
    }
  }

  std::size_t memory_bytes() const;

 private:
  static bool wrap_index(int k, std::uint32_t n, bool periodic, int& out, int& wrap) {
    wrap = 0;
    out = k;
    if (k >= 0 && k < static_cast<int>(n)) return true;
    if (!periodic) return false;
    wrap = k < 0 ? -1 : 1;
    out = k - wrap * static_cast<int>(n);
    return true;
  }
  static std::uint32_t clamp_index(double u, std::uint32_t n) {
    if (!(u > 0.0)) return 0;
    if (u >= static_cast<double>(n)) return n - 1;
    return static_cast<std::uint32_t>(u);
  }

  static constexpr std::uint32_t kTileShift = 3;
  static constexpr std::uint32_t kTile = 1u << kTileShift;
  static constexpr std::uint32_t kTileMask = kTile - 1;
  std::uint32_t nx_ = 1, nz_ = 1, tiles_x_ = 1;
  bool periodic_x_ = false, periodic_z_ = false;
  double x0_ = 0.0, z0_ = 0.0, cx_ = 1.0, cz_ = 1.0;
  std::vector<std::uint32_t> head_;
  std::vector<std::uint32_t> next_, cell_;  ///< singly linked cell lists
};

}  // namespace gran
