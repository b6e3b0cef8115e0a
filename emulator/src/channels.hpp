// What the emulated drone sends: navdata through the injected faults (loss, latency, jitter,
// reordering, corruption, bursts and silence), and the camera as H.264 in PaVE frames.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <vector>

#include "colibri/ardrone/socket.hpp"
#include "colibri/ardrone/video_decoder.hpp"
#include "colibri/core/params.hpp"
#include "colibri/emulator/emulator.hpp"
#include "colibri/sim/simulator.hpp"

namespace colibri::emulator {

/// Navdata packets on their way to the client, through Faults.
class NavdataChannel {
 public:
  NavdataChannel(const Faults& f, std::uint64_t seed, EmulatorStats& st);
  /// Whether a packet is due at drone time te (s): not silent, and past the rate's period
  /// (15 Hz in demo mode, the burst rate in a burst, every step otherwise). Starts the next period.
  bool due(double te, bool demo_mode);
  std::uint32_t next_sequence() { return ++sequence_; }
  void restart_sequence() { sequence_ = 0; }
  /// A packet made at te: corrupted, lost, delayed or held back to swap with the next.
  void post(double te, std::vector<std::uint8_t> bytes, std::uint32_t sequence);
  /// Sends every packet due at te to `client`; returns the largest sequence sent (0: none): the
  /// one a lockstep client answers last, a packet swapped behind it being late.
  std::uint32_t deliver(double te, ardrone::UdpSocket& sock, const ardrone::Endpoint& client);

 private:
  struct Pending {
    double due;
    std::vector<std::uint8_t> bytes;
    std::uint32_t sequence;
  };
  const Faults& f_;
  EmulatorStats& st_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> unit_{0.0, 1.0};
  std::deque<Pending> out_;
  std::optional<Pending> held_;  // a packet held back to arrive after the next one
  double next_packet_t_ = 0.0;
  std::uint32_t sequence_ = 0;
};

/// The front camera over TCP: one H.264 frame per camera image, in a PaVE frame.
class VideoChannel {
 public:
  VideoChannel(const EmulatorOptions& o, const CameraParams& cam, EmulatorStats& st);
  /// Takes a client waiting on the video port.
  void accept();
  /// Sends the image taken at drone time t_drone_s (s), unless the video is frozen at te.
  void send(const sim::CameraFrame& frame, double t_drone_s, double te);
  /// The client has gone: the next one starts at an IDR frame.
  void drop();
  std::uint32_t frames() const { return frame_no_; }

 private:
  const EmulatorOptions& o_;
  const CameraParams& cam_;
  EmulatorStats& st_;
  std::optional<ardrone::TcpListener> listen_;
  std::optional<ardrone::TcpStream> stream_;
  std::optional<ardrone::H264Encoder> encoder_;
  std::uint32_t frame_no_ = 0;
};

}  // namespace colibri::emulator
