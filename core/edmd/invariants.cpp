#include "core/edmd/invariants.h"
#include "core/util/format.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace gran {

namespace {

std::string mismatch(const char* what, std::uint32_t i, double a, double b) {
  return std::string(what) + " (disk " + std::to_string(i) + "): " + shortest(a) + " vs " +
         shortest(b);
}

// Distance from (x, z) to the barrier rectangle |x - xb| <= w/2, z <= h.
double barrier_distance(const BarrierGeom& b, double x, double z) {
  const double half = 0.5 * b.thickness;
  const double dx = std::max(std::fabs(x - b.x) - half, 0.0);
  const double dz = std::max(z - b.height, 0.0);
  return std::sqrt(dx * dx + dz * dz);
}

}  // namespace

std::vector<std::string> check_invariants(const EngineView& v, double tol) {
  std::vector<std::string> out;
  const System& sys = *v.sys;
  const CellGrid& grid = *v.grid;
  const std::vector<EventRecord>& ev = *v.events;
  const std::uint32_t n = sys.size();
  const double t = v.t_now;
  const std::size_t kMax = 50;  // report at most this many lines
  auto add = [&](std::string s) {
    if (out.size() < kMax) out.push_back(std::move(s));
  };

  if (t < v.t_previous_check) add(mismatch("time went backwards", 0, t, v.t_previous_check));
  if (!v.queue->check()) add("event queue structure broken");
  if (ev.size() != n || v.queue->size() != n) add("event table size differs from disk count");

  for (std::uint32_t i = 0; i < n && i < ev.size(); ++i) {
    if (sys.kin[i].t > t) add(mismatch("local time ahead of the clock", i, sys.kin[i].t, t));
    const Event e = ev[i].at(v.queue->time_of(i));  // the queue keeps the time
    if (e.time < t) add(mismatch("event scheduled in the past", i, e.time, t));
    if (e.kind == EventKind::kDiskDisk && (e.j >= n || e.j == i)) {
      add(mismatch("disk-disk event with a bad partner", i, e.j, n));
    }
    if (e.kind == EventKind::kBase && !std::isfinite(e.base_velocity)) {
      add(mismatch("base contact with a base velocity not finite", i, e.base_velocity, 0));
    }
    const Kinematics k = sys.state_at(i, t);
    const double r = sys.radius(i);
    const double slack = tol * r + 1e-12;
    if (!std::isfinite(k.x) || !std::isfinite(k.z) || !std::isfinite(k.vx) ||
        !std::isfinite(k.vz)) {
      add(mismatch("non-finite state", i, k.x, k.z));
      continue;
    }
    // Walls, base, barriers.
    if (!v.periodic_x) {
      if (k.x < r - slack) add(mismatch("through the left wall", i, k.x, r));
      if (k.x > v.box_width - r + slack) add(mismatch("through the right wall", i, k.x, v.box_width - r));
    }
    if (!v.periodic_z) {
      if (k.z > v.box_height - r + slack) add(mismatch("through the top wall", i, k.z, v.box_height - r));
      if (v.base != nullptr) {
        const double zb = v.base->z(t) + r;
        if (k.z < zb - slack * 10) add(mismatch("below the base", i, k.z, zb));
      }
    }
    if (v.barriers != nullptr) {
      for (const BarrierGeom& b : *v.barriers) {
        const double d = barrier_distance(b, k.x, k.z);
        if (d < r - slack) add(mismatch("overlaps a barrier", i, d, r));
      }
    }
    // Grid membership: the centre lies in its cell (within tolerance).
    const std::uint32_t cell = grid.cell_of(i);
    if (cell == CellGrid::kNone) {
      add(mismatch("not in any cell", i, 0, 0));
      continue;
    }
    const std::uint32_t col = grid.column(cell), row = grid.row(cell);
    const double cs = tol * grid.cx() + 1e-12;
    double xw = k.x;
    if (v.periodic_x) xw -= v.box_width * std::floor(xw / v.box_width);
    if (v.periodic_x && col == 0 && xw > v.box_width - cs) xw -= v.box_width;
    if (v.periodic_x && col + 1 == grid.nx() && xw < cs) xw += v.box_width;
    if (xw < grid.left(col) - cs || xw > grid.right(col) + cs) {
      add(mismatch("centre outside its cell column", i, xw, grid.left(col)));
    }
    double zw = k.z;
    if (v.periodic_z) zw -= v.box_height * std::floor(zw / v.box_height);
    if (v.periodic_z && row == 0 && zw > v.box_height - cs) zw -= v.box_height;
    if (v.periodic_z && row + 1 == grid.nz() && zw < cs) zw += v.box_height;
    if (zw < grid.bottom(row) - cs || zw > grid.top(row) + cs) {
      add(mismatch("centre outside its cell row", i, zw, grid.bottom(row)));
    }
  }

  // Cell lists: every listed disk says it is in that cell; all disks listed.
  std::uint32_t listed = 0;
  for (std::uint32_t c = 0; c < grid.cell_count(); ++c) {
    for (std::uint32_t i = grid.head(c); i != CellGrid::kNone; i = grid.next(i)) {
      if (i >= n || grid.cell_of(i) != c) {
        add(mismatch("cell list inconsistent", i, c, 0));
        break;
      }
      if (++listed > n) break;
    }
  }
  if (listed != n) add(mismatch("cell lists hold a different number of disks", 0, listed, n));

  // Overlaps between disks in neighbouring cells.
  for (std::uint32_t i = 0; i < n; ++i) {
    const Kinematics a = sys.state_at(i, t);
    const std::uint32_t cell = grid.cell_of(i);
    if (cell == CellGrid::kNone) continue;
    auto check_cell = [&](std::uint32_t cc, std::uint32_t rr, int, int) {
      for (std::uint32_t j = grid.head(grid.cell_index(cc, rr)); j != CellGrid::kNone;
           j = grid.next(j)) {
        if (j <= i) continue;
        const Kinematics b = sys.state_at(j, t);
        double dx = b.x - a.x, dz = b.z - a.z;
        if (v.periodic_x) dx -= v.box_width * std::round(dx / v.box_width);
        if (v.periodic_z) dz -= v.box_height * std::round(dz / v.box_height);
        const double contact = sys.radius(i) + sys.radius(j);
        const double d = std::sqrt(dx * dx + dz * dz);
        if (d < contact * (1.0 - tol)) {
          add("disks " + std::to_string(i) + " and " + std::to_string(j) + " overlap: distance " +
              shortest(d) + " < contact " + shortest(contact));
        }
      }
    };
    grid.for_each_neighbour_cell(grid.column(cell), grid.row(cell), check_cell);
  }
  return out;
}

}  // namespace gran
