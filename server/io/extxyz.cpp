#include "server/io/extxyz.h"

#include <cctype>
#include <cmath>
#include <utility>

#include "core/util/format.h"

namespace gran {

namespace {

// The project's one number format (shortest round-trip text), "nan" for
// what is not finite (extended XYZ has no null).
void number(std::string& out, double x) { out += std::isfinite(x) ? shortest(x) : "nan"; }

// A quoted list of numbers, e.g. barrier_x="20 40".
template <class Get>
void quoted_list(std::string& out, const char* key, const Snapshot& s, Get get) {
  out += ' ';
  out += key;
  out += "=\"";
  for (std::size_t b = 0; b < s.barriers.size(); ++b) {
    if (b) out += ' ';
    number(out, get(s.barriers[b]));
  }
  out += '"';
}

}  // namespace

void append_extxyz_frame(std::string& out, const Snapshot& s) {
  out += std::to_string(s.disks.size());
  out += "\nLattice=\"";
  number(out, s.box_width);
  out += " 0 0 0 ";
  number(out, s.box_height);
  out += " 0 0 0 1\" Properties=grain:S:1:type:I:1:pos:R:3:velo:R:3:radius:R:1:mass:R:1 pbc=\"";
  out += s.periodic_x ? 'T' : 'F';
  out += ' ';
  out += s.periodic_z ? 'T' : 'F';
  out += " F\"";
  for (const auto& [key, value] :
       {std::pair{"Time", s.t}, {"cycle", s.cycle}, {"base_z", s.base_z}}) {
    out += ' ';
    out += key;
    out += '=';
    number(out, value);
  }
  quoted_list(out, "barrier_x", s, [](const BarrierView& b) { return b.x; });
  quoted_list(out, "barrier_height", s, [](const BarrierView& b) { return b.height; });
  quoted_list(out, "barrier_thickness", s, [](const BarrierView& b) { return b.thickness; });
  out += " compartments=" + std::to_string(s.barriers.size() + 1);
  out += " plane=\"xy = box x, height z\" units=\"cm g s\"\n";
  for (const DiskView& d : s.disks) {
    const bool named = d.species < s.species_names.size();
    for (char c : named ? s.species_names[d.species] : "species" + std::to_string(d.species)) {
      out += std::isspace(static_cast<unsigned char>(c)) ? '_' : c;  // one token per column
    }
    out += ' ';
    out += std::to_string(d.species + 1);
    const double mass = d.species < s.species_masses.size() ? s.species_masses[d.species] : 0.0;
    // pos and velo in the file's xy plane (its z is 0), then radius and mass.
    for (const double v : {d.x, d.z, 0.0, d.vx, d.vz, 0.0, d.radius, mass}) {
      out += ' ';
      number(out, v);
    }
    out += '\n';
  }
}

}  // namespace gran
