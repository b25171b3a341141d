#include "core/analysis/control_parameter.h"

#include <limits>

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

double triangle_equivalent_amplitude(const DriveDef& drive) {
  switch (drive.waveform) {
    case Waveform::kTriangle:
    case Waveform::kSine: return drive.effective_amplitude();
    case Waveform::kSawtooth: return 0.5 * drive.effective_amplitude();
    case Waveform::kNone: return 0.0;
  }
  return 0.0;
}

double effective_control_parameter_R(const SimConfig& config) {
  const double a = triangle_equivalent_amplitude(config.drive);
  if (!(a > 0.0)) return std::numeric_limits<double>::infinity();
  return control_parameter_R(config.gravity, config.barrier.height, a, config.drive.frequency,
                             config.restitution.r, config.total_count(), config.mean_diameter(),
                             config.box.width);
}

}  // namespace gran
