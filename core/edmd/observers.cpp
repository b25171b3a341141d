#include "core/edmd/observers.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "core/edmd/config.h"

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
  const std::uint16_t* __restrict species = sys.species.data();
  const SpeciesProps* __restrict props = sys.species_props.data();
  double ke_sp[kMaxSpecies] = {};
  std::uint64_t n_sp[kMaxSpecies] = {};
  double* __restrict pn = prof_n.data();
  double* __restrict pke = prof_ke.data();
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
    const std::uint32_t sp = species[i];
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
      pn[part] += 1.0;
      pke[part] += ke;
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

void Observers::mark_vx_block() {
  const std::size_t hists = static_cast<std::size_t>(lay.compartments) * lay.species;
  for (std::size_t h = 0; h < hists; ++h) {
    vx_marks.insert(vx_marks.end(), hist_vx.begin() + h * lay.v_bins,
                    hist_vx.begin() + (h + 1) * lay.v_bins);
    vx_marks.push_back(hist_v_out[h * 4 + 0]);
    vx_marks.push_back(hist_v_out[h * 4 + 1]);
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

Observables Observers::result(double t_now, double energy_now) const {
  Observables o;
  const std::size_t s = lay.species, k = lay.compartments;
  o.duration = t_now;
  o.samples = samples;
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
    const double norm = samples > 0 ? 1.0 / (samples * lay.z_bin * width) : 0.0;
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
