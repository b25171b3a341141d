// Off-screen pictures of a Snapshot: OSMesa (software OpenGL, no GPU, no
// display) draws the box, the base at its current height, the barriers and
// the disks; libpng encodes the pixels.
//
// Style follows the paper's snapshots: species 0 (light) as open circles,
// species 1 (heavy) filled black, further species filled in distinct colours.
// The picture keeps the box's aspect ratio, centred with margins. Edges are
// anti-aliased by a feathered alpha ring one pixel wide around every shape
// (OSMesa has no multisampling).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "core/snapshot.h"

namespace gran {

/// Largest width or height render_snapshot_png() accepts, in pixels.
inline constexpr int kMaxRenderSize = 4096;

/// An RGB colour, components in [0, 1].
using Rgb = std::array<float, 3>;

/// The colour disks of `species` are drawn in (species 0 is its outline).
Rgb species_colour(std::uint16_t species);

/// Renders `snapshot` to a width x height RGB PNG and returns its bytes.
/// Throws std::invalid_argument naming the size when width or height is
/// outside 1..kMaxRenderSize, std::runtime_error when OSMesa or libpng fails.
/// Thread-safe: each call owns its OSMesa context.
std::string render_snapshot_png(const Snapshot& snapshot, int width, int height);

}  // namespace gran
