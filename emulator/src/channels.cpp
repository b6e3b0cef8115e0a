// The emulated drone's navdata and video channels (channels.hpp).
#include "channels.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "colibri/ardrone/pave.hpp"

namespace colibri::emulator {

using namespace colibri::ardrone;

namespace {

// Whether te (s) lies in the last length_s of a period of every_s (0: never): the navdata bursts'
// and the periodic video freezes' schedule.
bool at_end_of_period(double te, double every_s, double length_s) {
  return every_s > 0.0 && std::fmod(te, every_s) >= every_s - length_s;
}

}  // namespace

NavdataChannel::NavdataChannel(const Faults& f, std::uint64_t seed, EmulatorStats& st)
    : f_(f), st_(st), rng_(seed * 0x9E3779B97F4A7C15ull + 17) {}

bool NavdataChannel::due(double te, bool demo_mode) {
  const bool silent = te >= f_.navdata_silent_from_s && te < f_.navdata_silent_to_s;
  const bool in_burst = at_end_of_period(te, f_.burst_every_s, f_.burst_s);
  const double period = demo_mode ? 1.0 / 15.0 : (in_burst ? 1.0 / f_.burst_rate_hz : 0.0);
  if (silent || te + 1e-9 < next_packet_t_) return false;
  next_packet_t_ = te + period;
  return true;
}

void NavdataChannel::post(double te, std::vector<std::uint8_t> b, std::uint32_t sequence) {
  if (unit_(rng_) < f_.navdata_corrupt) b[16 + static_cast<std::size_t>(unit_(rng_) * static_cast<double>(b.size() - 24))] ^= 0x5A;
  if (unit_(rng_) < f_.navdata_loss) {
    ++st_.navdata_dropped;
    return;
  }
  Pending pk{te + f_.navdata_latency_s + f_.navdata_jitter_s * unit_(rng_), std::move(b), sequence};
  if (held_) {
    out_.push_back(std::move(pk));
    out_.push_back(std::move(*held_));
    held_.reset();
  } else if (unit_(rng_) < f_.navdata_reorder) {
    held_ = std::move(pk);
  } else {
    out_.push_back(std::move(pk));
  }
}

std::uint32_t NavdataChannel::deliver(double te, UdpSocket& sock, const Endpoint& client) {
  std::uint32_t last = 0;
  for (auto it = out_.begin(); it != out_.end();) {
    if (it->due <= te + 1e-9) {
      sock.send_to(client, it->bytes);
      ++st_.navdata_sent;
      last = std::max(last, it->sequence);
      it = out_.erase(it);
    } else {
      ++it;
    }
  }
  return last;
}

VideoChannel::VideoChannel(const EmulatorOptions& o, const CameraParams& cam, EmulatorStats& st) : o_(o), cam_(cam), st_(st) {
  if (o.video) listen_.emplace(o.host, o.port_base + 1);
}

void VideoChannel::accept() {
  if (listen_ && !stream_) stream_ = listen_->accept(0.0);
}

void VideoChannel::send(const sim::CameraFrame& frame, double t_drone_s, double te) {
  const Faults& f = o_.faults;
  const bool frozen = (te >= f.video_freeze_from_s && te < f.video_freeze_to_s) || at_end_of_period(te, f.video_freeze_every_s, f.video_freeze_s);
  if (!stream_ || frozen) return;
  if (!encoder_) encoder_.emplace(cam_.width, cam_.height, 30);
  bool idr = false;
  PaveFrame pf;
  pf.version = 2;
  pf.codec = kPaveCodecH264;
  pf.payload = encoder_->encode(frame.bgr, &idr);
  pf.encoded_width = pf.display_width = static_cast<std::uint16_t>(cam_.width);
  pf.encoded_height = pf.display_height = static_cast<std::uint16_t>(cam_.height);
  pf.frame_number = frame_no_ + 1;
  pf.timestamp_ms = static_cast<std::uint32_t>(std::llround(1e3 * t_drone_s));
  pf.frame_type = idr ? kPaveFrameIdr : 3;
  pf.total_chunks = 1;
  if (pf.payload.empty()) return;
  if (stream_->send_all(encode_pave(pf))) ++st_.frames_sent, ++frame_no_;
  else drop();  // the client went away
}

void VideoChannel::drop() {
  stream_.reset();
  encoder_.reset();
}

}  // namespace colibri::emulator
