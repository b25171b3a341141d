// The movie encoder (server/render/movie_encoder.h): its files are what
// their extension says, decode back with libavcodec to the frames sent, in
// number, size and colour; bad arguments are refused by name.
#include "server/render/movie_encoder.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#ifdef GRAN_HAVE_LIBAV
#include "tests/support/movie_decode.h"
#endif

namespace gran {
namespace {

#ifdef GRAN_HAVE_LIBAV

/// A frame split at column `split`: red on the left, blue on the right.
std::vector<std::uint8_t> split_frame(int width, int height, int split) {
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width) * height * 3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      std::uint8_t* p = &rgb[(static_cast<std::size_t>(y) * width + x) * 3];
      p[0] = x < split ? 220 : 20;
      p[1] = 30;
      p[2] = x < split ? 20 : 200;
    }
  }
  return rgb;
}

std::string encode(MovieFormat format, int width, int height, int fps, int frames) {
  MovieEncoder enc(format, width, height, fps);
  for (int k = 0; k < frames; ++k) enc.add_frame(split_frame(width, height, 16 + 16 * k));
  EXPECT_EQ(enc.frames(), frames);
  return enc.finish();
}

/// Checks the decoded frames against split_frame(): the colour 6 pixels
/// either side of the edge (outside its chroma block and ringing), which
/// moves 16 pixels a frame, so that a frame out of place fails too.
/// 8 of 255 levels: the encoders run at constant quality (x264 crf 20, VP9
/// crf 30) and the RGB <-> limited-range yuv round trip rounds; libavcodec
/// 59 leaves at most 3 levels here. A wrong frame (the edge elsewhere) or a
/// swapped channel is off by 180.
void expect_frames(const gran_test::DecodedMovie& movie, int width, int height, int frames) {
  ASSERT_EQ(movie.error, "");
  EXPECT_EQ(movie.width, width);
  EXPECT_EQ(movie.height, height);
  ASSERT_EQ(static_cast<int>(movie.frames.size()), frames);
  for (int k = 0; k < frames; ++k) {
    const int split = 16 + 16 * k;
    const std::vector<std::uint8_t>& rgb = movie.frames[k];
    const std::vector<std::uint8_t> want = split_frame(width, height, split);
    for (int x : {split - 6, split + 6}) {
      const std::size_t i = (static_cast<std::size_t>(height / 2) * width + x) * 3;
      for (int ch = 0; ch < 3; ++ch) {
        EXPECT_NEAR(rgb[i + ch], want[i + ch], 8) << "frame " << k << " x " << x << " channel " << ch;
      }
    }
  }
}

TEST(MovieEncoder, Mp4IsH264AndDecodesToTheFramesSent) {
  const std::string mp4 = encode(MovieFormat::kMp4, 256, 64, 25, 12);
  ASSERT_GT(mp4.size(), 12u);
  EXPECT_EQ(mp4.substr(4, 4), "ftyp");  // ISO BMFF: the first box is ftyp
  const gran_test::DecodedMovie movie = gran_test::decode_movie(mp4);
  EXPECT_NE(movie.container.find("mp4"), std::string::npos) << movie.container;
  EXPECT_EQ(movie.codec, "h264");
  EXPECT_DOUBLE_EQ(movie.fps, 25.0);
  expect_frames(movie, 256, 64, 12);
}

TEST(MovieEncoder, WebmIsVp9AndDecodesToTheFramesSent) {
  const std::string webm = encode(MovieFormat::kWebm, 256, 48, 10, 9);
  ASSERT_GT(webm.size(), 4u);
  EXPECT_EQ(webm.substr(0, 4), std::string("\x1A\x45\xDF\xA3"));  // EBML magic
  const gran_test::DecodedMovie movie = gran_test::decode_movie(webm);
  EXPECT_NE(movie.container.find("webm"), std::string::npos) << movie.container;
  EXPECT_EQ(movie.codec, "vp9");
  expect_frames(movie, 256, 48, 9);
}

TEST(MovieEncoder, OneFrameIsAMovieToo) {
  const gran_test::DecodedMovie movie = gran_test::decode_movie(encode(MovieFormat::kMp4, 32, 32, 1, 1));
  EXPECT_EQ(movie.error, "");
  EXPECT_EQ(movie.frames.size(), 1u);
}

TEST(MovieEncoder, NamesTheCodecItUses) {
  EXPECT_EQ(movie_codec(MovieFormat::kMp4), "libx264");  // Debian's libavcodec59 has it
  EXPECT_EQ(movie_codec(MovieFormat::kWebm), "libvpx-vp9");
  MovieEncoder enc(MovieFormat::kWebm, 32, 32, 25);
  EXPECT_EQ(enc.codec(), "libvpx-vp9");
}

TEST(MovieEncoder, RefusesBadSizesAndFrames) {
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{
           {33, 32}, {32, 31}, {0, 32}, {14, 32}, {1922, 32}, {32, 1922}, {-2, 32}}) {
    EXPECT_THROW(MovieEncoder(MovieFormat::kMp4, w, h, 25), std::invalid_argument) << w << "x" << h;
  }
  EXPECT_THROW(MovieEncoder(MovieFormat::kMp4, 32, 32, 0), std::invalid_argument);
  EXPECT_THROW(MovieEncoder(MovieFormat::kMp4, 32, 32, 61), std::invalid_argument);
  MovieEncoder enc(MovieFormat::kMp4, 32, 32, 25);
  EXPECT_THROW(enc.add_frame(std::vector<std::uint8_t>(32 * 32 * 3 - 1)), std::invalid_argument);
  EXPECT_THROW(enc.add_frame({}), std::invalid_argument);
  enc.add_frame(split_frame(32, 32, 8));
  enc.finish();
  EXPECT_THROW(enc.add_frame(split_frame(32, 32, 8)), std::logic_error);
  EXPECT_THROW(enc.finish(), std::logic_error);
}

TEST(MovieEncoder, AnAbandonedMovieFreesItself) {
  // Destroyed after some frames without finish() (a cancelled movie): no
  // leak or crash (the sanitizer build checks the former).
  MovieEncoder enc(MovieFormat::kMp4, 32, 32, 25);
  for (int k = 0; k < 5; ++k) enc.add_frame(split_frame(32, 32, 8 + k));
  EXPECT_EQ(enc.frames(), 5);
}

#else  // built without libav

TEST(MovieEncoder, WithoutLibavNamesThePackage) {
  EXPECT_FALSE(movie_encoding_built());
  try {
    MovieEncoder enc(MovieFormat::kMp4, 32, 32, 25);
    FAIL() << "built without libav, yet it encodes";
  } catch (const EncoderUnavailable& e) {
    EXPECT_EQ(e.package(), "libavcodec-dev");
    EXPECT_NE(std::string(e.what()).find("libavcodec-dev"), std::string::npos);
  }
}

#endif

}  // namespace
}  // namespace gran
