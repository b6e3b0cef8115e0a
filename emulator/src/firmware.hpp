// The drone's firmware as the emulator plays it: the flight phases, the AT commands' effect on
// them, the com watchdog, the battery, and the state word and control state its navdata report.
#pragma once

#include <cstdint>

#include "colibri/ardrone/at_commands.hpp"
#include "colibri/core/types.hpp"
#include "colibri/emulator/emulator.hpp"
#include "colibri/sim/simulator.hpp"

namespace colibri::emulator {

enum class Phase { kLanded, kTakingOff, kFlying, kLanding, kEmergency };

class Firmware {
 public:
  /// The drone landed at the options' start pose; `sim` is reset at each take-off.
  Firmware(const EmulatorOptions& o, sim::Simulator& sim, EmulatorStats& st);

  /// One AT command (in sequence) received at drone time te (s). Returns the navdata sequence a
  /// COLIBRI_SYNC names (0: none). Throws InputError on a malformed argument.
  std::uint32_t apply(const ardrone::AtCommand& c, double te);
  /// The com watchdog at the start of the step at te: no command for a while, hover; for longer, land.
  void check_watchdog(double te);
  /// The motors cut where the drone is: the emergency state (an AT*REF emergency bit does the same).
  void cut_motors();

  /// Whether the vehicle is off the ground (physics runs).
  bool airborne() const { return phase_ != Phase::kLanded && phase_ != Phase::kEmergency; }
  /// What the firmware commands the plant this step: its own climb and descent, or the client's.
  Vec4 command() const;
  /// Whether the firmware holds the drone this step (its hover: PCMD flag 0, the com watchdog,
  /// its own take-off and landing) rather than fly the client's tilt and yaw rate.
  bool hover() const;
  /// After a physics step: the truth it reached; ends the take-off or the landing.
  void stepped(const TruthState& truth, double dt);
  /// A step on the ground: the truth is where the drone stands.
  const TruthState& grounded() {
    truth_ = ground_;
    return ground_;
  }

  /// The navdata state word and the demo option's control state and battery.
  std::uint32_t state_word(bool video) const;
  std::uint32_t control_state() const;
  double battery() const { return battery_; }
  bool demo_mode() const { return demo_mode_; }
  double sim_t0() const { return sim_t0_; }  ///< s, drone time of the last take-off
  /// s, drone time the mission began (its first command that is not a hover); < 0 before.
  double mission_t0() const { return mission_t0_; }
  /// The drone time of the navdata packet last made: a mission's clock starts at the packet the
  /// first flown command answers.
  void packet_made(double drone_time_s) { last_packet_time_ = drone_time_s; }

 private:
  const EmulatorOptions& o_;
  sim::Simulator& sim_;
  EmulatorStats& st_;
  Phase phase_ = Phase::kLanded;
  Vec4 u_cmd_ = Vec4::Zero();
  bool cmd_hover_ = true, watchdog_ = false, demo_mode_ = true, bootstrap_ = true, ack_ = false, emergency_bit_ = false;
  double last_cmd_t_ = 0.0, sim_t0_ = 0.0, battery_;
  double last_packet_time_ = 0.0;
  double mission_t0_ = -1.0;
  TruthState ground_, truth_;
};

}  // namespace colibri::emulator
