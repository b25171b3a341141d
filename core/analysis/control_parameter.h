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

/// Eq. (R) for a configuration, with the printed amplitude drive.amplitude
/// (the caption's R); sigma is the number-weighted mean diameter.
double control_parameter_R(const SimConfig& config);

/// The amplitude of the triangle wave (the paper's symmetric sawtooth, A =
/// half the stroke) whose base moves as fast on average, while it moves, as
/// this drive's: the triangle itself, scale * A (speed 4 scale A nu); the
/// sine, scale * A (mean |v| = 4 scale A nu); the sawtooth, scale * A / 2
/// (it rises at 2 scale A nu; its drop takes no time and meets no grain);
/// no drive, 0.
double triangle_equivalent_amplitude(const DriveDef& drive);

/// Eq. (R) at the effective drive: the caption's formula with
/// triangle_equivalent_amplitude() for A (infinite without a moving base).
/// Equal to control_parameter_R() for the triangle at drive.scale 1; the
/// quantity to set beside the mean field's R_MF.
double effective_control_parameter_R(const SimConfig& config);

}  // namespace gran
