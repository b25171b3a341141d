// core/edmd/cell_grid.h on its own: the tiled cell numbering is a bijection
// onto (column, row); a position falls in the cell whose bounds hold it
// (the outer cells of a walled direction reach to infinity); the cell lists
// hold exactly the disks put in them, through inserts, moves and removals;
// the neighbour walk sees the 3 x 3 cells, wrapping in a periodic direction
// and stopping at a wall.
#include "core/edmd/cell_grid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <vector>

namespace gran {
namespace {

TEST(CellGrid, NumbersEveryCellOnceAndBack) {
  CellGrid g;
  g.build(1, 0.0, 1.0, 19, false, 0.0, 1.0, 11, false);  // not whole tiles
  std::set<std::uint32_t> seen;
  for (std::uint32_t r = 0; r < g.nz(); ++r) {
    for (std::uint32_t c = 0; c < g.nx(); ++c) {
      const std::uint32_t cell = g.cell_index(c, r);
      ASSERT_LT(cell, g.cell_count());
      EXPECT_TRUE(seen.insert(cell).second) << c << "," << r;
      EXPECT_EQ(g.column(cell), c);
      EXPECT_EQ(g.row(cell), r);
    }
  }
  EXPECT_EQ(seen.size(), 19u * 11u);
}

TEST(CellGrid, APositionLiesInTheCellOfItsBounds) {
  CellGrid g;
  g.build(1, 0.0, 0.5, 8, false, -0.2, 0.7, 5, false);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> x(-1.0, 5.0), z(-1.0, 4.5);
  for (int k = 0; k < 10000; ++k) {
    const double px = x(rng), pz = z(rng);
    const std::uint32_t c = g.column_of(px), r = g.row_of(pz);
    EXPECT_LE(g.left(c), px);
    EXPECT_LT(px, g.right(c));
    EXPECT_LE(g.bottom(r), pz);
    EXPECT_LT(pz, g.top(r));
  }
  EXPECT_EQ(g.left(0), -INFINITY);
  EXPECT_EQ(g.top(4), INFINITY);
  CellGrid p;
  p.build(1, 0.0, 0.5, 8, true, 0.0, 0.5, 8, true);
  EXPECT_EQ(p.left(0), 0.0);
  EXPECT_EQ(p.right(7), 4.0);
}

TEST(CellGrid, ListsHoldExactlyTheirDisks) {
  CellGrid g;
  const std::uint32_t n = 200;
  g.build(n, 0.0, 1.0, 10, false, 0.0, 1.0, 10, false);
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<std::uint32_t> cell_pick(0, 99);
  std::vector<std::uint32_t> where(n);
  auto cell_at = [&](std::uint32_t k) { return g.cell_index(k % 10, k / 10); };
  for (std::uint32_t i = 0; i < n; ++i) {
    where[i] = cell_at(cell_pick(rng));
    g.insert(i, where[i]);
  }
  for (int step = 0; step < 5000; ++step) {
    const std::uint32_t i = rng() % n;
    where[i] = cell_at(cell_pick(rng));
    g.move(i, where[i]);
  }
  std::vector<int> listed(n, 0);
  for (std::uint32_t k = 0; k < 100; ++k) {
    const std::uint32_t cell = cell_at(k);
    for (std::uint32_t j = g.head(cell); j != CellGrid::kNone; j = g.next(j)) {
      ++listed[j];
      EXPECT_EQ(where[j], cell);
      EXPECT_EQ(g.cell_of(j), cell);
    }
  }
  for (std::uint32_t i = 0; i < n; ++i) EXPECT_EQ(listed[i], 1) << i;
  g.remove(7);
  for (std::uint32_t j = g.head(where[7]); j != CellGrid::kNone; j = g.next(j)) EXPECT_NE(j, 7u);
}

TEST(CellGrid, TheNeighbourWalkWrapsOnlyWherePeriodic) {
  CellGrid walled, periodic;
  walled.build(1, 0.0, 1.0, 5, false, 0.0, 1.0, 5, false);
  periodic.build(1, 0.0, 1.0, 5, true, 0.0, 1.0, 5, true);
  int cc = 0, wrap = 0;
  EXPECT_FALSE(walled.neighbour_column(0, -1, cc, wrap));
  EXPECT_FALSE(walled.neighbour_column(4, +1, cc, wrap));
  ASSERT_TRUE(walled.neighbour_column(2, +1, cc, wrap));
  EXPECT_EQ(cc, 3);
  EXPECT_EQ(wrap, 0);
  ASSERT_TRUE(periodic.neighbour_column(0, -1, cc, wrap));
  EXPECT_EQ(cc, 4);
  EXPECT_EQ(wrap, -1);
  ASSERT_TRUE(periodic.neighbour_row(4, +1, cc, wrap));
  EXPECT_EQ(cc, 0);
  EXPECT_EQ(wrap, +1);
  // A corner of the walled grid has 4 cells around it (itself included),
  // an inner cell 9; every cell of the periodic one 9.
  auto count = [](const CellGrid& g, std::uint32_t c, std::uint32_t r) {
    int n = 0;
    for (int dr = -1; dr <= 1; ++dr) {
      int rr, wz;
      if (!g.neighbour_row(r, dr, rr, wz)) continue;
      for (int dc = -1; dc <= 1; ++dc) {
        int cx, wx;
        if (g.neighbour_column(c, dc, cx, wx)) ++n;
      }
    }
    return n;
  };
  EXPECT_EQ(count(walled, 0, 0), 4);
  EXPECT_EQ(count(walled, 2, 2), 9);
  EXPECT_EQ(count(periodic, 0, 0), 9);
}

}  // namespace
}  // namespace gran
