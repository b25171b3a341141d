#include "tests/support/movie_decode.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libswscale/swscale.h>
}

namespace gran_test {
namespace {

struct Reader {
  const std::string* data = nullptr;
  std::size_t pos = 0;
};

int read_packet(void* opaque, std::uint8_t* buf, int size) {
  auto& r = *static_cast<Reader*>(opaque);
  if (r.pos >= r.data->size()) return AVERROR_EOF;
  const std::size_t n = std::min(static_cast<std::size_t>(size), r.data->size() - r.pos);
  std::memcpy(buf, r.data->data() + r.pos, n);
  r.pos += n;
  return static_cast<int>(n);
}

std::int64_t seek(void* opaque, std::int64_t offset, int whence) {
  auto& r = *static_cast<Reader*>(opaque);
  const auto size = static_cast<std::int64_t>(r.data->size());
  if (whence & AVSEEK_SIZE) return size;
  std::int64_t base = 0;
  switch (whence & ~AVSEEK_FORCE) {
    case SEEK_SET: base = 0; break;
    case SEEK_CUR: base = static_cast<std::int64_t>(r.pos); break;
    case SEEK_END: base = size; break;
    default: return AVERROR(EINVAL);
  }
  if (base + offset < 0 || base + offset > size) return AVERROR(EINVAL);
  r.pos = static_cast<std::size_t>(base + offset);
  return base + offset;
}

struct Decoder {
  Reader reader;
  AVIOContext* io = nullptr;
  AVFormatContext* fmt = nullptr;
  AVCodecContext* dec = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* sws = nullptr;
  ~Decoder() {
    sws_freeContext(sws);
    av_packet_free(&packet);
    av_frame_free(&frame);
    avcodec_free_context(&dec);
    avformat_close_input(&fmt);
    if (io) {
      av_freep(&io->buffer);
      avio_context_free(&io);
    }
  }
};

void check(int code, const char* what) {
  if (code < 0) {
    char buf[AV_ERROR_MAX_STRING_SIZE] = {};
    av_strerror(code, buf, sizeof buf);
    throw std::runtime_error(std::string(what) + ": " + buf);
  }
}

void take_frames(Decoder& d, DecodedMovie& out) {
  for (;;) {
    const int r = avcodec_receive_frame(d.dec, d.frame);
    if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return;
    check(r, "decoding");
    const int w = d.frame->width, h = d.frame->height;
    d.sws = sws_getCachedContext(d.sws, w, h, static_cast<AVPixelFormat>(d.frame->format), w, h,
                                 AV_PIX_FMT_RGB24, SWS_BICUBIC, nullptr, nullptr, nullptr);
    if (!d.sws) throw std::runtime_error("no conversion to RGB");
    // The encoder's matrix: limited-range BT.709 to full-range RGB.
    sws_setColorspaceDetails(d.sws, sws_getCoefficients(SWS_CS_ITU709), 0,
                             sws_getCoefficients(SWS_CS_DEFAULT), 1, 0, 1 << 16, 1 << 16);
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3);
    std::uint8_t* dst[1] = {rgb.data()};
    const int stride[1] = {3 * w};
    sws_scale(d.sws, d.frame->data, d.frame->linesize, 0, h, dst, stride);
    out.frames.push_back(std::move(rgb));
    av_frame_unref(d.frame);
  }
}

}  // namespace

DecodedMovie decode_movie(const std::string& bytes) {
  DecodedMovie out;
  try {
    Decoder d;
    d.reader.data = &bytes;
    constexpr int kBuffer = 1 << 16;
    auto* buffer = static_cast<unsigned char*>(av_malloc(kBuffer));
    d.io = avio_alloc_context(buffer, kBuffer, 0, &d.reader, read_packet, nullptr, seek);
    d.fmt = avformat_alloc_context();
    d.fmt->pb = d.io;
    d.fmt->flags |= AVFMT_FLAG_CUSTOM_IO;
    check(avformat_open_input(&d.fmt, nullptr, nullptr, nullptr), "opening");
    check(avformat_find_stream_info(d.fmt, nullptr), "reading the streams");
    out.container = d.fmt->iformat->name;
    const AVCodec* codec = nullptr;
    const int index = av_find_best_stream(d.fmt, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
    check(index, "finding the video stream");
    AVStream* stream = d.fmt->streams[index];
    d.dec = avcodec_alloc_context3(codec);
    check(avcodec_parameters_to_context(d.dec, stream->codecpar), "reading the codec parameters");
    check(avcodec_open2(d.dec, codec, nullptr), "opening the decoder");
    out.codec = codec->name;
    out.width = d.dec->width;
    out.height = d.dec->height;
    out.fps = av_q2d(stream->avg_frame_rate);
    d.frame = av_frame_alloc();
    d.packet = av_packet_alloc();
    while (av_read_frame(d.fmt, d.packet) >= 0) {
      if (d.packet->stream_index == index) check(avcodec_send_packet(d.dec, d.packet), "sending a packet");
      av_packet_unref(d.packet);
      take_frames(d, out);
    }
    check(avcodec_send_packet(d.dec, nullptr), "flushing");
    take_frames(d, out);
  } catch (const std::exception& e) {
    out.error = e.what();
  }
  return out;
}

}  // namespace gran_test
