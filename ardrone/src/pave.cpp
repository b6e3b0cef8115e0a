// PaVE reassembly (pave.hpp). Hand-written: FFmpeg's demuxers do not know Parrot's header.
#include "colibri/ardrone/pave.hpp"

#include <algorithm>
#include <cstring>

namespace colibri::ardrone {

namespace {

constexpr std::uint8_t kSignature[4] = {'P', 'a', 'V', 'E'};

std::uint16_t u16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
std::uint32_t u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) | (static_cast<std::uint32_t>(p[2]) << 16) |
         (static_cast<std::uint32_t>(p[3]) << 24);
}

}  // namespace

void PaveParser::feed(std::span<const std::uint8_t> bytes) {
  // Drop what has been consumed before growing (frames are parsed as they complete).
  if (start_ > 0 && start_ >= buf_.size() / 2) {
    buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(start_));
    start_ = 0;
  }
  buf_.insert(buf_.end(), bytes.begin(), bytes.end());
}

void PaveParser::skip(std::size_t n) {
  start_ += n;
  stats_.skipped_bytes += n;
}

std::optional<PaveFrame> PaveParser::next() {
  for (;;) {
    const std::uint8_t* b = buf_.data() + start_;
    const std::size_t n = pending();
    // Find the signature; keep up to 3 trailing bytes that could start one.
    const std::uint8_t* sig = std::search(b, b + n, std::begin(kSignature), std::end(kSignature));
    if (sig == b + n) {
      if (n > 3) skip(n - 3);
      return std::nullopt;
    }
    if (sig != b) {
      skip(static_cast<std::size_t>(sig - b));
      continue;
    }
    if (n < kMinHeader) return std::nullopt;
    const std::uint16_t header = u16(b + 6);
    const std::uint32_t payload = u32(b + 8);
    if (header < kMinHeader || header > kMaxHeader || payload == 0 || payload > kMaxPayload) {
      ++stats_.bad_headers;
      skip(1);  // then search for the next signature
      continue;
    }
    if (n < header + static_cast<std::size_t>(payload)) return std::nullopt;
    PaveFrame f;
    f.version = b[4];
    f.codec = b[5];
    f.header_size = header;
    f.payload_size = payload;
    f.encoded_width = u16(b + 12);
    f.encoded_height = u16(b + 14);
    f.display_width = u16(b + 16);
    f.display_height = u16(b + 18);
    f.frame_number = u32(b + 20);
    f.timestamp_ms = u32(b + 24);
    f.total_chunks = b[28];
    f.chunk_index = b[29];
    f.frame_type = b[30];
    f.control = b[31];
    f.stream_byte_position = static_cast<std::uint64_t>(u32(b + 32)) | (static_cast<std::uint64_t>(u32(b + 36)) << 32);
    f.stream_id = u16(b + 40);
    f.total_slices = b[42];
    f.slice_index = b[43];
    f.header1_size = b[44];
    f.header2_size = b[45];
    f.advertised_size = u32(b + 48);
    f.payload.assign(b + header, b + header + payload);
    start_ += header + static_cast<std::size_t>(payload);
    ++stats_.frames;
    return f;
  }
}

std::vector<std::uint8_t> encode_pave(const PaveFrame& f) {
  std::vector<std::uint8_t> b(68 + f.payload.size(), 0);  // sized once: GCC 12 misreads an insert at the end
  auto put16 = [&](std::size_t at, std::uint16_t v) { b[at] = static_cast<std::uint8_t>(v), b[at + 1] = static_cast<std::uint8_t>(v >> 8); };
  auto put32 = [&](std::size_t at, std::uint32_t v) {
    for (std::size_t i = 0; i < 4; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
  };
  std::copy(std::begin(kSignature), std::end(kSignature), b.begin());
  b[4] = f.version;
  b[5] = f.codec;
  put16(6, 68);
  put32(8, static_cast<std::uint32_t>(f.payload.size()));
  put16(12, f.encoded_width);
  put16(14, f.encoded_height);
  put16(16, f.display_width);
  put16(18, f.display_height);
  put32(20, f.frame_number);
  put32(24, f.timestamp_ms);
  b[28] = f.total_chunks;
  b[29] = f.chunk_index;
  b[30] = f.frame_type;
  b[31] = f.control;
  put32(32, static_cast<std::uint32_t>(f.stream_byte_position));
  put32(36, static_cast<std::uint32_t>(f.stream_byte_position >> 32));
  put16(40, f.stream_id);
  b[42] = f.total_slices;
  b[43] = f.slice_index;
  b[44] = f.header1_size;
  b[45] = f.header2_size;
  put32(48, static_cast<std::uint32_t>(f.payload.size()));
  std::copy(f.payload.begin(), f.payload.end(), b.begin() + 68);
  return b;
}

PaveSplit split_pave(std::span<const std::uint8_t> stream) {
  PaveParser p;
  p.feed(stream);
  PaveSplit out;
  while (auto f = p.next()) out.frames.push_back(std::move(*f));
  out.stats = p.stats();
  out.truncated_tail = p.pending();
  return out;
}

}  // namespace colibri::ardrone
