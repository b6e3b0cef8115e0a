// AR.Drone 2.0 navdata (UDP port 5554): packets decoded, checksums verified, sequence numbers
// tracked, and the drone's frame and units converted to colibri's (docs/conventions.md) here and
// nowhere else.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "colibri/core/types.hpp"

namespace colibri::ardrone {

inline constexpr std::uint32_t kNavdataHeader = 0x55667788u;

/// Drone state bits (the packet's second word) colibri acts on.
enum StateBit : std::uint32_t {
  kStateFlying = 1u << 0,
  kStateVideoEnabled = 1u << 1,
  kStateNavdataDemo = 1u << 10,   ///< set: demo mode (15 Hz, demo option only)
  kStateBootstrap = 1u << 11,     ///< set: the drone waits for its navdata configuration
  kStateLowBattery = 1u << 15,
  kStateCommandAck = 1u << 6,     ///< the last AT*CONFIG was received (acknowledge with AT*CTRL=5)
  kStateComWatchdog = 1u << 30,   ///< set: the drone has lost the command link (send AT*COMWDG)
  kStateEmergency = 1u << 31,
};

/// Option tags this decoder reads; others are skipped by their size.
enum OptionTag : std::uint16_t { kTagDemo = 0, kTagTime = 1, kTagRawMeasures = 2, kTagChecksum = 0xFFFF };

/// The demo option as sent (the drone's frame and units).
struct DemoRaw {
  std::uint32_t control_state = 0;  ///< major state in the high 16 bits (2 LANDED, 3 FLYING, 4 HOVERING ...)
  std::uint32_t battery_percent = 0;
  float theta_mdeg = 0, phi_mdeg = 0, psi_mdeg = 0;  ///< pitch (+ nose up), roll (+ right down), yaw (+ clockwise)
  std::int32_t altitude_mm = 0;
  float vx_mm_s = 0, vy_mm_s = 0, vz_mm_s = 0;  ///< x forward, y right, z down
  /// The SDK's "streamed frame index", which its firmware leaves unused; the emulator's lockstep
  /// mode puts there the number of the last video frame sent (0 when absent).
  std::uint32_t num_frames = 0;
};

/// One decoded packet.
struct NavdataPacket {
  std::uint32_t state = 0;
  std::uint32_t sequence = 0;
  std::uint32_t vision_flag = 0;
  std::vector<std::uint16_t> tags;  ///< every option's tag, in order (the checksum's last)
  std::optional<DemoRaw> demo;
  std::optional<double> drone_time_s;   ///< time option: top 11 bits s, low 21 bits us
  std::optional<std::uint32_t> battery_mv;  ///< raw measures option
  std::uint32_t checksum = 0;           ///< as stored
  std::size_t size = 0;                 ///< bytes the packet took, through its checksum option
  bool has(StateBit b) const { return (state & b) != 0; }
};

/// The drone's state as a flight log's `state` column names it (kDroneStates): "emergency" when
/// the state word says so, else the demo option's major control state (2 landed, 3 flying,
/// 4 hovering, 6 taking off, 8 landing, ...).
std::string drone_state_name(std::uint32_t state_word, std::uint32_t control_state);

/// The drone's clock, unwrapped: the time option holds 11 bits of seconds (it wraps every 2048 s);
/// each packet's time becomes the seconds since its clock started, counting the wraps.
class DroneClock {
 public:
  /// s, for the time option's value of a packet that follows the previous one (lost packets
  /// between are fine; a wrap is a step back of more than 1024 s).
  double unwrap(double option_time_s);

 private:
  double last_ = -1.0;
  double wraps_s_ = 0.0;
};

/// The drone's clock onto the ground station's, live: the offset (ground minus drone) of the
/// least-delayed packet, which may rise by kDriftPpm of the time since it was set. A plain
/// running minimum holds on to an early packet, and a drone clock that runs slow against the
/// ground's (crystals differ by tens of ppm) then makes every later packet look older by the drift:
/// 0.2 s an hour at 50 ppm, close to the link's 0.25 s silence bound.
class ClockOffset {
 public:
  static constexpr double kDriftPpm = 200.0;  ///< the most the two clocks are taken to drift apart
  /// The offset after a packet of drone time `drone_s` that arrived at ground time `arrival_s`.
  double update(double arrival_s, double drone_s);
  double offset() const { return offset_; }
  bool known() const { return known_; }

 private:
  double offset_ = 0.0, set_at_s_ = 0.0;
  bool known_ = false;
};

/// Decodes one datagram. Throws InputError naming the byte offset for a short packet, a wrong
/// header, an option running past the end, no checksum option, or a checksum that does not match
/// the byte sum (nothing of a bad packet is handed on).
NavdataPacket decode_navdata(std::span<const std::uint8_t> bytes);

/// Byte sum of the packet up to (not including) its checksum option: what the checksum must hold.
std::uint32_t navdata_byte_sum(std::span<const std::uint8_t> bytes, std::size_t checksum_offset);

/// The demo option in colibri's frame and SI units (docs/conventions.md): vx_b = vx, vy_b = -vy
/// (y right to y left), z = altitude (up), roll = phi, pitch = -theta (colibri's positive pitch is
/// nose down), yaw = -psi (clockwise to counter-clockwise), wrapped; t as given.
NavSample to_nav_sample(const DemoRaw& d, double t);

/// What a drone (the emulator) puts in a packet: the state word, the sequence number, and the
/// demo, time and raw measures (battery) options, then the checksum.
struct NavdataContent {
  std::uint32_t state = 0, sequence = 0, vision_flag = 0;
  DemoRaw demo;
  double drone_time_s = 0.0;
  std::uint32_t battery_mv = 12000;
};
std::vector<std::uint8_t> encode_navdata(const NavdataContent& c);

/// colibri's NavSample back in the drone's frame and units (the inverse of to_nav_sample).
DemoRaw demo_from_nav_sample(const NavSample& n);

/// Rewrites the checksum option of a packet whose options walk cleanly to one, so that it matches
/// the bytes before it. Returns false (and changes nothing) when the walk does not get there.
bool fix_navdata_checksum(std::span<std::uint8_t> bytes);

/// Counts what a stream of sequence numbers did: the drone numbers its packets 1, 2, ...
struct SequenceStats {
  std::uint64_t received = 0, lost = 0, late = 0, duplicates = 0;
  std::uint64_t resyncs = 0;     ///< times a new run of numbers was taken up (a drone rebooted, a stray packet)
  std::uint64_t off_run = 0;     ///< packets dropped as belonging to no run (a stray number, a new run not yet confirmed)
};

/// The sequence numbers of one drone's packets. A number further from the run than loss or
/// reordering explain (kMaxJump either way) is not taken: it starts a candidate run, which replaces
/// the current one after kResyncPackets consecutive numbers (a drone that rebooted and counts from
/// 1 again), while a lone stray number (a forged or corrupted packet) never locks the real run out.
class SequenceTracker {
 public:
  static constexpr std::uint32_t kMaxJump = 1000;     ///< packets: 5 s at 200 Hz
  static constexpr std::uint32_t kResyncPackets = 3;  ///< consecutive: 15 ms at 200 Hz
  /// Returns whether the packet is new and in order (to be used); late, duplicate and off-run
  /// ones are not.
  bool accept(std::uint32_t sequence);
  const SequenceStats& stats() const { return s_; }

 private:
  SequenceStats s_;
  std::optional<std::uint32_t> last_;
  std::optional<std::uint32_t> candidate_;  // the last number of a candidate run
  std::uint32_t candidate_run_ = 0;         // its length
};

/// What a NavdataStream did with the datagrams it was given.
struct NavdataStreamStats {
  std::uint64_t datagrams = 0;
  std::uint64_t rejected = 0;      ///< malformed, or a bad checksum
  std::uint64_t without_demo = 0;  ///< well-formed and new, but no demo option to read
  SequenceStats sequence;          ///< of the well-formed ones
  std::string first_rejection;     ///< the first rejected datagram's message, for the user
};

/// Datagrams from the navdata port as a receiver uses them (the link, capture import): decoded,
/// bad ones counted, late and duplicate ones dropped by their sequence numbers.
class NavdataStream {
 public:
  /// The packet, when it is well-formed, new and carries the demo option.
  std::optional<NavdataPacket> accept(std::span<const std::uint8_t> datagram);
  const NavdataStreamStats& stats() const { return s_; }

 private:
  SequenceTracker seq_;
  NavdataStreamStats s_;
};

/// Decoded packet as one JSON object on one line (`colibri navdata decode`).
std::string navdata_json(const NavdataPacket& p);

}  // namespace colibri::ardrone
