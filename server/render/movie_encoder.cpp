// The movie encoder over libavcodec, libavformat, libswscale (movie_encoder.h).
//
// Output goes to memory through a custom AVIOContext that can seek (the MP4
// and WebM muxers go back to fill in sizes and the index). Each frame is
// converted from RGB24 to yuv420p by libswscale, sent to the encoder, and
// every packet that comes out is muxed at once; finish() flushes both.
// Timestamps count frames (time base 1/fps).
#include "server/render/movie_encoder.h"

#include <mutex>
#include <string>

#ifdef GRAN_HAVE_LIBAV
extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}
#include <cstring>
#endif

namespace gran {

const char* to_string(MovieFormat format) {
  return format == MovieFormat::kWebm ? "webm" : "mp4";
}

const char* mime_type(MovieFormat format) {
  return format == MovieFormat::kWebm ? "video/webm" : "video/mp4";
}

namespace {

void check_size(const char* name, int value) {
  if (value < kMinMovieSize || value > kMaxMovieSize || value % 2 != 0) {
    throw std::invalid_argument(std::string(name) + " = " + std::to_string(value) +
                                ": allowed an even number from " + std::to_string(kMinMovieSize) +
                                " to " + std::to_string(kMaxMovieSize));
  }
}

}  // namespace

#ifndef GRAN_HAVE_LIBAV

bool movie_encoding_built() { return false; }

std::string movie_codec(MovieFormat) {
  throw EncoderUnavailable(
      "granserve was built without libavcodec, so it cannot encode movies: install the Debian "
      "packages libavcodec-dev libavformat-dev libswscale-dev libavutil-dev and build it again",
      "libavcodec-dev");
}

struct MovieEncoder::Impl {};

MovieEncoder::MovieEncoder(MovieFormat format, int width, int height, int fps) {
  check_size("width", width);
  check_size("height", height);
  if (fps < 1 || fps > 60) throw std::invalid_argument("fps: allowed 1 to 60");
  movie_codec(format);
}
MovieEncoder::~MovieEncoder() = default;
void MovieEncoder::add_frame(const std::vector<std::uint8_t>&) {}
std::string MovieEncoder::finish() { return {}; }
int MovieEncoder::frames() const { return 0; }
const std::string& MovieEncoder::codec() const {
  static const std::string none;
  return none;
}

#else

namespace {

/// The encoders of each format, best first.
std::vector<const char*> candidates(MovieFormat format) {
  if (format == MovieFormat::kWebm) return {"libvpx-vp9", "libvpx"};
  return {"libx264", "libopenh264", "mpeg4"};
}

std::string candidate_list(MovieFormat format) {
  std::string out;
  for (const char* name : candidates(format)) out += (out.empty() ? "" : ", ") + std::string(name);
  return out;
}

/// libav's message for an error code.
std::string av_message(int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(code, buf, sizeof buf);
  return buf;
}

void check(int code, const char* what) {
  if (code < 0) throw std::runtime_error(std::string("movie encoder: ") + what + ": " + av_message(code));
}

/// libx264 and libvpx report to stderr at AV_LOG_INFO; only errors are
/// worth a server's log.
void quiet_libav() {
  static std::once_flag once;
  std::call_once(once, [] { av_log_set_level(AV_LOG_ERROR); });
}

const AVCodec* find_encoder(MovieFormat format) {
  for (const char* name : candidates(format)) {
    if (const AVCodec* codec = avcodec_find_encoder_by_name(name)) return codec;
  }
  return nullptr;
}

/// The file in memory, for the AVIOContext's callbacks.
struct MemoryFile {
  std::string data;
  std::size_t pos = 0;
};

// FFmpeg 6.1 made the buffer of write_packet const.
#if LIBAVFORMAT_VERSION_MAJOR >= 61
using WriteBuffer = const std::uint8_t*;
#else
using WriteBuffer = std::uint8_t*;
#endif

int write_packet(void* opaque, WriteBuffer buf, int size) {
  auto& f = *static_cast<MemoryFile*>(opaque);
  const std::size_t n = static_cast<std::size_t>(size);
  if (f.pos + n > f.data.size()) f.data.resize(f.pos + n);
  std::memcpy(f.data.data() + f.pos, buf, n);
  f.pos += n;
  return size;
}

std::int64_t seek(void* opaque, std::int64_t offset, int whence) {
  auto& f = *static_cast<MemoryFile*>(opaque);
  const auto size = static_cast<std::int64_t>(f.data.size());
  if (whence & AVSEEK_SIZE) return size;
  std::int64_t base = 0;
  switch (whence & ~AVSEEK_FORCE) {
    case SEEK_SET: base = 0; break;
    case SEEK_CUR: base = static_cast<std::int64_t>(f.pos); break;
    case SEEK_END: base = size; break;
    default: return AVERROR(EINVAL);
  }
  const std::int64_t to = base + offset;
  if (to < 0) return AVERROR(EINVAL);
  f.pos = static_cast<std::size_t>(to);  // writing past the end grows the file
  return to;
}

/// Quality settings per encoder: visually clean for flat-coloured disks, at
/// a speed that keeps the encoder well below the renderer's cost.
void set_quality(AVCodecContext* c, const std::string& name, int width, int height, int fps) {
  const std::int64_t pixels_per_second = static_cast<std::int64_t>(width) * height * fps;
  if (name == "libx264") {
    av_opt_set(c->priv_data, "preset", "fast", 0);
    av_opt_set(c->priv_data, "crf", "20", 0);
  } else if (name == "libvpx-vp9") {
    av_opt_set(c->priv_data, "deadline", "realtime", 0);
    av_opt_set(c->priv_data, "cpu-used", "8", 0);
    av_opt_set(c->priv_data, "crf", "30", 0);
    c->bit_rate = 0;  // constant quality
  } else if (name == "libvpx") {
    av_opt_set(c->priv_data, "deadline", "realtime", 0);
    av_opt_set(c->priv_data, "cpu-used", "8", 0);
    av_opt_set(c->priv_data, "crf", "10", 0);
    c->bit_rate = pixels_per_second / 4;  // VP8's crf needs a ceiling
  } else {
    // libopenh264, mpeg4: a bit rate of about 0.2 bit per pixel.
    c->bit_rate = pixels_per_second / 5;
  }
}

}  // namespace

bool movie_encoding_built() { return true; }

std::string movie_codec(MovieFormat format) {
  if (const AVCodec* codec = find_encoder(format)) return codec->name;
  throw EncoderUnavailable(
      std::string("the linked libavcodec has no ") +
          (format == MovieFormat::kWebm ? "VP9 or VP8" : "H.264 or MPEG-4") +
          " encoder (tried " + candidate_list(format) + "): install Debian's libavcodec59, "
          "which is built with " +
          (format == MovieFormat::kWebm ? "libvpx" : "libx264"),
      "libavcodec59");
}

struct MovieEncoder::Impl {
  MovieFormat format = MovieFormat::kMp4;
  int width = 0, height = 0;
  std::string codec_name;
  MemoryFile file;
  AVFormatContext* fmt = nullptr;
  AVIOContext* io = nullptr;
  AVCodecContext* enc = nullptr;
  AVStream* stream = nullptr;
  SwsContext* sws = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  int frames = 0;
  bool header_written = false;
  bool finished = false;

  ~Impl() {
    av_packet_free(&packet);
    av_frame_free(&frame);
    sws_freeContext(sws);
    avcodec_free_context(&enc);
    if (io) {
      av_freep(&io->buffer);
      avio_context_free(&io);
    }
    if (fmt) fmt->pb = nullptr;
    avformat_free_context(fmt);
  }

  /// Muxes every packet the encoder has ready.
  void drain() {
    for (;;) {
      const int r = avcodec_receive_packet(enc, packet);
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return;
      check(r, "receiving a packet");
      av_packet_rescale_ts(packet, enc->time_base, stream->time_base);
      packet->stream_index = stream->index;
      const int w = av_interleaved_write_frame(fmt, packet);  // takes the packet's data
      check(w, "writing a packet");
    }
  }
};

MovieEncoder::MovieEncoder(MovieFormat format, int width, int height, int fps)
    : impl_(std::make_unique<Impl>()) {
  check_size("width", width);
  check_size("height", height);
  if (fps < 1 || fps > 60) {
    throw std::invalid_argument("fps = " + std::to_string(fps) + ": allowed 1 to 60");
  }
  quiet_libav();
  const AVCodec* codec = find_encoder(format);
  if (!codec) movie_codec(format);  // throws EncoderUnavailable
  Impl& m = *impl_;
  m.format = format;
  m.width = width;
  m.height = height;
  m.codec_name = codec->name;

  check(avformat_alloc_output_context2(&m.fmt, nullptr, to_string(format), nullptr),
        "choosing the container");
  constexpr int kIoBuffer = 1 << 16;
  auto* buffer = static_cast<unsigned char*>(av_malloc(kIoBuffer));
  if (!buffer) throw std::bad_alloc();
  m.io = avio_alloc_context(buffer, kIoBuffer, 1, &m.file, nullptr, write_packet, seek);
  if (!m.io) {
    av_free(buffer);
    throw std::bad_alloc();
  }
  m.fmt->pb = m.io;
  m.fmt->flags |= AVFMT_FLAG_CUSTOM_IO;

  m.enc = avcodec_alloc_context3(codec);
  if (!m.enc) throw std::bad_alloc();
  AVCodecContext* c = m.enc;
  c->width = width;
  c->height = height;
  c->time_base = AVRational{1, fps};
  c->framerate = AVRational{fps, 1};
  c->pix_fmt = AV_PIX_FMT_YUV420P;
  c->gop_size = 2 * fps;  // a key frame every 2 s: quick seeking in a talk
  c->thread_count = 1;    // one core per movie; the sessions keep the others
  c->color_range = AVCOL_RANGE_MPEG;
  c->colorspace = AVCOL_SPC_BT709;
  c->color_primaries = AVCOL_PRI_BT709;
  c->color_trc = AVCOL_TRC_BT709;
  if (m.fmt->oformat->flags & AVFMT_GLOBALHEADER) c->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  set_quality(c, m.codec_name, width, height, fps);
  check(avcodec_open2(c, codec, nullptr), "opening the encoder");

  m.stream = avformat_new_stream(m.fmt, nullptr);
  if (!m.stream) throw std::bad_alloc();
  m.stream->time_base = c->time_base;
  m.stream->avg_frame_rate = c->framerate;
  check(avcodec_parameters_from_context(m.stream->codecpar, c), "copying the stream parameters");
  check(avformat_write_header(m.fmt, nullptr), "writing the header");
  m.header_written = true;

  m.sws = sws_getContext(width, height, AV_PIX_FMT_RGB24, width, height, AV_PIX_FMT_YUV420P,
                         SWS_BICUBIC, nullptr, nullptr, nullptr);
  if (!m.sws) throw std::runtime_error("movie encoder: no RGB to yuv420p conversion");
  // Full-range RGB in, limited-range BT.709 out, as the stream is tagged.
  sws_setColorspaceDetails(m.sws, sws_getCoefficients(SWS_CS_DEFAULT), 1,
                           sws_getCoefficients(SWS_CS_ITU709), 0, 0, 1 << 16, 1 << 16);
  m.frame = av_frame_alloc();
  m.packet = av_packet_alloc();
  if (!m.frame || !m.packet) throw std::bad_alloc();
  m.frame->format = AV_PIX_FMT_YUV420P;
  m.frame->width = width;
  m.frame->height = height;
  m.frame->color_range = c->color_range;
  m.frame->colorspace = c->colorspace;
  m.frame->color_primaries = c->color_primaries;
  m.frame->color_trc = c->color_trc;
  check(av_frame_get_buffer(m.frame, 0), "allocating a frame");
}

MovieEncoder::~MovieEncoder() = default;

void MovieEncoder::add_frame(const std::vector<std::uint8_t>& rgb) {
  Impl& m = *impl_;
  if (m.finished) throw std::logic_error("movie encoder: add_frame() after finish()");
  const std::size_t want = static_cast<std::size_t>(m.width) * static_cast<std::size_t>(m.height) * 3;
  if (rgb.size() != want) {
    throw std::invalid_argument("movie frame of " + std::to_string(rgb.size()) + " bytes: a " +
                                std::to_string(m.width) + " x " + std::to_string(m.height) +
                                " RGB frame has " + std::to_string(want));
  }
  check(av_frame_make_writable(m.frame), "reusing the frame");
  const std::uint8_t* src[1] = {rgb.data()};
  const int stride[1] = {3 * m.width};
  sws_scale(m.sws, src, stride, 0, m.height, m.frame->data, m.frame->linesize);
  m.frame->pts = m.frames;
  check(avcodec_send_frame(m.enc, m.frame), "encoding a frame");
  ++m.frames;
  m.drain();
}

std::string MovieEncoder::finish() {
  Impl& m = *impl_;
  if (m.finished) throw std::logic_error("movie encoder: finish() called twice");
  m.finished = true;
  check(avcodec_send_frame(m.enc, nullptr), "flushing the encoder");
  m.drain();
  check(av_write_trailer(m.fmt), "writing the trailer");
  avio_flush(m.io);
  return std::move(m.file.data);
}

int MovieEncoder::frames() const { return impl_->frames; }
const std::string& MovieEncoder::codec() const { return impl_->codec_name; }

#endif  // GRAN_HAVE_LIBAV

}  // namespace gran
