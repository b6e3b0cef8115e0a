// H.264 decoding with libavcodec and conversion to BGR with libswscale (video_decoder.hpp).
#include "colibri/ardrone/video_decoder.hpp"

#include <stdexcept>

#include <opencv2/imgproc.hpp>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavutil/frame.h>
#include <libavutil/imgutils.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

namespace colibri::ardrone {

namespace {
// What a libavcodec coder owns, freed in reverse order.
struct AvState {
  AVCodecContext* ctx = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* sws = nullptr;
  AvState() = default;
  AvState(const AvState&) = delete;
  AvState& operator=(const AvState&) = delete;
  ~AvState() {
    sws_freeContext(sws);
    av_packet_free(&packet);
    av_frame_free(&frame);
    avcodec_free_context(&ctx);
  }
};

// Y'CbCr (channels Y, U, V) to B, G, R, ITU-R BT.601: rows B, G, R; the last column the offsets.
constexpr float kYs = 255.0f / 219.0f, kCs = 255.0f / 224.0f;  // video range: Y 16-235, Cb/Cr 16-240
const cv::Matx34f kBt601VideoToBgr(kYs, 1.772f * kCs, 0.0f, -16.0f * kYs - 128.0f * 1.772f * kCs,                                 //
                                   kYs, -0.344136f * kCs, -0.714136f * kCs, -16.0f * kYs + 128.0f * (0.344136f + 0.714136f) * kCs,  //
                                   kYs, 0.0f, 1.402f * kCs, -16.0f * kYs - 128.0f * 1.402f * kCs);
const cv::Matx34f kBt601FullToBgr(1.0f, 1.772f, 0.0f, -128.0f * 1.772f,                       //
                                  1.0f, -0.344136f, -0.714136f, 128.0f * (0.344136f + 0.714136f),  //
                                  1.0f, 0.0f, 1.402f, -128.0f * 1.402f);
}  // namespace

struct H264Decoder::Codec : AvState {
  cv::Mat chroma[2];  // U and V interpolated to the full picture size
  cv::Mat yuv;        // Y, U, V interleaved
};

H264Decoder::H264Decoder() : c_(std::make_unique<Codec>()) {
  av_log_set_level(AV_LOG_ERROR);  // libavcodec's chatter is not the user's business; errors are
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
  const auto format = static_cast<AVPixelFormat>(f->format);
  VideoImage img;
  if (format == AV_PIX_FMT_YUV420P || format == AV_PIX_FMT_YUVJ420P) {
    // The 4:2:0 chroma interpolated (bilinear) to every pixel before the conversion, not copied to
    // 2x2 blocks as swscale's fast path to BGR does: the mark is found by its colour, and blocky
    // colour edges move its blobs' centroids. Rendered frames of the eight through the emulator's
    // 1.5 Mbit/s stream: fixes moved by 13.8 mm rms in x from the uncompressed image's before,
    // 7.4 mm after (tests/test_video_vision.cpp). Done with OpenCV because swscale's interpolating
    // paths (SWS_FULL_CHR_H_INT | SWS_ACCURATE_RND, or 4:4:4 input) cost 2-3 ms a frame; decoding
    // with this takes 0.9 ms instead of 0.7.
    const cv::Size size(f->width, f->height), half((f->width + 1) / 2, (f->height + 1) / 2);
    for (int k = 0; k < 2; ++k)
      cv::resize(cv::Mat(half, CV_8UC1, f->data[k + 1], static_cast<std::size_t>(f->linesize[k + 1])), c_->chroma[k], size, 0, 0, cv::INTER_LINEAR);
    const cv::Mat planes[3] = {cv::Mat(size, CV_8UC1, f->data[0], static_cast<std::size_t>(f->linesize[0])), c_->chroma[0], c_->chroma[1]};
    cv::merge(planes, 3, c_->yuv);
    // ITU-R BT.601, swscale's default too: video range (Y 16-235) for yuv420p, full for yuvj420p.
    cv::transform(c_->yuv, img.bgr, format == AV_PIX_FMT_YUVJ420P ? kBt601FullToBgr : kBt601VideoToBgr);
  } else {
    c_->sws = sws_getCachedContext(c_->sws, f->width, f->height, format, f->width, f->height, AV_PIX_FMT_BGR24, SWS_BILINEAR,
                                   nullptr, nullptr, nullptr);
    if (!c_->sws) {
      ++errors_;
      return std::nullopt;
    }
    img.bgr.create(f->height, f->width, CV_8UC3);
    std::uint8_t* dst[1] = {img.bgr.data};
    const int dst_stride[1] = {static_cast<int>(img.bgr.step[0])};
    sws_scale(c_->sws, f->data, f->linesize, 0, f->height, dst, dst_stride);
  }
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

struct H264Encoder::Codec : AvState {};

H264Encoder::H264Encoder(int width, int height, int fps, int gop) : c_(std::make_unique<Codec>()) {
  av_log_set_level(AV_LOG_ERROR);
  const AVCodec* codec = avcodec_find_encoder(AV_CODEC_ID_H264);
  if (!codec) throw std::runtime_error("libavcodec has no H.264 encoder");
  AVCodecContext* c = c_->ctx = avcodec_alloc_context3(codec);
  c_->frame = av_frame_alloc();
  c_->packet = av_packet_alloc();
  if (!c || !c_->frame || !c_->packet) throw std::runtime_error("libavcodec: out of memory");
  c->width = width;
  c->height = height;
  c->time_base = AVRational{1, fps};
  c->framerate = AVRational{fps, 1};
  c->gop_size = gop;
  c->max_b_frames = 0;
  c->pix_fmt = AV_PIX_FMT_YUV420P;
  c->thread_count = 1;
  c->bit_rate = 1500000;  // about the drone's own stream
  av_opt_set(c->priv_data, "preset", "ultrafast", 0);
  av_opt_set(c->priv_data, "tune", "zerolatency", 0);
  if (avcodec_open2(c, codec, nullptr) < 0) throw std::runtime_error("libavcodec: cannot open the H.264 encoder");
  c_->frame->format = c->pix_fmt;
  c_->frame->width = width;
  c_->frame->height = height;
  if (av_frame_get_buffer(c_->frame, 0) < 0) throw std::runtime_error("libavcodec: out of memory");
  // Chroma filtered down to 4:2:0 from every pixel (bicubic), as a camera's ISP does, not point-sampled.
  c_->sws = sws_getContext(width, height, AV_PIX_FMT_BGR24, width, height, AV_PIX_FMT_YUV420P,
                           SWS_BICUBIC | SWS_FULL_CHR_H_INP | SWS_ACCURATE_RND, nullptr, nullptr, nullptr);
  if (!c_->sws) throw std::runtime_error("libswscale: no BGR to YUV conversion");
}

H264Encoder::~H264Encoder() = default;

std::vector<std::uint8_t> H264Encoder::encode(const cv::Mat& bgr, bool* idr) {
  AVCodecContext* c = c_->ctx;
  if (bgr.type() != CV_8UC3 || bgr.cols != c->width || bgr.rows != c->height)
    throw std::runtime_error("H.264 encoder: image is not " + std::to_string(c->width) + "x" + std::to_string(c->height) + " BGR");
  if (av_frame_make_writable(c_->frame) < 0) throw std::runtime_error("libavcodec: frame not writable");
  const std::uint8_t* src[1] = {bgr.data};
  const int src_stride[1] = {static_cast<int>(bgr.step[0])};
  sws_scale(c_->sws, src, src_stride, 0, c->height, c_->frame->data, c_->frame->linesize);
  c_->frame->pts = pts_++;
  std::vector<std::uint8_t> out;
  if (avcodec_send_frame(c, c_->frame) < 0) throw std::runtime_error("libavcodec: encoding failed");
  bool key = false;
  while (avcodec_receive_packet(c, c_->packet) == 0) {
    out.insert(out.end(), c_->packet->data, c_->packet->data + c_->packet->size);
    key = key || (c_->packet->flags & AV_PKT_FLAG_KEY) != 0;
    av_packet_unref(c_->packet);
  }
  if (idr) *idr = key;
  return out;
}

}  // namespace colibri::ardrone
