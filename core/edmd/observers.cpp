#include "core/edmd/observers.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "core/edmd/config.h"
#include "core/util/fast_floor.h"

namespace gran {

void Observers::setup(const ObserverLayout& layout) {
  *this = Observers{};
  lay = layout;
  const std::size_t s = lay.species, k = lay.compartments;
  collisions.assign(k * s * s, 0);
  ke_species.assign(s, 0.0);
  n_species.assign(s, 0.0);
  prof_n.assign((k + 1) * s * lay.z_bins, 0.0);
  prof_ke.assign((k + 1) * s * lay.z_bins, 0.0);
  prof_pass.assign((k + 1) * s * lay.z_bins, 0.0);
  hist_vx.assign(k * s * lay.v_bins, 0.0);
  hist_vz.assign(k * s * lay.v_bins, 0.0);
  hist_v_out.assign(k * s * 4, 0.0);
  hist_com.assign(lay.x_bins, 0.0);
}

namespace {
// Bin of u in [0, n): -1 below, n at or above.
inline long bin_of(double u, std::uint32_t n) {
  if (u < 0.0) return -1;
  if (!(u < static_cast<double>(n))) return static_cast<long>(n);
  return static_cast<long>(u);
}
}  // namespace

void Observers::look(const System& sys, double t) {
  ++samples;
  const std::uint32_t n = sys.size();
  const std::size_t s = lay.species;
  const double inv_zbin = 1.0 / lay.z_bin;
  const double inv_vbin = lay.v_bins / (2.0 * lay.v_max);
  // The layout and the arrays in locals: with the member vectors the compiler
  // reloads every data pointer after each store (they might alias). The
  // per-species sums of this look are taken in a local array and added once
  // (a running sum in memory chains every disk of a species through a
  // store and a load): with both, this loop went from 24 % of a panels4-C
  // run's samples in perf to 20 %, the run ~5 % faster. Counts stay exact;
  // the kinetic energy sums round differently from summing straight into
  // the totals (1e-16 relative); the dynamics is untouched.
  const std::uint32_t z_bins = lay.z_bins, v_bins = lay.v_bins, comps = lay.compartments;
  const double z_lo = lay.z_lo, v_max = lay.v_max, width = lay.box_width;
  const double g = sys.g;
  const Kinematics* __restrict kin = sys.kin.data();
  const SpeciesProps* __restrict props = sys.species_props.data();
  double ke_sp[kMaxSpecies] = {};
  std::uint64_t n_sp[kMaxSpecies] = {};
  double* __restrict pn = prof_n.data();
  double* __restrict pke = prof_ke.data();
  double* __restrict ppass = prof_pass.data();
  double* __restrict hvx = hist_vx.data();
  double* __restrict hvz = hist_vz.data();
  double* __restrict hout = hist_v_out.data();
  double mx = 0.0, msum = 0.0;
  for (std::uint32_t i = 0; i < n; ++i) {
    // System::state_at, spelled out on the local pointers.
    const Kinematics& k0 = kin[i];
    const double dt = t - k0.t;
    const double x = k0.x + k0.vx * dt;
    const double z = k0.z + (k0.vz - 0.5 * g * dt) * dt;
    const double vx = k0.vx;
    const double vz = k0.vz - g * dt;
    const std::uint32_t sp = k0.species;
    const double m = props[sp].mass;
    const double ke = 0.5 * m * (vx * vx + vz * vz);
    ke_sp[sp] += ke;
    ++n_sp[sp];
    mx += m * x;
    msum += m;
    // compartment_of(x), with the layout in locals.
    const double u = x * comps / width;
    std::uint32_t comp = 0;
    if (u > 0.0) {
      comp = static_cast<std::uint32_t>(u);
      if (comp >= comps) comp = comps - 1;
    }
    const long zb = bin_of((z - z_lo) * inv_zbin, z_bins);
    if (zb >= 0 && zb < static_cast<long>(z_bins)) {
      const std::size_t whole = sp * z_bins + zb;
      const std::size_t part = ((comp + 1) * s + sp) * z_bins + zb;
      pn[whole] += 1.0;
      pke[whole] += ke;
      ppass[whole] += 1.0;
      pn[part] += 1.0;
      pke[part] += ke;
      ppass[part] += 1.0;
    }
    const std::size_t hs = (comp * s + sp);
    const long bx = bin_of((vx + v_max) * inv_vbin, v_bins);
    const long bz = bin_of((vz + v_max) * inv_vbin, v_bins);
    if (bx < 0) {
      hout[hs * 4 + 0] += 1.0;
    } else if (bx >= static_cast<long>(v_bins)) {
      hout[hs * 4 + 1] += 1.0;
    } else {
      hvx[hs * v_bins + bx] += 1.0;
    }
    if (bz < 0) {
      hout[hs * 4 + 2] += 1.0;
    } else if (bz >= static_cast<long>(v_bins)) {
      hout[hs * 4 + 3] += 1.0;
    } else {
      hvz[hs * v_bins + bz] += 1.0;
    }
  }
  for (std::size_t a = 0; a < s; ++a) {
    ke_species[a] += ke_sp[a];
    n_species[a] += static_cast<double>(n_sp[a]);
  }
  if (msum > 0.0) {
    const long b = bin_of(mx / msum * lay.x_bins / lay.box_width, lay.x_bins);
    if (b < 0) {
      com_under += 1.0;
    } else if (b >= static_cast<long>(lay.x_bins)) {
      com_over += 1.0;
    } else {
      hist_com[b] += 1.0;
    }
  }
  if (vx_block_looks > 0 && samples % vx_block_looks == 0) mark_vx_block();
}

// ------------------------------------------------------- exact averages

namespace {
// Lattice indices: |u| stays far below 2^62 here (positions and velocities
// over bin sizes).
inline long floor_long(double u) { return static_cast<long>(floor_int(u)); }

// Calls f(j, y_a, y_b) for each cell [lo + j step, lo + (j + 1) step) of the
// lattice that the monotone path from y0 to y1 passes, with the ends of the
// part of the path inside it, in path order. inv = 1 / step.
template <class F>
inline void walk_lattice(double y0, double y1, double lo, double step, double inv, F&& f) {
  const long j0 = floor_long((y0 - lo) * inv);
  const long j1 = floor_long((y1 - lo) * inv);
  double ya = y0;
  if (j1 > j0) {
    for (long j = j0; j < j1; ++j) {
      const double e = lo + (j + 1) * step;
      f(j, ya, e);
      ya = e;
    }
  } else {
    for (long j = j0; j > j1; --j) {
      const double e = lo + j * step;
      f(j, ya, e);
      ya = e;
    }
  }
  f(j1, ya, y1);
}
}  // namespace

void Observers::begin_exact(const System& sys, double t, double looks_per_second) {
  exact = true;
  weight = looks_per_second;
  looks_before = 0.0;
  weight_since = t;
  t_acc.assign(sys.size(), t);
  mass_total = 0.0;
  for (std::uint32_t i = 0; i < sys.size(); ++i) mass_total += sys.mass(i);
  com_exact = !lay.periodic_x && mass_total > 0.0;
  com_t = t;
  flush(sys, t);
}

void Observers::set_weight(const System& sys, double t, double looks_per_second) {
  if (!exact) return;
  flush(sys, t);
  looks_before = looks_at(t);
  weight_since = t;
  weight = looks_per_second;
}

void Observers::flush(const System& sys, double t) {
  for (std::uint32_t i = 0; i < sys.size(); ++i) integrate_to(sys, i, t);
  sync_com(sys, t);
}

void Observers::sync_com(const System& sys, double t) {
  if (!exact || !com_exact) return;
  advance_com(t);
  double mx = 0.0, mv = 0.0;
  for (std::uint32_t i = 0; i < sys.size(); ++i) {
    const Kinematics k = sys.state_at(i, t);
    mx += sys.mass(i) * k.x;
    mv += sys.mass(i) * k.vx;
  }
  com_mx = mx;
  com_mv = mv;
}

void Observers::tick(const System& sys, double t) {
  if (!exact) {
    look(sys, t);
    return;
  }
  ++samples;
  if (vx_block_looks > 0 && samples % vx_block_looks == 0) {
    flush(sys, t);
    mark_vx_block();
  }
}

void Observers::advance_com(double t) {
  const double d = t - com_t;
  if (!(d > 0.0)) return;
  const double x0 = com_mx / mass_total, v = com_mv / mass_total;
  const double x1 = x0 + v * d;
  const double w = weight;
  const double step = lay.box_width / lay.x_bins, inv = lay.x_bins / lay.box_width;
  const long n = static_cast<long>(lay.x_bins);
  auto add = [&](long j, double dt) {
    if (j < 0) {
      com_under += w * dt;
    } else if (j >= n) {
      com_over += w * dt;
    } else {
      hist_com[j] += w * dt;
    }
  };
  if (v == 0.0 || x0 == x1) {
    add(floor_long(x0 * inv), d);
  } else {
    walk_lattice(x0, x1, 0.0, step, inv, [&](long j, double a, double b) { add(j, (b - a) / v); });
  }
  com_mx += com_mv * d;
  com_t = t;
}

void Observers::integrate_to(const System& sys, std::uint32_t i, double t) {
  const double t0 = t_acc[i];
  const double d = t - t0;
  if (!(d > 0.0)) return;
  t_acc[i] = t;
  const Kinematics k = sys.state_at(i, t0);
  const std::uint32_t sp = sys.kin[i].species;
  const double m = sys.mass(i), g = sys.g;
  const std::uint32_t comps = lay.compartments;
  if (comps == 1) {
    integrate_piece(0, sp, m, k.vx, k.z, k.vz, d, g);
    return;
  }
  // Pieces in one compartment each: x moves in a straight line.
  auto comp_of = [&](long j) -> std::uint32_t {
    if (lay.periodic_x) {
      const long c = j % static_cast<long>(comps);
      return static_cast<std::uint32_t>(c < 0 ? c + comps : c);
    }
    return static_cast<std::uint32_t>(std::clamp<long>(j, 0, comps - 1));
  };
  const double step = lay.box_width / comps, inv = comps / lay.box_width;
  const double x1 = k.x + k.vx * d;
  const long j0 = floor_long(k.x * inv);
  if (k.vx == 0.0 || j0 == floor_long(x1 * inv)) {  // in one compartment all along
    integrate_piece(comp_of(j0), sp, m, k.vx, k.z, k.vz, d, g);
    return;
  }
  walk_lattice(k.x, x1, 0.0, step, inv, [&](long j, double a, double b) {
    const double ta = std::clamp((a - k.x) / k.vx, 0.0, d);
    const double tb = std::clamp((b - k.x) / k.vx, 0.0, d);
    if (tb > ta) {
      const double vz = k.vz - g * ta;
      const double z = k.z + (k.vz - 0.5 * g * ta) * ta;
      integrate_piece(comp_of(j), sp, m, k.vx, z, vz, tb - ta, g);
    }
  });
}

void Observers::integrate_piece(std::uint32_t c, std::uint32_t sp, double m, double vx, double z0,
                                double vz0, double d, double g) {
  const double w = weight;
  const std::size_t s = lay.species;
  const double vz1 = vz0 - g * d;
  // <v_z^2> over the piece: the integral of (vz0 - g t)^2 dt.
  const double i2 = g > 0.0 ? (vz0 * vz0 * vz0 - vz1 * vz1 * vz1) / (3.0 * g) : vz0 * vz0 * d;
  n_species[sp] += w * d;
  ke_species[sp] += w * 0.5 * m * (vx * vx * d + i2);

  // Velocity histograms: v_x is constant, v_z falls through its bins at g.
  const std::size_t hs = c * s + sp;
  const long nv = static_cast<long>(lay.v_bins);
  const double vstep = 2.0 * lay.v_max / lay.v_bins, vinv = lay.v_bins / (2.0 * lay.v_max);
  {
    const long bx = floor_long((vx + lay.v_max) * vinv);
    if (bx < 0) {
      hist_v_out[hs * 4 + 0] += w * d;
    } else if (bx >= nv) {
      hist_v_out[hs * 4 + 1] += w * d;
    } else {
      hist_vx[hs * lay.v_bins + bx] += w * d;
    }
  }
  auto add_vz = [&](long j, double dt) {
    if (j < 0) {
      hist_v_out[hs * 4 + 2] += w * dt;
    } else if (j >= nv) {
      hist_v_out[hs * 4 + 3] += w * dt;
    } else {
      hist_vz[hs * lay.v_bins + j] += w * dt;
    }
  };
  if (g > 0.0 && vz1 != vz0) {
    walk_lattice(vz0, vz1, -lay.v_max, vstep, vinv,
                 [&](long j, double a, double b) { add_vz(j, (a - b) / g); });
  } else {
    add_vz(floor_long((vz0 + lay.v_max) * vinv), d);
  }

  // Height profiles: the time in each bin and the kinetic energy integral
  // there, on the rising and the falling part of the parabola apart.
  const long nz = static_cast<long>(lay.z_bins);
  const double zinv = 1.0 / lay.z_bin;
  auto add_z = [&](long j, double dt, double vz2_integral) {
    if (lay.periodic_z) {
      j %= nz;
      if (j < 0) j += nz;
    } else if (j < 0 || j >= nz) {
      return;
    }
    // The compartment's profile only: the whole box's is their sum, taken
    // in result() (half the stores of this, the innermost loop).
    const std::size_t part = ((c + 1) * s + sp) * lay.z_bins + j;
    prof_n[part] += w * dt;
    prof_ke[part] += w * 0.5 * m * (vx * vx * dt + vz2_integral);
    prof_pass[part] += 1.0;
  };
  if (!(g > 0.0)) {  // a straight line
    const double z1 = z0 + vz0 * d;
    if (vz0 == 0.0 || z1 == z0) {
      add_z(floor_long((z0 - lay.z_lo) * zinv), d, vz0 * vz0 * d);
    } else {
      walk_lattice(z0, z1, lay.z_lo, lay.z_bin, zinv, [&](long j, double a, double b) {
        const double dt = (b - a) / vz0;
        add_z(j, dt, vz0 * vz0 * dt);
      });
    }
    return;
  }
  // One monotone part from (za, va) to velocity vb: v(z)^2 = va^2 - 2 g (z - za).
  auto part = [&](double za, double va, double vb) {
    const double zb = za + (va * va - vb * vb) / (2.0 * g);
    const double sign = (va > 0.0 || (va == 0.0 && vb > 0.0)) ? 1.0 : -1.0;
    const double e = va * va + 2.0 * g * za;
    double v_prev = va;
    walk_lattice(za, zb, lay.z_lo, lay.z_bin, zinv, [&](long j, double, double b) {
      // The velocity where the path leaves this bin: at the end, vb itself.
      const double v_end = b == zb ? vb : sign * std::sqrt(std::max(0.0, e - 2.0 * g * b));
      const double dt = (v_prev - v_end) / g;
      if (dt > 0.0) {
        add_z(j, dt, (v_prev * v_prev * v_prev - v_end * v_end * v_end) / (3.0 * g));
      }
      v_prev = v_end;
    });
  };
  if (vz0 > 0.0 && vz1 < 0.0) {  // over the apex
    const double z_apex = z0 + vz0 * vz0 / (2.0 * g);
    part(z0, vz0, 0.0);
    part(z_apex, 0.0, vz1);
  } else {
    part(z0, vz0, vz1);
  }
}

void Observers::mark_vx_block() {
  const std::size_t hists = static_cast<std::size_t>(lay.compartments) * lay.species;
  // The cumulative histograms: the open window's, plus the closed ones'.
  const bool add = !closed.empty();
  for (std::size_t h = 0; h < hists; ++h) {
    for (std::size_t b = h * lay.v_bins; b < (h + 1) * lay.v_bins; ++b) {
      vx_marks.push_back(hist_vx[b] + (add ? closed.hist_vx[b] : 0.0));
    }
    vx_marks.push_back(hist_v_out[h * 4 + 0] + (add ? closed.hist_v_out[h * 4 + 0] : 0.0));
    vx_marks.push_back(hist_v_out[h * 4 + 1] + (add ? closed.hist_v_out[h * 4 + 1] : 0.0));
  }
  const std::size_t size = vx_mark_size();
  if (vx_marks.size() / size < 2 * kVelocityBlocks) return;
  // Keep the marks at multiples of twice the block length: marks 2, 4, ...
  // (1-based), which are the ends of the merged blocks.
  std::size_t kept = 0;
  for (std::size_t m = 1; m < 2 * kVelocityBlocks; m += 2, ++kept) {
    std::copy(vx_marks.begin() + m * size, vx_marks.begin() + (m + 1) * size,
              vx_marks.begin() + kept * size);
  }
  vx_marks.resize(kept * size);
  vx_block_looks *= 2;
}

void Observers::add_closed() {
  if (closed.empty()) return;
  auto add = [](std::vector<double>& open, const std::vector<double>& done) {
    for (std::size_t i = 0; i < open.size(); ++i) open[i] += done[i];
  };
  add(prof_n, closed.prof_n);
  add(prof_ke, closed.prof_ke);
  add(prof_pass, closed.prof_pass);
  add(hist_vx, closed.hist_vx);
  add(hist_vz, closed.hist_vz);
  add(hist_v_out, closed.hist_v_out);
  closed = Closed{};
}

WindowTally Observers::take_window(const System& sys, double t) {
  if (exact) flush(sys, t);
  WindowTally w;
  const std::size_t s = lay.species, k = lay.compartments, bins = lay.z_bins;
  w.t0 = window_t0;
  w.t1 = t;
  w.looks = looks_until(t) - window_looks0;
  w.z_lo = lay.z_lo;
  w.z_bin = lay.z_bin;
  w.compartment_width = lay.box_width / static_cast<double>(k);
  auto per_bin = [&](const std::vector<double>& v) {
    std::vector<std::vector<std::vector<double>>> out(k, std::vector<std::vector<double>>(s));
    for (std::size_t c = 0; c < k; ++c) {
      for (std::size_t a = 0; a < s; ++a) {
        const auto from = v.begin() + static_cast<std::ptrdiff_t>(((c + 1) * s + a) * bins);
        out[c][a].assign(from, from + static_cast<std::ptrdiff_t>(bins));
      }
    }
    return out;
  };
  w.occupancy = per_bin(prof_n);
  w.kinetic = per_bin(prof_ke);
  w.passages = per_bin(prof_pass);
  w.vx.assign(k, std::vector<Histogram>(s));
  w.collisions.assign(k, std::vector<std::vector<std::uint64_t>>(s, std::vector<std::uint64_t>(s)));
  for (std::size_t c = 0; c < k; ++c) {
    for (std::size_t a = 0; a < s; ++a) {
      const std::size_t hs = c * s + a;
      Histogram& h = w.vx[c][a];
      h.lo = -lay.v_max;
      h.hi = lay.v_max;
      h.counts.assign(hist_vx.begin() + static_cast<std::ptrdiff_t>(hs * lay.v_bins),
                      hist_vx.begin() + static_cast<std::ptrdiff_t>((hs + 1) * lay.v_bins));
      h.underflow = hist_v_out[hs * 4 + 0];
      h.overflow = hist_v_out[hs * 4 + 1];
      for (std::size_t b = 0; b < s; ++b) {
        const std::size_t i = hs * s + b;
        // Whole counts: their difference is exact.
        w.collisions[c][a][b] =
            collisions[i] - (window_collisions0.empty() ? 0 : window_collisions0[i]);
      }
    }
  }
  // The open sums join the closed ones; the new window starts empty.
  if (closed.empty()) {
    closed.prof_n.assign(prof_n.size(), 0.0);
    closed.prof_ke.assign(prof_ke.size(), 0.0);
    closed.prof_pass.assign(prof_pass.size(), 0.0);
    closed.hist_vx.assign(hist_vx.size(), 0.0);
    closed.hist_vz.assign(hist_vz.size(), 0.0);
    closed.hist_v_out.assign(hist_v_out.size(), 0.0);
  }
  auto move_into = [](std::vector<double>& done, std::vector<double>& open) {
    for (std::size_t i = 0; i < open.size(); ++i) {
      done[i] += open[i];
      open[i] = 0.0;
    }
  };
  move_into(closed.prof_n, prof_n);
  move_into(closed.prof_ke, prof_ke);
  move_into(closed.prof_pass, prof_pass);
  move_into(closed.hist_vx, hist_vx);
  move_into(closed.hist_vz, hist_vz);
  move_into(closed.hist_v_out, hist_v_out);
  window_t0 = t;
  window_looks0 = looks_until(t);
  window_collisions0 = collisions;
  return w;
}

Observables Observers::result(const System& sys, double t_now, double energy_now) const {
  if (exact) {
    // The flights still under way, integrated up to now on a copy.
    Observers now = *this;
    now.add_closed();
    for (std::uint32_t i = 0; i < sys.size(); ++i) now.integrate_to(sys, i, t_now);
    if (now.com_exact) now.advance_com(t_now);
    // The whole box's profiles: the sums of the compartments'.
    const std::size_t bins = static_cast<std::size_t>(lay.species) * lay.z_bins;
    for (std::size_t q = 0; q < bins; ++q) {
      double n = 0.0, ke = 0.0;
      for (std::size_t c = 1; c <= lay.compartments; ++c) {
        n += now.prof_n[c * bins + q];
        ke += now.prof_ke[c * bins + q];
      }
      now.prof_n[q] = n;
      now.prof_ke[q] = ke;
    }
    return now.result_of(t_now, energy_now, looks_at(t_now));
  }
  if (!closed.empty()) {
    Observers now = *this;
    now.add_closed();
    return now.result_of(t_now, energy_now, static_cast<double>(samples));
  }
  return result_of(t_now, energy_now, static_cast<double>(samples));
}

Observables Observers::result_of(double t_now, double energy_now, double looks) const {
  Observables o;
  const std::size_t s = lay.species, k = lay.compartments;
  o.duration = t_now;
  o.samples = looks;
  o.collisions.assign(k, std::vector<std::vector<std::uint64_t>>(s, std::vector<std::uint64_t>(s)));
  for (std::size_t c = 0; c < k; ++c) {
    for (std::size_t a = 0; a < s; ++a) {
      for (std::size_t b = 0; b < s; ++b) o.collisions[c][a][b] = collisions[(c * s + a) * s + b];
    }
  }
  o.base_collisions = base_collisions;
  o.energy_injected = injected;
  o.energy_dissipated = dissipated;
  o.energy_initial = energy_initial;
  o.energy_now = energy_now;
  o.temperature.assign(s, 0.0);
  for (std::size_t a = 0; a < s; ++a) {
    o.temperature[a] = n_species[a] > 0 ? ke_species[a] / n_species[a] : 0.0;
  }
  if (lay.pressure && t_now > 0.0) {
    const double k_int = k_integral + k_now * (t_now - k_last_t);
    const double area = lay.box_width * lay.box_height;
    o.pressure = (k_int / t_now + virial / (2.0 * t_now)) / area;
  } else {
    o.pressure = std::numeric_limits<double>::quiet_NaN();
  }
  if (t_now > 0.0) {
    o.wall_flux.left = dp_left / (t_now * lay.box_height);
    o.wall_flux.right = dp_right / (t_now * lay.box_height);
    o.wall_flux.top = dp_top / (t_now * lay.box_width);
    o.wall_flux.base = dp_base / (t_now * lay.box_width);
  }
  // Profiles: number per unit area = mean count in the bin / (bin area).
  auto make_profiles = [&](std::size_t part, double width) {
    Profiles p;
    p.z.resize(lay.z_bins);
    for (std::uint32_t b = 0; b < lay.z_bins; ++b) p.z[b] = lay.z_lo + (b + 0.5) * lay.z_bin;
    p.density.assign(s, std::vector<double>(lay.z_bins, 0.0));
    p.temperature.assign(s, std::vector<double>(lay.z_bins, 0.0));
    const double norm = looks > 0 ? 1.0 / (looks * lay.z_bin * width) : 0.0;
    for (std::size_t a = 0; a < s; ++a) {
      for (std::uint32_t b = 0; b < lay.z_bins; ++b) {
        const std::size_t idx = (part * s + a) * lay.z_bins + b;
        p.density[a][b] = prof_n[idx] * norm;
        p.temperature[a][b] = prof_n[idx] > 0 ? prof_ke[idx] / prof_n[idx] : 0.0;
      }
    }
    return p;
  };
  o.profiles = make_profiles(0, lay.box_width);
  for (std::size_t c = 0; c < k; ++c) {
    o.profiles_by_compartment.push_back(make_profiles(c + 1, lay.box_width / k));
  }
  o.vx.assign(k, std::vector<Histogram>(s));
  o.vz.assign(k, std::vector<Histogram>(s));
  for (std::size_t c = 0; c < k; ++c) {
    for (std::size_t a = 0; a < s; ++a) {
      const std::size_t hs = c * s + a;
      Histogram& hx = o.vx[c][a];
      Histogram& hz = o.vz[c][a];
      hx.lo = hz.lo = -lay.v_max;
      hx.hi = hz.hi = lay.v_max;
      hx.counts.assign(hist_vx.begin() + hs * lay.v_bins, hist_vx.begin() + (hs + 1) * lay.v_bins);
      hz.counts.assign(hist_vz.begin() + hs * lay.v_bins, hist_vz.begin() + (hs + 1) * lay.v_bins);
      hx.underflow = hist_v_out[hs * 4 + 0];
      hx.overflow = hist_v_out[hs * 4 + 1];
      hz.underflow = hist_v_out[hs * 4 + 2];
      hz.overflow = hist_v_out[hs * 4 + 3];
    }
  }
  // v_x blocks: differences of consecutive marks (the first from zero).
  const std::size_t size = vx_mark_size();
  const std::size_t marks = size > 0 ? vx_marks.size() / size : 0;
  o.vx_block_looks = vx_block_looks;
  o.vx_blocks.assign(k, std::vector<std::vector<Histogram>>(s));
  for (std::size_t m = 0; m < marks; ++m) {
    for (std::size_t c = 0; c < k; ++c) {
      for (std::size_t a = 0; a < s; ++a) {
        const std::size_t at = m * size + (c * s + a) * (lay.v_bins + 2);
        const std::size_t before = at - size;  // valid when m > 0
        Histogram h;
        h.lo = -lay.v_max;
        h.hi = lay.v_max;
        h.counts.resize(lay.v_bins);
        for (std::uint32_t b = 0; b < lay.v_bins + 2; ++b) {
          const double v = vx_marks[at + b] - (m > 0 ? vx_marks[before + b] : 0.0);
          if (b < lay.v_bins) {
            h.counts[b] = v;
          } else if (b == lay.v_bins) {
            h.underflow = v;
          } else {
            h.overflow = v;
          }
        }
        o.vx_blocks[c][a].push_back(std::move(h));
      }
    }
  }
  o.center_of_mass_x.lo = 0.0;
  o.center_of_mass_x.hi = lay.box_width;
  o.center_of_mass_x.counts = hist_com;
  o.center_of_mass_x.underflow = com_under;
  o.center_of_mass_x.overflow = com_over;
  for (int e = 1; e < kEventKinds; ++e) {
    o.events_by_kind.emplace_back(to_string(static_cast<EventKind>(e)), event_counts[e]);
  }
  o.stale_events = stale;
  return o;
}

}  // namespace gran
