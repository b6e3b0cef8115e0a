// The emulated firmware (firmware.hpp).
#include "firmware.hpp"

#include <algorithm>

#include "colibri/ardrone/navdata.hpp"
#include "colibri/core/error.hpp"

namespace colibri::emulator {

using namespace colibri::ardrone;
using sim::kLandingDescent;
using sim::kTakeOffClimb;
using sim::kTakeOffHeight;
using sim::kTouchdownHeight;

Firmware::Firmware(const EmulatorOptions& o, sim::Simulator& sim, EmulatorStats& st)
    : o_(o), sim_(sim), st_(st), battery_(o.battery_percent) {
  ground_.s(kX) = o.start_x;
  ground_.s(kY) = o.start_y;
  ground_.s(kPsi) = o.start_yaw;
  truth_ = ground_;
}

std::uint32_t Firmware::apply(const AtCommand& c, double te) {
  last_cmd_t_ = te;
  watchdog_ = false;
  if (c.name == "REF") {
    const auto v = static_cast<std::uint32_t>(c.int_arg(0));
    const bool em = (v & kRefEmergency) != 0;
    if (em && !emergency_bit_) {  // the bit toggles the emergency state on its rising edge
      if (phase_ == Phase::kEmergency) phase_ = Phase::kLanded;
      else cut_motors();
    }
    emergency_bit_ = em;
    const bool up = (v & kRefTakeOff) != 0;
    if (up && phase_ == Phase::kLanded && battery_ > 5.0) {
      TruthState s0 = ground_;
      s0.s(kZ) = 0.05;
      sim_.reset(s0);
      sim_t0_ = te;
      phase_ = Phase::kTakingOff;
      ++st_.take_offs;
    } else if (!up && (phase_ == Phase::kFlying || phase_ == Phase::kTakingOff)) {
      phase_ = Phase::kLanding;
    }
  } else if (c.name == "PCMD" || c.name == "PCMD_MAG") {
    const PcmdCommand pc = read_pcmd(c);
    u_cmd_ = command_from_pcmd(pc.p);
    cmd_hover_ = pc.hover;
    // The mission's clock starts with the first command flown on: it answers the last packet.
    if (!pc.hover && phase_ == Phase::kFlying && mission_t0_ < 0.0) mission_t0_ = last_packet_time_;
  } else if (c.name == "CONFIG") {
    if (c.args.size() >= 2 && c.args[0] == "general:navdata_demo") demo_mode_ = c.args[1] == "TRUE";
    bootstrap_ = false;
    ack_ = true;
  } else if (c.name == "CTRL") {
    if (c.int_arg(0) == 5) ack_ = false;
  } else if (c.name == "COLIBRI_SYNC") {
    return static_cast<std::uint32_t>(c.int_arg(0));
  }
  return 0;
}

void Firmware::cut_motors() {
  if (phase_ == Phase::kLanded || phase_ == Phase::kEmergency) return;
  phase_ = Phase::kEmergency;
  ground_ = truth_;
  ground_.s(kZ) = 0.0;
  truth_ = ground_;
}

void Firmware::check_watchdog(double te) {
  if ((phase_ == Phase::kFlying || phase_ == Phase::kTakingOff) && te - last_cmd_t_ > o_.watchdog_hover_s) {
    if (!watchdog_) ++st_.watchdog_hovers;
    watchdog_ = true;
    if (te - last_cmd_t_ > o_.watchdog_hover_s + o_.watchdog_land_s) {
      phase_ = Phase::kLanding;
      ++st_.watchdog_landings;
    }
  }
}

Vec4 Firmware::command() const {
  Vec4 u = Vec4::Zero();
  if (phase_ == Phase::kTakingOff) u(2) = kTakeOffClimb;
  else if (phase_ == Phase::kLanding) u(2) = kLandingDescent;
  else if (!cmd_hover_ && !watchdog_) u = u_cmd_;
  return u;
}

bool Firmware::hover() const { return phase_ != Phase::kFlying || cmd_hover_ || watchdog_; }

void Firmware::stepped(const TruthState& truth, double dt) {
  truth_ = truth;
  if (phase_ == Phase::kTakingOff && truth_.s(kZ) >= kTakeOffHeight) phase_ = Phase::kFlying;
  if (phase_ == Phase::kLanding && truth_.s(kZ) <= kTouchdownHeight) {
    phase_ = Phase::kLanded;
    ground_ = truth_;
    ground_.s(kZ) = 0.0;
    ++st_.landings;
  }
  battery_ = std::max(0.0, battery_ - o_.battery_drain_per_s * dt);
}

std::uint32_t Firmware::state_word(bool video) const {
  const bool flying = phase_ == Phase::kTakingOff || phase_ == Phase::kFlying || phase_ == Phase::kLanding;
  return (flying ? kStateFlying : 0u) | (demo_mode_ ? kStateNavdataDemo : 0u) | (bootstrap_ ? kStateBootstrap : 0u) |
         (ack_ ? kStateCommandAck : 0u) | (watchdog_ ? kStateComWatchdog : 0u) | (battery_ < 20.0 ? kStateLowBattery : 0u) |
         (phase_ == Phase::kEmergency ? kStateEmergency : 0u) | (video ? kStateVideoEnabled : 0u);
}

std::uint32_t Firmware::control_state() const {
  // The major control state of the demo option (high 16 bits).
  switch (phase_) {
    case Phase::kLanded: return 2u << 16;
    case Phase::kTakingOff: return 6u << 16;
    case Phase::kFlying: return ((cmd_hover_ || watchdog_) ? 4u : 3u) << 16;
    case Phase::kLanding: return 8u << 16;
    default: return 0u;
  }
}

}  // namespace colibri::emulator
