// Decodes a movie file in memory with libavformat and libavcodec, for the
// tests of the movie encoder and of GET /api/sessions/{id}/movie. Built only
// with libav (GRAN_HAVE_LIBAV).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace gran_test {

struct DecodedMovie {
  std::string error;      ///< why it could not be decoded ("" when it was)
  std::string container;  ///< libavformat's name of the format ("mov,mp4,...", "matroska,webm")
  std::string codec;      ///< the decoder's name ("h264", "vp9", ...)
  int width = 0, height = 0;
  double fps = 0.0;  ///< the stream's average frame rate
  /// Every decoded frame as RGB24, rows top-down.
  std::vector<std::vector<std::uint8_t>> frames;
};

DecodedMovie decode_movie(const std::string& bytes);

}  // namespace gran_test
