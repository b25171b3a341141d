#include "core/observers.h"

#include <cmath>
#include <limits>
#include <utility>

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
  double mx = 0.0, msum = 0.0;
  for (std::uint32_t i = 0; i < n; ++i) {
    const Kinematics k = sys.state_at(i, t);
    const std::uint32_t sp = sys.species[i];
    const double m = sys.mass(i);
    const double ke = 0.5 * m * (k.vx * k.vx + k.vz * k.vz);
    ke_species[sp] += ke;
    n_species[sp] += 1.0;
    mx += m * k.x;
    msum += m;
    const std::uint32_t comp = compartment_of(k.x);
    const long zb = bin_of((k.z - lay.z_lo) * inv_zbin, lay.z_bins);
    if (zb >= 0 && zb < static_cast<long>(lay.z_bins)) {
      const std::size_t whole = sp * lay.z_bins + zb;
      const std::size_t part = ((comp + 1) * s + sp) * lay.z_bins + zb;
      prof_n[whole] += 1.0;
      prof_ke[whole] += ke;
      prof_n[part] += 1.0;
      prof_ke[part] += ke;
    }
    const std::size_t hs = (comp * s + sp);
    const long bx = bin_of((k.vx + lay.v_max) * inv_vbin, lay.v_bins);
    const long bz = bin_of((k.vz + lay.v_max) * inv_vbin, lay.v_bins);
    if (bx < 0) {
      hist_v_out[hs * 4 + 0] += 1.0;
    } else if (bx >= static_cast<long>(lay.v_bins)) {
      hist_v_out[hs * 4 + 1] += 1.0;
    } else {
      hist_vx[hs * lay.v_bins + bx] += 1.0;
    }
    if (bz < 0) {
      hist_v_out[hs * 4 + 2] += 1.0;
    } else if (bz >= static_cast<long>(lay.v_bins)) {
      hist_v_out[hs * 4 + 3] += 1.0;
    } else {
      hist_vz[hs * lay.v_bins + bz] += 1.0;
    }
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
