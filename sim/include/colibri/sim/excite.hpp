// Identification flights: a stabilizing pilot keeps the drone in a room while rich excitation is
// added to all four commands (docs/simulator.md).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "colibri/core/excitation.hpp"
#include "colibri/core/flight_log.hpp"
#include "colibri/sim/random.hpp"
#include "colibri/sim/simulator.hpp"

namespace colibri::sim {

struct ExciteOptions {
  double duration_s = 180.0;  ///< s
  double amplitude = 0.4;     ///< peak excitation per command channel, fraction of full scale, (0, 1]
  Vec3 room_min_w = Vec3(-1.5, -1.5, 0.0);  ///< m, the room the pilot keeps the drone in
  Vec3 room_max_w = Vec3(1.5, 1.5, 2.0);    ///< m
  double hold_min_s = 0.2;    ///< s, shortest hold of an excitation level
  double hold_max_s = 1.5;    ///< s, longest hold
  void validate() const;      ///< throws InputError naming the bad option
};

/// A pilot that sees the truth (as a person watching the drone would), holds the room's centre
/// with a stiff PD law, and adds random multi-level steps (StepExcitation) to every channel. Commands are in [-1, 1].
class ExcitationPilot {
 public:
  ExcitationPilot(const ExciteOptions& o, const Vec4& authority, std::uint64_t seed);
  /// Command to issue at time t (s) for the true state.
  Vec4 command(double t, const TruthState& truth);
  /// The set-point the pilot holds: room centre, yaw 0.
  Pose4 setpoint() const { return setpoint_; }

 private:
  ExciteOptions o_;
  Vec4 authority_;
  StepExcitation steps_;
  Pose4 setpoint_;
};

struct ExciteSummary {
  std::size_t rows = 0;
  double duration_s = 0.0;
  std::uint64_t packets_sent = 0;
  std::uint64_t packets_lost = 0;
  std::uint64_t fixes = 0;
  Vec3 min_w = Vec3::Constant(1e300);   ///< m, smallest true x, y, z seen
  Vec3 max_w = Vec3::Constant(-1e300);  ///< m, largest
  Vec4 u_rms = Vec4::Zero();            ///< rms of each logged command
  double dead_reckoning_error_m = 0.0;  ///< m, odometry against truth at the end
};

/// Flies an identification flight from hover at the room's centre, writing a row per navdata
/// packet (every group but est_*) to `out`, and returns what happened.
ExciteSummary fly_excitation(Simulator& sim, const ExciteOptions& o, std::uint64_t seed, LogWriter& out);

/// The groups fly_excitation writes.
LogGroups excitation_log_groups();

}  // namespace colibri::sim
