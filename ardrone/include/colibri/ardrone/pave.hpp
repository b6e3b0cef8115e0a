// PaVE ("Parrot Video Encapsulation"): the header the AR.Drone 2.0 puts before each H.264 frame
// on its video stream (TCP port 5555). Reassembly from a byte stream that arrives in pieces of any
// size, with resynchronisation on bytes that belong to no valid header.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace colibri::ardrone {

/// One frame's header fields (little-endian on the wire) and its H.264 payload.
struct PaveFrame {
  std::uint8_t version = 0;
  std::uint8_t codec = 0;            ///< 4: H.264
  std::uint16_t header_size = 0;     ///< 64 or 68 bytes
  std::uint32_t payload_size = 0;
  std::uint16_t encoded_width = 0, encoded_height = 0;  ///< px (the codec's macroblock-rounded size)
  std::uint16_t display_width = 0, display_height = 0;  ///< px
  std::uint32_t frame_number = 0;
  std::uint32_t timestamp_ms = 0;    ///< the drone's clock
  std::uint8_t total_chunks = 0, chunk_index = 0;
  std::uint8_t frame_type = 0;       ///< 1 IDR, 2 I, 3 P
  std::uint8_t control = 0;
  std::uint64_t stream_byte_position = 0;
  std::uint16_t stream_id = 0;
  std::uint8_t total_slices = 0, slice_index = 0;
  std::uint8_t header1_size = 0, header2_size = 0;  ///< SPS and PPS sizes at the payload's start (IDR)
  std::uint32_t advertised_size = 0;
  std::vector<std::uint8_t> payload;
};

inline constexpr std::uint8_t kPaveCodecH264 = 4;
inline constexpr std::uint8_t kPaveFrameIdr = 1;

/// What the parser did with the bytes it was given.
struct PaveStats {
  std::uint64_t frames = 0;
  std::uint64_t skipped_bytes = 0;  ///< before a signature, or in a header that failed its checks
  std::uint64_t bad_headers = 0;    ///< "PaVE" found with impossible fields
};

class PaveParser {
 public:
  /// Appends bytes from the stream.
  void feed(std::span<const std::uint8_t> bytes);
  /// The next complete frame, if one is buffered.
  std::optional<PaveFrame> next();
  /// Bytes buffered that do not (yet) make a frame: at the stream's end, a truncated tail.
  std::size_t pending() const { return buf_.size() - start_; }
  const PaveStats& stats() const { return stats_; }

  /// Checks that bound a plausible header: a larger header or payload is garbage, not a frame.
  static constexpr std::size_t kMinHeader = 64, kMaxHeader = 255, kMaxPayload = 4u << 20;

 private:
  std::vector<std::uint8_t> buf_;
  std::size_t start_ = 0;
  PaveStats stats_;
  void skip(std::size_t n);
};

/// Every frame of a whole stream in memory (a capture file), the rest in `stats`/`pending`.
struct PaveSplit {
  std::vector<PaveFrame> frames;
  PaveStats stats;
  std::size_t truncated_tail = 0;  ///< bytes at the end that started a frame it did not finish
};
PaveSplit split_pave(std::span<const std::uint8_t> stream);

/// A frame on the wire: the 68-byte header the AR.Drone 2.0 sends (header_size and payload_size
/// taken from the payload), then the payload.
std::vector<std::uint8_t> encode_pave(const PaveFrame& f);

}  // namespace colibri::ardrone
