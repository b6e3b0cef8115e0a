// The runtime's identification flight (`fly excite`): the controller holds a point on the filter's
// estimate while multi-level random steps are added to all four commands (docs/ident.md).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "colibri/core/excitation.hpp"
#include "colibri/core/params.hpp"
#include "colibri/core/types.hpp"

namespace colibri::flight {

struct ExcitationOptions {
  double amplitude = 0.4;  ///< peak excitation per channel, fraction of full scale, (0, 1]
  /// The hold's stiffness against the controller's: kp x g^2, kd x g (natural frequency x g, the
  /// same damping). A stiff hold follows the air's wander, and its commands then carry what the
  /// model does not (docs/ident.md); a soft one leaves the staying near to the guards.
  double hold_gain = 0.6;
  /// s, shortest and longest hold of a level: the simulator's pilot holds up to 1.5 s in a 3 m
  /// room; a level held that long moves the drone a metre.
  double hold_min_s = 0.2, hold_max_s = 1.0;
  double settle_s = 5.0;      ///< s of mission time held before the excitation begins
  double tail_s = 3.0;        ///< s held at the end, after it
  double pause_after_s = 1.0;  ///< s without an accepted visual fix: the excitation pauses
  /// The guards: the estimate projected lookahead_s ahead at its rates, per channel, against a
  /// limit. Past 70 % of the limit a channel's next level pushes back; past the limit a level
  /// that pushes further is dropped for one that pushes back.
  double lookahead_s = 0.3;   ///< s
  double wander_m = 0.8;      ///< m, along each body axis, from the hold point
  double wander_z_m = 0.4;    ///< m, in height
  /// rad, |yaw - reference| the mark stays in the camera's field within. None: mark_yaw_field at
  /// the hold point.
  std::optional<double> yaw_field_rad;
  std::uint64_t seed = 1;
  void validate() const;  ///< throws InputError naming the bad option
};

/// rad: how far a level drone at p_w may turn from yaw psi_w before a blob's rim leaves the middle
/// 80 % of the image's width (pinhole: the barrel distortion only widens the field); 0 when the
/// mark is not in that part of the image at psi_w.
double mark_yaw_field(const CameraParams& cam, const MarkerParams& mark, const Vec3& p_w, double psi_w);

/// mark_yaw_field at x_w (x, y, z, yaw) for p's camera and marker; InputError when p has neither,
/// or the mark is not well inside the image from there.
double mark_yaw_field(const Params& p, const Vec4& x_w);

/// The hold's gains: ExcitationOptions::hold_gain applied to the controller's.
ControllerParams hold_gains(const ControllerParams& c, double hold_gain);

/// The excitation over a flight of `duration_s` of mission time: on from settle_s to duration_s -
/// tail_s, paused while the safety hovers or no fix came for pause_after_s, guarded so that the
/// drone stays near the hold point and the mark in view.
class Excitation {
 public:
  Excitation(const ExcitationOptions& o, double duration_s);
  struct Step {
    Vec4 u = Vec4::Zero();  ///< the excitation to add to the command
    std::string event;      ///< on, paused, resumed, off: for the log
  };
  /// At mission time tm (s), with the estimate x (eq. (5) state, world frame) and the reference
  /// pose (world frame), the safety's hover and the time since the last accepted fix (s).
  Step at(double tm, const Vec8& x, const Vec4& ref, bool hover, double since_fix);
  double amplitude() const { return o_.amplitude; }  ///< every channel's, as flown
  double excited_s() const { return excited_s_; }                ///< s of mission time excited
  /// Per channel, the levels the guards turned back (steered or dropped).
  const std::array<std::uint64_t, 4>& guarded() const { return guarded_; }
  /// The opening event: the seed, the amplitude, the hold and the limits, so the log says what
  /// was flown.
  std::string describe() const;

 private:
  void guard(std::size_t i, double e, double limit);
  ExcitationOptions o_;
  double end_s_;
  StepExcitation steps_;
  enum class State { kSettling, kOn, kPaused, kOff } state_ = State::kSettling;
  bool started_ = false;
  std::optional<double> last_tm_;
  double excited_s_ = 0.0;
  std::array<std::uint64_t, 4> guarded_{};
};

}  // namespace colibri::flight
