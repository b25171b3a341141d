// A transient copy of what a picture of the system needs: plain data copied
// out of the engine, so that the renderer (server side) never holds a pointer
// into core arrays.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace gran {

struct DiskView {
  double x = 0.0;       ///< centre, cm
  double z = 0.0;       ///< centre, cm
  double radius = 0.0;  ///< cm
  std::uint16_t species = 0;
  double vx = 0.0;  ///< cm/s
  double vz = 0.0;  ///< cm/s
};

/// A vertical barrier from the base's mean height z = 0 up to `height`.
struct BarrierView {
  double x = 0.0;          ///< centre line, cm
  double height = 0.0;     ///< cm
  double thickness = 0.0;  ///< cm
};

struct Snapshot {
  double t = 0.0;           ///< s
  double cycle = 0.0;       ///< driving periods since t = 0 (0 without a drive)
  double box_width = 0.0;   ///< cm
  double box_height = 0.0;  ///< cm
  double base_z = 0.0;      ///< current height of the vibrated base, cm
  std::vector<BarrierView> barriers;
  std::vector<std::string> species_names;
  std::vector<double> species_masses;  ///< g, by species
  bool periodic_x = false, periodic_z = false;
  std::vector<DiskView> disks;
};

}  // namespace gran
