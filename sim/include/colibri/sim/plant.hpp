// The simulator's plants behind one interface: `linear` (eq. (3) exactly) and `ardrone` (what the
// firmware does, so that (2) is only an approximation; docs/simulator.md).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "colibri/core/params.hpp"
#include "colibri/sim/params.hpp"
#include "colibri/core/types.hpp"

namespace colibri::sim {

/// Per-axis input delay with exact timing: a step is cut where a delayed command changes, so a
/// delay need not be a multiple of the step. Commands issued before the first one are zero.
class DelayLine {
 public:
  DelayLine(const Vec4& delay_s, double dt);
  /// Records the command issued at the start of the coming step.
  void push(const Vec4& u);
  /// Pieces of the coming step: fraction of the step each lasts and the command in force.
  /// Returns the number of pieces (1 to 5); fractions add up to 1.
  int pieces(std::array<double, 5>& frac, std::array<Vec4, 5>& u) const;

 private:
  double command_steps_ago(int axis, int n) const;
  std::array<int, 4> whole_{};   // delay in whole steps
  std::array<double, 4> frac_{}; // remaining fraction of a step, in [0, 1)
  std::vector<Vec4> ring_;
  std::size_t head_ = 0;         // index of the newest command
  std::size_t count_ = 0;
};

/// The firmware's hover (PCMD flag 0, the com watchdog, its own landing), for a step: the horizontal
/// axes brake to zero on the drone's own velocity estimate (the truth plus the navdata's bias, so
/// that the hold drifts as a real one does) and the yaw rate goes to zero; u_z still commands the
/// climb rate. The flag travels with the command and takes its transport delay; the bias is now's.
struct Hover {
  bool on = false;
  Vec2 velocity_bias_b = Vec2::Zero();  ///< m/s, body frame: the navdata's velocity error now
};

/// Disturbances of the firmware's loops over a step (LoopDisturbance): added to the vertical-speed
/// (m/s) and yaw-rate (rad/s) set-points. The `ardrone` plant flies them; the `linear` plant, eq. (3)
/// to the letter, has no such loops.
struct LoopRates {
  double vz = 0.0;
  double yaw_rate = 0.0;
};

/// The firmware's own take-off and landing, flown within its hover: the climb and descent it
/// commands (normalized u_z) and the heights (m) where each ends.
inline constexpr double kTakeOffClimb = 0.8, kLandingDescent = -0.6;
inline constexpr double kTakeOffHeight = 1.0, kTouchdownHeight = 0.05;

/// Delays the hover flag by whole steps (the nearest to the transport delay): a flag change is
/// timed to the step, a command change to the exact time (DelayLine).
class FlagDelay {
 public:
  FlagDelay(double delay_s, double dt);
  /// Records the flag issued at the start of the coming step; returns the one in force over it.
  bool push(bool on);

 private:
  std::vector<bool> ring_;  // the last steps' flags, oldest at head_
  std::size_t head_ = 0;
};

/// The firmware's hover as a law (docs/simulator.md), on its own velocity estimate: first it brakes
/// that estimate to under the fix speed (the firmware's "go to fix point" state), then it holds the
/// point where that happened, on the same estimate integrated (its "hovering" state).
class HoverHold {
 public:
  HoverHold(const ArdronePlantParams& a, double delay_s, double dt);
  /// At the start of a step: the flag issued now, the heading (rad) and the truth's velocity (m/s,
  /// world frame). Returns whether the hover is in force over the step.
  bool begin(const Hover& h, double psi, const Vec2& v_w);
  /// m/s^2, world frame: the thrust acceleration the hover asks at heading psi and velocity v_w.
  Vec2 acceleration(double psi, const Vec2& v_w) const;
  /// At the end of a step of dt seconds: the held point's offset integrates the estimate.
  void end(double psi, const Vec2& v_w, double dt);

 private:
  Vec2 estimate_w(double psi, const Vec2& v_w) const;  // m/s, the firmware's velocity, world frame
  double kv_, kp_, fix_speed_;
  FlagDelay flag_;
  bool on_ = false, fixed_ = false;
  Vec2 bias_b_ = Vec2::Zero();
  Vec2 offset_w_ = Vec2::Zero();  // m, the estimate's displacement from the held point
};

enum class PlantKind { kLinear, kArdrone };

/// Parses "linear" or "ardrone"; throws InputError naming the flag otherwise.
PlantKind parse_plant(const std::string& name);
const char* plant_name(PlantKind k);

class Plant {
 public:
  virtual ~Plant() = default;
  /// Sets the truth state (world frame) and forgets the command history.
  virtual void reset(const TruthState& s) = 0;
  /// Advances dt seconds (the step given at construction) with the command issued now, the hover
  /// flag issued with it, a horizontal wind (m/s, world frame) and the loops' disturbances, both
  /// held over the step.
  virtual void step(const Vec4& u, const Hover& hover, const Vec2& wind_w, const LoopRates& loop = {}) = 0;
  /// Adds a velocity impulse (m/s, world frame), as a push on the vehicle.
  virtual void push(const Vec3& dv_w) = 0;
  virtual TruthState truth() const = 0;
  /// Acceleration (or yaw acceleration) per unit of each command near hover: what a pilot would
  /// assume (m/s^2 for vx, vy, z; rad/s^2 for yaw).
  virtual Vec4 authority() const = 0;
};

/// Eq. (3) with the given K and per-axis input delays, integrated by model_step (the same function
/// identification fits). Roll and pitch are reported as zero: eq. (3) has no attitude. Its hover is
/// `hover`'s HoverHold, commanded through K1 and K3 and held over each step.
std::unique_ptr<Plant> make_linear_plant(const ModelParams& m, double dt, const ArdronePlantParams& hover);
/// The AR.Drone with its firmware loops (docs/simulator.md).
std::unique_ptr<Plant> make_ardrone_plant(const ArdronePlantParams& a, double dt);
/// Its vertical-speed and yaw-rate loops are first order behind a transport delay: model (3)'s
/// K5..K8 and those two delays exactly, what identifying it should find. (The horizontal pair,
/// through the attitude loop and the drag, has no exact counterpart.)
struct ExactVerticalYaw {
  double k5 = 0.0, k6 = 0.0, k7 = 0.0, k8 = 0.0;  ///< 1/s^2, 1/s, 1/s^2, 1/s as in eq. (2)
  double delay_z_s = 0.0, delay_yaw_s = 0.0;     ///< s
};
ExactVerticalYaw exact_vertical_yaw(const ArdronePlantParams& a);
/// The plant of `kind`: the linear one needs p's `model`; both take their hover from s.ardrone.
std::unique_ptr<Plant> make_plant(PlantKind kind, const Params& p, const SimParams& s, double dt);

}  // namespace colibri::sim
