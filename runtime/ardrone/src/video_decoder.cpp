// H.264 decoding with libavcodec and conversion to BGR with libswscale (video_decoder.hpp).
#include "colibri/ardrone/video_decoder.hpp"

#include <stdexcept>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavutil/frame.h>
#include <libavutil/imgutils.h>
#include <libswscale/swscale.h>
}

namespace colibri::ardrone {

struct H264Decoder::Codec {
  AVCodecContext* ctx = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* sws = nullptr;
  ~Codec() {
    sws_freeContext(sws);
    av_packet_free(&packet);
    av_frame_free(&frame);
    avcodec_free_context(&ctx);
  }
};

H264Decoder::H264Decoder() : c_(std::make_unique<Codec>()) {
  const AVCodec* codec = avcodec_find_decoder(AV_CODEC_ID_H264);
  if (!codec) throw std::runtime_error("libavcodec has no H.264 decoder");
  c_->ctx = avcodec_alloc_context3(codec);
  c_->frame = av_frame_alloc();
  c_->packet = av_packet_alloc();
  if (!c_->ctx || !c_->frame || !c_->packet) throw std::runtime_error("libavcodec: out of memory");
  c_->ctx->thread_count = 1;  // frame threads would delay each picture by a frame per thread
  c_->ctx->flags |= AV_CODEC_FLAG_LOW_DELAY;
  if (avcodec_open2(c_->ctx, codec, nullptr) < 0) throw std::runtime_error("libavcodec: cannot open the H.264 decoder");
}

H264Decoder::~H264Decoder() = default;

std::optional<VideoImage> H264Decoder::receive(std::uint32_t frame_number, std::uint32_t timestamp_ms, double arrival_s) {
  const int r = avcodec_receive_frame(c_->ctx, c_->frame);
  if (r < 0) return std::nullopt;  // EAGAIN: no picture yet; EOF: drained
  const AVFrame* f = c_->frame;
  c_->sws = sws_getCachedContext(c_->sws, f->width, f->height, static_cast<AVPixelFormat>(f->format), f->width, f->height,
                                 AV_PIX_FMT_BGR24, SWS_BILINEAR, nullptr, nullptr, nullptr);
  if (!c_->sws) {
    ++errors_;
    return std::nullopt;
  }
  VideoImage img;
  img.bgr.create(f->height, f->width, CV_8UC3);
  std::uint8_t* dst[1] = {img.bgr.data};
  const int dst_stride[1] = {static_cast<int>(img.bgr.step[0])};
  sws_scale(c_->sws, f->data, f->linesize, 0, f->height, dst, dst_stride);
  img.frame_number = frame_number;
  img.timestamp_ms = timestamp_ms;
  img.arrival_s = arrival_s;
  av_frame_unref(c_->frame);
  return img;
}

std::optional<VideoImage> H264Decoder::decode(const PaveFrame& f, double arrival_s) {
  if (f.payload.empty()) return std::nullopt;
  AVPacket* p = c_->packet;
  if (av_new_packet(p, static_cast<int>(f.payload.size())) < 0) throw std::runtime_error("libavcodec: out of memory");
  std::copy(f.payload.begin(), f.payload.end(), p->data);
  const int r = avcodec_send_packet(c_->ctx, p);
  av_packet_unref(p);
  if (r < 0) {
    ++errors_;
    return std::nullopt;
  }
  std::optional<VideoImage> img = receive(f.frame_number, f.timestamp_ms, arrival_s);
  // The encoded size is rounded up to whole macroblocks (640x368): keep the display size.
  if (img && f.display_width && f.display_height && img->bgr.cols >= f.display_width && img->bgr.rows >= f.display_height)
    img->bgr = img->bgr(cv::Rect(0, 0, f.display_width, f.display_height)).clone();
  return img;
}

std::vector<VideoImage> H264Decoder::flush() {
  std::vector<VideoImage> out;
  if (avcodec_send_packet(c_->ctx, nullptr) < 0) return out;
  while (auto img = receive(0, 0, 0.0)) out.push_back(std::move(*img));
  return out;
}

}  // namespace colibri::ardrone
