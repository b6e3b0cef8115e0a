// H.264 frames of the PaVE stream decoded with FFmpeg's libavcodec into BGR images for the marker
// vision, each stamped with the drone's PaVE timestamp and the ground station's arrival time.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "colibri/ardrone/pave.hpp"

namespace colibri::ardrone {

struct VideoImage {
  cv::Mat bgr;                     ///< CV_8UC3, the display size (640x360 on the front camera)
  std::uint32_t frame_number = 0;  ///< PaVE
  std::uint32_t timestamp_ms = 0;  ///< PaVE, the drone's clock
  double arrival_s = 0.0;          ///< s, the link's clock when the frame's last byte arrived
};

/// One decoder per stream: H.264 carries state from frame to frame (a P frame needs the ones
/// before it back to an IDR frame). Single-threaded, low-delay: a picture comes out for the frame
/// that went in.
class H264Decoder {
 public:
  H264Decoder();  ///< throws std::runtime_error when libavcodec has no H.264 decoder
  ~H264Decoder();
  H264Decoder(const H264Decoder&) = delete;
  H264Decoder& operator=(const H264Decoder&) = delete;

  /// Decodes one frame. Empty when the codec has no picture yet (P frames before the first IDR)
  /// or the payload is corrupt (counted in errors(); the stream goes on).
  std::optional<VideoImage> decode(const PaveFrame& f, double arrival_s);
  /// Pictures the codec still holds at the end of a stream.
  std::vector<VideoImage> flush();
  std::uint64_t errors() const { return errors_; }

 private:
  struct Codec;
  std::unique_ptr<Codec> c_;
  std::uint64_t errors_ = 0;
  std::optional<VideoImage> receive(std::uint32_t frame_number, std::uint32_t timestamp_ms, double arrival_s);
};

/// The drone's side (the emulator): BGR images to H.264 with libavcodec (libx264, zero latency:
/// no B frames, no look-ahead), an IDR frame every `gop` frames.
class H264Encoder {
 public:
  H264Encoder(int width, int height, int fps, int gop = 30);  ///< throws std::runtime_error
  ~H264Encoder();
  H264Encoder(const H264Encoder&) = delete;
  H264Encoder& operator=(const H264Encoder&) = delete;
  /// One image (CV_8UC3, width x height) to one access unit; `idr` tells whether it is an IDR frame.
  std::vector<std::uint8_t> encode(const cv::Mat& bgr, bool* idr);

 private:
  struct Codec;
  std::unique_ptr<Codec> c_;
  std::int64_t pts_ = 0;
};

}  // namespace colibri::ardrone
