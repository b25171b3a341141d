// JPEG encoding of rendered pictures (libjpeg-turbo through the libjpeg API),
// for the frame stream of GET /api/sessions/{id}/frames: a 640 x 480 frame
// is ~25 KB and ~2 ms, where the PNG of the same picture is ~5x slower to
// encode (zlib).
#pragma once

#include <string>

#include "server/render/caption.h"

namespace gran {

/// The JPEG (baseline, 4:2:0, `quality` 1..100) of `image`; throws
/// std::invalid_argument for an empty image or a quality outside 1..100,
/// std::runtime_error when libjpeg fails.
std::string encode_jpeg(const RgbImage& image, int quality = 80);

}  // namespace gran
