#include "core/analysis/control_parameter.h"

namespace gran {

double control_parameter_R(double gravity, double barrier_height, double amplitude,
                           double frequency, double r, int total_count, double diameter,
                           double box_width) {
  const double drive = amplitude * frequency;
  const double crowding = total_count * diameter / box_width;
  return gravity * barrier_height / (drive * drive) * (1.0 - r * r) * crowding * crowding;
}

double control_parameter_R(const SimConfig& config) {
  return control_parameter_R(config.gravity, config.barrier.height, config.drive.amplitude,
                             config.drive.frequency, config.restitution.r, config.total_count(),
                             config.mean_diameter(), config.box.width);
}

}  // namespace gran
