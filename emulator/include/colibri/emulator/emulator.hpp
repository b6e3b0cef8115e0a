// The drone emulator: the bundled simulator behind the AR.Drone 2.0's real protocol on 127.0.0.1,
// AT commands and navdata over UDP, video as H.264 in PaVE frames over TCP, with the drone's own
// state machine (landed, taking off, flying, landing, emergency), its command watchdog, and
// injected faults (docs/real-drone.md).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "colibri/core/params.hpp"
#include "colibri/core/types.hpp"
#include "colibri/core/watch.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/vision/watch.hpp"

namespace colibri::emulator {

/// Link faults to inject, on top of the simulator's own navdata loss and bursts (`sim.navdata`).
struct Faults {
  double navdata_loss = 0.0;      ///< probability a navdata packet is dropped
  double navdata_latency_s = 0.0, navdata_jitter_s = 0.0;  ///< s, added delay and its spread (uniform)
  double navdata_reorder = 0.0;   ///< probability a packet is held back behind the next one
  double navdata_corrupt = 0.0;   ///< probability a byte of a packet is flipped (its checksum then fails)
  /// Navdata from this rate down to `burst_rate_hz` for `burst_s` seconds every `burst_every_s`
  /// (the Wi-Fi scans of real drones: 200 Hz falling to 5 Hz for 5 s). 0: none.
  double burst_every_s = 0.0, burst_s = 5.0, burst_rate_hz = 5.0;
  double navdata_silent_from_s = -1.0, navdata_silent_to_s = -1.0;  ///< s of emulator time, no navdata at all
  double video_freeze_from_s = -1.0, video_freeze_to_s = -1.0;      ///< s, no video frame sent
  /// And no frame for `video_freeze_s` seconds at the end of every `video_freeze_every_s` (a
  /// long flight's freezes). 0: none.
  double video_freeze_every_s = 0.0, video_freeze_s = 2.0;
  /// s of emulator time: the one packet then numbered kSequenceJump ahead of the run (a stray or
  /// corrupted number); and the numbering starting again from 1 (a drone that rebooted). <0: never.
  double sequence_jump_at_s = -1.0, sequence_restart_at_s = -1.0;
  /// s of emulator time: the motors cut (a crash, the emergency button of the vendor's app on a
  /// phone the drone still listens to); <0: never.
  double emergency_at_s = -1.0;
  static constexpr std::uint32_t kSequenceJump = 295700;
  void validate() const;
};

struct EmulatorOptions {
  std::string host = "127.0.0.1";
  int port_base = 5554;  ///< navdata on it, video on +1, AT commands on +2 (the drone's 5554, 5555, 5556)
  std::string plant = "ardrone";
  std::uint64_t seed = 1;
  bool wind = true;
  bool video = true;             ///< render, encode and send the front camera
  double start_x = 0.0, start_y = 0.0, start_yaw = 0.0;  ///< m, m, rad: where the drone sits, landed
  double battery_percent = 80.0;        ///< at start
  double battery_drain_per_s = 0.05;    ///< % per s while flying
  double watchdog_hover_s = 2.0;        ///< no AT command for this long: hover
  double watchdog_land_s = 5.0;         ///< and for this long after that: land
  double duration_s = 0.0;              ///< s of emulator time, then stop; 0: until stopped
  /// Lockstep: no wall clock. The emulator steps only while a client is connected, and after each
  /// navdata packet waits for the client's AT*COLIBRI_SYNC naming it (the link's lockstep mode), so
  /// a flight is the same on every run and goes as fast as both sides compute. Of the link's
  /// faults it takes loss, reordering, bursts, silence and freezes (in emulator time).
  bool lockstep = false;
  double lockstep_timeout_s = 10.0;  ///< s of wall time without the client's sync: it has gone
  /// The emulator's own flight log (empty: none): per navdata sample the drone makes (sent, or not:
  /// demo mode, a silent link), at its drone time, the sample as measured (before the wire's
  /// rounding), the command applied and the ground truth; for a sample sent, the link group: its
  /// packet's sequence number (what a client's log has too), the emulator's time and the state.
  std::string truth_log;
  /// The live view (docs/view.md): the same rows as the truth log, every one made, and every
  /// image sent; none when null.
  FlightWatcher* watch = nullptr;
  vision::ImageWatcher* image_watch = nullptr;
  Faults faults;
  /// Pushes (the mission's, docs/missions.md), t in s from the start of the mission: the first
  /// command that is not a hover after take-off.
  std::vector<Push> pushes;
  /// Sets the landed drone where a mission's reference starts (x, y and yaw of X_d(0)) and takes
  /// its pushes.
  void set_mission(const missions::Mission& m) {
    const Pose4 x_d0 = m.at(0.0).x;
    start_x = x_d0(0), start_y = x_d0(1), start_yaw = x_d0(3);
    pushes = m.pushes();
  }
  void validate() const;  ///< throws InputError naming the bad field
};

struct EmulatorStats {
  std::uint64_t at_commands = 0, at_errors = 0, at_out_of_sequence = 0, navdata_sent = 0, navdata_dropped = 0, frames_sent = 0;
  std::uint64_t pcmd = 0;  ///< of the AT commands, AT*PCMD and AT*PCMD_MAG (motion)
  std::uint64_t take_offs = 0, landings = 0, watchdog_hovers = 0, watchdog_landings = 0;
  /// Datagrams from another source than the client's, ignored: AT commands, and navdata wake-ups
  /// (which would turn the navdata stream to their sender).
  std::uint64_t at_foreign = 0, wakeups_foreign = 0;
};

/// Runs until `stop` is set or duration_s has passed, in real time (200 Hz physics) or lockstep. Throws
/// std::runtime_error when a port cannot be bound; `listening`, when given, is called once every
/// port is bound. Needs the sim, camera and marker sections.
/// `say`, when given, hears what a person running the emulator should know as it happens (another
/// source speaking), one line each, at most one a second.
EmulatorStats run_emulator(const Params& p, const EmulatorOptions& o, const std::atomic<bool>& stop,
                           const std::function<void()>& listening = {}, const std::function<void(const std::string&)>& say = {});

}  // namespace colibri::emulator
