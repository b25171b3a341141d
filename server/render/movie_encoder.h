// A movie file from RGB frames, encoded by Debian's libavcodec and muxed by
// libavformat into memory (GET /api/sessions/{id}/movie). No libav header
// is included here: only movie_encoder.cpp sees them, and it is built with
// them only when CMake found the packages (GRAN_HAVE_LIBAV). Without them,
// or without an encoder for the format in the linked libavcodec, every
// MovieEncoder throws EncoderUnavailable naming what to install.
//
// Formats: mp4 is H.264 (libx264; else libopenh264; else MPEG-4 part 2,
// which plays in fewer places), webm is VP9 (libvpx-vp9; else VP8, libvpx).
// Pixels are converted to yuv420p with the BT.709 matrix (limited range) and
// tagged so; width and height must therefore be even. The MP4's index
// (moov) follows the frames: the file is meant to be downloaded, not
// streamed while it arrives.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace gran {

enum class MovieFormat { kMp4, kWebm };
/// "mp4", "webm" (the file's extension).
const char* to_string(MovieFormat format);
/// "video/mp4", "video/webm".
const char* mime_type(MovieFormat format);

/// Largest width or height of a movie frame, in pixels.
inline constexpr int kMaxMovieSize = 1920;
/// Smallest width or height (libx264 and libvpx refuse tiny frames).
inline constexpr int kMinMovieSize = 16;

/// No encoder for a format here; what() says what is missing, package()
/// names the Debian package that brings it.
class EncoderUnavailable : public std::runtime_error {
 public:
  EncoderUnavailable(const std::string& message, std::string package)
      : std::runtime_error(message), package_(std::move(package)) {}
  const std::string& package() const { return package_; }

 private:
  std::string package_;
};

/// True when granserve was built with libavcodec (GRAN_HAVE_LIBAV).
bool movie_encoding_built();
/// The libavcodec encoder a movie of `format` would use ("libx264", ...);
/// throws EncoderUnavailable when there is none.
std::string movie_codec(MovieFormat format);

/// One movie being encoded. Not thread-safe; one thread feeds it.
class MovieEncoder {
 public:
  /// width, height: even, in kMinMovieSize..kMaxMovieSize; fps in 1..60.
  /// Throws std::invalid_argument naming a bad value, EncoderUnavailable,
  /// std::runtime_error when libav fails.
  MovieEncoder(MovieFormat format, int width, int height, int fps);
  ~MovieEncoder();
  MovieEncoder(const MovieEncoder&) = delete;
  MovieEncoder& operator=(const MovieEncoder&) = delete;

  /// Appends one frame: width x height pixels, 3 bytes (R, G, B) each, rows
  /// top-down. Throws std::invalid_argument when the size is not that,
  /// std::logic_error after finish().
  void add_frame(const std::vector<std::uint8_t>& rgb);
  /// Flushes the encoder and returns the whole file. Call once.
  std::string finish();

  int frames() const;
  /// The libavcodec encoder in use (movie_codec()).
  const std::string& codec() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gran
