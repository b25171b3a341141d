// The paper's control parameter R (eq. R):
//   R = g h / (A^2 nu^2) (1 - r^2) N^2 sigma^2 / Lx^2,
// with g gravity, h barrier height, A drive amplitude, nu drive frequency,
// r the restitution above v0, N the total number of grains, sigma the disk
// diameter and Lx the width of the whole box. Dimensionless.
#pragma once

#include "core/edmd/config.h"

namespace gran {

/// Eq. (R) from its ingredients (any consistent units).
double control_parameter_R(double gravity, double barrier_height, double amplitude,
                           double frequency, double r, int total_count, double diameter,
                           double box_width);

/// Eq. (R) for a configuration; sigma is the number-weighted mean diameter.
double control_parameter_R(const SimConfig& config);

}  // namespace gran
