// A caption band at the top of a snapshot picture: one line of text (time,
// cycle, preset, who is in the left compartment) drawn with FreeType in a
// font fontconfig finds (DejaVu Sans, Debian's fonts-dejavu-core), so that a
// picture taken for a paper or a talk says what it shows.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/edmd/snapshot.h"

namespace gran {

/// An RGB picture: rows top-down, 3 bytes per pixel.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
};

/// No font to draw captions with; the message names the package to install.
class CaptionUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The smallest picture height that has room for a caption band.
inline constexpr int kMinCaptionedHeight = 64;

/// Height in pixels of the caption band of a picture `height` pixels tall:
/// about 5.5 % of it, between 16 and 48 pixels.
int caption_band_height(int height);

/// Draws UTF-8 `text` on one line, left-aligned and centred in the rows
/// [0, band) of `image`, blended in dark grey over what is there. The font
/// shrinks until the line fits the width (down to 6 px; beyond that it is
/// clipped). Throws CaptionUnavailable when no font is found.
void draw_caption(RgbImage& image, int band, const std::string& text);

/// "t = 12.35 s · cycle 1234.50 · panels4-C · left: light 40, heavy 12":
/// the time, the driving cycle, the preset (left out when empty) and the
/// number of disks of each species left of the first barrier (all disks,
/// "N:", without a barrier).
std::string snapshot_caption(const Snapshot& snapshot, const std::string& preset);

}  // namespace gran
