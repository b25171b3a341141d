// Placement of the initial state (Simulation::Impl::place_initial).
//
// INITIAL STATE
// std::mt19937_64 seeded with config.seed; uniforms from its top 53 bits;
// normals by Box-Muller (not std::normal_distribution, whose algorithm is
// implementation-defined). Species are shuffled, positions are random
// sequential placement without overlap (or a square lattice), velocities
// Maxwellian with each component of variance T/m, so <m v^2/2> = T in 2D.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core/edmd/simulation_impl.h"
#include "core/util/format.h"

namespace gran {

namespace {

// Uniform in [0, 1) from the top 53 bits.
inline double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// Standard normal by Box-Muller (both values used).
struct NormalSampler {
  bool has_spare = false;
  double spare = 0.0;
  double operator()(std::mt19937_64& rng) {
    if (has_spare) {
      has_spare = false;
      return spare;
    }
    double u1 = 0.0;
    do {
      u1 = uniform01(rng);
    } while (u1 <= 0.0);
    const double u2 = uniform01(rng);
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 2.0 * M_PI * u2;
    spare = r * std::sin(a);
    has_spare = true;
    return r * std::cos(a);
  }
};

}  // namespace

void Simulation::Impl::place_initial() {
  std::mt19937_64 rng(cfg.seed);
  NormalSampler normal;
  const std::uint32_t n = sys.size();
  // Species, shuffled (Fisher-Yates).
  std::vector<std::uint16_t> sp;
  for (std::size_t s = 0; s < cfg.species.size(); ++s) {
    for (int k = 0; k < cfg.species[s].count; ++k) sp.push_back(static_cast<std::uint16_t>(s));
  }
  for (std::uint32_t i = n; i > 1; --i) {
    const std::uint32_t j = static_cast<std::uint32_t>(uniform01(rng) * i);
    std::swap(sp[i - 1], sp[std::min(j, i - 1)]);
  }
  for (std::uint32_t i = 0; i < n; ++i) sys.kin[i].species = sp[i];

  const double lx = cfg.box.width, lz = cfg.box.height;
  const double z_floor = has_base ? base.z_max() : 0.0;
  auto fits = [&](std::uint32_t i, double x, double z) {
    const double r = sys.radius(i);
    if (!cfg.box.periodic_x && (x < r || x > lx - r)) return false;
    if (!cfg.box.periodic_z && (z < z_floor + r * (1 + 1e-9) || z > lz - r)) return false;
    for (const BarrierGeom& b : barriers) {
      const double dx = std::max(std::fabs(x - b.x) - 0.5 * b.thickness, 0.0);
      const double dz = std::max(z - b.height, 0.0);
      if (dx * dx + dz * dz < r * r * (1 + 1e-9)) return false;
    }
    const std::uint32_t cell = cell_for(x, z);
    bool clear = true;
    auto check_cell = [&](std::uint32_t cc, std::uint32_t rr, int, int) {
      for (std::uint32_t j = grid.head(grid.cell_index(cc, rr)); clear && j != CellGrid::kNone;
           j = grid.next(j)) {
        double dx = sys.kin[j].x - x, dz = sys.kin[j].z - z;
        if (cfg.box.periodic_x) dx -= lx * std::round(dx / lx);
        if (cfg.box.periodic_z) dz -= lz * std::round(dz / lz);
        const double c = (r + sys.radius(j)) * (1 + 1e-9);
        if (dx * dx + dz * dz < c * c) clear = false;
      }
    };
    grid.for_each_neighbour_cell(grid.column(cell), grid.row(cell), check_cell);
    return clear;
  };
  auto put = [&](std::uint32_t i, double x, double z) {
    sys.kin[i].x = x;
    sys.kin[i].z = z;
    sys.kin[i].t = 0.0;
    grid.insert(i, cell_for(x, z));
  };

  const double x_lo = 0.0, x_span = lx;
  const double z_lo = cfg.box.periodic_z ? 0.0 : z_floor, z_span = lz - z_lo;
  if (cfg.initial.layout == InitialLayout::kRandom) {
    const std::uint64_t kAttempts = 100000;
    for (std::uint32_t i = 0; i < n; ++i) {
      bool placed = false;
      for (std::uint64_t a = 0; a < kAttempts && !placed; ++a) {
        const double x = x_lo + uniform01(rng) * x_span;
        const double z = z_lo + uniform01(rng) * z_span;
        if (fits(i, x, z)) {
          put(i, x, z);
          placed = true;
        }
      }
      if (!placed) {
        throw ConfigError({{"initial.layout", "random",
                            "a density at which disks can be placed at random without overlap: "
                            "disk " + std::to_string(i) + " of " + std::to_string(n) +
                                " found no free place; use \"lattice\", fewer disks or a "
                                "bigger box"}});
      }
    }
  } else {
    // Square lattice filling the box evenly, shrunk (x 0.97) until every disk
    // fits; the densest spacing tried is the largest diameter (+ 1e-6).
    const double d = 2.0 * r_max * (1 + 1e-6);
    double a = std::max(d, std::sqrt(x_span * z_span / n));
    bool done = false;
    for (;;) {
      for (std::uint32_t q = 0; q < n; ++q) grid.remove(q);
      std::uint32_t i = 0;
      for (double z = z_lo + 0.5 * a; z < z_lo + z_span && i < n; z += a) {
        for (double x = x_lo + 0.5 * a; x < x_lo + x_span && i < n; x += a) {
          if (fits(i, x, z)) put(i++, x, z);
        }
      }
      if (i == n) {
        done = true;
        break;
      }
      if (a <= d) break;
      a = std::max(d, a * 0.97);
    }
    if (!done) {
      throw ConfigError({{"initial.layout", "lattice",
                          "a box with room for all disks on a square lattice of spacing " +
                              shortest(d) + "; fewer disks or a bigger box"}});
    }
  }
  // Maxwellian velocities: each component N(0, T/m).
  for (std::uint32_t i = 0; i < n; ++i) {
    const double s = std::sqrt(cfg.initial.temperature / sys.mass(i));
    sys.kin[i].vx = s * normal(rng);
    sys.kin[i].vz = s * normal(rng);
  }
  // Number the disks in cell order (row-major), so that neighbours in space
  // are neighbours in memory: at N = 1e6 this keeps the neighbour scans in
  // cache (disks move slowly against the box size).
  std::vector<std::uint32_t> order(n);
  for (std::uint32_t i = 0; i < n; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return grid.cell_of(a) < grid.cell_of(b);
  });
  std::vector<Kinematics> kin(n);
  std::vector<std::uint32_t> cells(n);
  for (std::uint32_t k = 0; k < n; ++k) {
    kin[k] = sys.kin[order[k]];  // with its species
    cells[k] = grid.cell_of(order[k]);
  }
  sys.kin.swap(kin);
  grid.build(n, grid.x0(), grid.cx(), grid.nx(), grid.periodic_x(), grid.z0(), grid.cz(),
             grid.nz(), grid.periodic_z());
  for (std::uint32_t k = n; k-- > 0;) grid.insert(k, cells[k]);
}

}  // namespace gran
