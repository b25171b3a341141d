// Frames of a run in extended XYZ, which OVITO, ASE and MDAnalysis read: per
// frame the number of disks, a comment line of key=value metadata, and one
// line per disk.
//
//   90
//   Lattice="40 0 0 0 41.2 0 0 0 1" Properties=grain:S:1:type:I:1:pos:R:3:velo:R:3:radius:R:1:mass:R:1
//   pbc="F F F" Time=0.5 cycle=23.5 base_z=0.01 barrier_x="20" barrier_height="6"
//   barrier_thickness="0" compartments=2 plane="xy = box x, height z" units="cm g s"
//   light 1 1.25 3.5 0 12.1 -40.2 0 0.25 0.06545
//
// The species is `grain` (its name) and `type` (1-based, OVITO's particle
// type); there is no `species` column, which ASE would read as chemical
// elements (ASE's atoms are then "X", the grains' names in arrays["grain"]).
//
// The box is 2D: a file's x is the box's x, its y the box's height z (so
// that a viewer's default view, looking down on xy, shows the box as the
// page does), its third coordinate 0 and the lattice's third vector a unit
// one. Velocities in cm/s, time in s. Only the vertical barriers and the
// base's height are metadata: the grains are the frame's atoms.
#pragma once

#include <string>

#include "core/edmd/snapshot.h"

namespace gran {

/// Appends one frame of `s` (compartments: one more than its barriers).
void append_extxyz_frame(std::string& out, const Snapshot& s);

}  // namespace gran
