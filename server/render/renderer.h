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

#include "core/edmd/snapshot.h"
#include "server/render/caption.h"

namespace gran {

/// Largest width or height render_snapshot_png() accepts, in pixels.
inline constexpr int kMaxRenderSize = 4096;

/// An RGB colour, components in [0, 1].
using Rgb = std::array<float, 3>;

/// The colour disks of `species` are drawn in (species 0 is its outline).
Rgb species_colour(std::uint16_t species);

/// Where world coordinates (cm) land in a width x height picture of a
/// snapshot, in image pixels (origin at the top left, y down; pixel (i, j)
/// covers [i, i+1) x [j, j+1)). One scale for both axes.
struct PixelMap {
  double scale = 1.0;  ///< pixels per cm
  double x0 = 0.0;     ///< image x of world x = 0
  double y0 = 0.0;     ///< image y of world z = 0
  double z_lo = 0.0;   ///< lowest world z in view (below the base's band)
  double x(double world_x) const { return x0 + scale * world_x; }
  double y(double world_z) const { return y0 - scale * world_z; }
};

/// The mapping render_snapshot_png() uses for this snapshot and size; with
/// `captioned`, the box fits below the caption band; `view_top` as there.
PixelMap snapshot_pixel_map(const Snapshot& snapshot, int width, int height, bool captioned = false,
                            double view_top = 0.0);

/// The picture height at which a `width`-pixel picture of `snapshot` (its
/// view up to `view_top` as render_snapshot_rgb() takes it) has no empty
/// band above and below the box, within 1..kMaxRenderSize.
int fitted_height(const Snapshot& snapshot, int width, double view_top = 0.0);

/// The height (cm) a picture cropped to the bed shows: the highest grain's
/// top or the barrier's, whichever is higher, plus two radii, at most the
/// lid. A vibrated bed fills a few percent of the paper's tall boxes.
double bed_top(const Snapshot& snapshot);

/// Renders `snapshot` to a width x height picture. A non-empty `caption`
/// (UTF-8, e.g. snapshot_caption()) is written in a band at the top
/// (caption_band_height()) and the box is fitted below it.
/// Throws std::invalid_argument naming the size when width or height is
/// outside 1..kMaxRenderSize, or the height is below kMinCaptionedHeight
/// with a caption; CaptionUnavailable when there is no font;
/// std::runtime_error when OSMesa fails. A `view_top` above 0 and below the
/// lid crops the view there (e.g. bed_top()): the box's side walls run out
/// of the picture and the lid is not drawn.
/// Thread-safe: each calling thread gets its own OSMesa context (kept for
/// its next calls, destroyed when the thread ends).
RgbImage render_snapshot_rgb(const Snapshot& snapshot, int width, int height,
                             const std::string& caption = "", double view_top = 0.0);

/// render_snapshot_rgb() encoded as a PNG; returns its bytes. Throws as
/// render_snapshot_rgb() does, and std::runtime_error when libpng fails.
std::string render_snapshot_png(const Snapshot& snapshot, int width, int height,
                                const std::string& caption = "", double view_top = 0.0);

}  // namespace gran
