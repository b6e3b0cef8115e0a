// The runtime's identification flight (excitation.hpp).
#include "colibri/flight/excitation.hpp"

#include <algorithm>
#include <cmath>

#include "colibri/core/angles.hpp"
#include "colibri/core/camera_geometry.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"

namespace colibri::flight {

void ExcitationOptions::validate() const {
  check_step_design(amplitude, hold_min_s, hold_max_s);
  if (!(hold_gain > 0.0) || hold_gain > 2.0)
    throw InputError("--hold-gain: must be in (0, 2], got " + format_fixed(hold_gain, 3));
  if (!(settle_s >= 0.0) || !(tail_s >= 0.0)) throw InputError("excitation: settle_s and tail_s must be >= 0 s");
  if (!(pause_after_s > 0.0)) throw InputError("excitation: pause_after_s must be > 0 s");
  if (!(lookahead_s >= 0.0) || !(wander_m > 0.0) || !(wander_z_m > 0.0))
    throw InputError("excitation: the guards need lookahead_s >= 0 and wander limits > 0 m");
  if (yaw_field_rad && (!(*yaw_field_rad > 0.0) || *yaw_field_rad > 1.5))
    throw InputError("excitation: the mark's yaw field must be in (0, 1.5] rad, got " + format_fixed(*yaw_field_rad, 3));
}

namespace {

// Whether every blob's rim, seen from a level drone at p_w with yaw psi, lies in front of the camera
// and inside the middle 80 % of the image's width (pinhole).
bool mark_in_field(const CameraParams& cam, const MarkerParams& mark, const Vec3& p_w, double psi) {
  const CameraPose pose = camera_pose(cam, p_w, 0.0, 0.0, psi);
  const double lo = 0.1 * cam.width, hi = 0.9 * cam.width;
  for (const Vec3& c_w : marker_points_w(mark)) {
    const Vec3 c = pose.R_c_w * c_w + pose.t_c_w;  // m, camera frame
    if (!(c(2) > mark.blob_radius)) return false;
    const double u_px = cam.cx + cam.fx * c(0) / c(2), r_px = cam.fx * mark.blob_radius / c(2);
    if (u_px - r_px < lo || u_px + r_px > hi) return false;
  }
  return true;
}

}  // namespace

double mark_yaw_field(const CameraParams& cam, const MarkerParams& mark, const Vec3& p_w, double psi_w) {
  if (!mark_in_field(cam, mark, p_w, psi_w)) return 0.0;
  // Outward in 5 mrad steps, each way; the field is the nearer side's.
  constexpr double kStep = 0.005;
  double field = 1.5;
  for (const double dir : {-1.0, 1.0}) {
    int k = 0;  // steps counted, not summed: the field returned is a turn that was tested
    while ((k + 1) * kStep <= field && mark_in_field(cam, mark, p_w, psi_w + dir * ((k + 1) * kStep))) ++k;
    field = std::min(field, k * kStep);
  }
  return field;
}

double mark_yaw_field(const Params& p, const Vec4& x_w) {
  const CameraParams& cam = require_section(p.camera, p, "camera", "an identification flight (the mark kept in view)");
  const MarkerParams& mark = require_section(p.marker, p, "marker", "an identification flight (the mark kept in view)");
  const double f = mark_yaw_field(cam, mark, x_w.head<3>(), x_w(3));
  if (!(f >= 0.05))
    throw InputError(p.source + ": from the hold point (" + format_fixed(x_w(0), 2) + ", " + format_fixed(x_w(1), 2) + ", " +
                     format_fixed(x_w(2), 2) + ") m, yaw " + format_fixed(x_w(3), 2) +
                     " rad, the mark is not well inside the camera's image: an identification flight could not keep it in view");
  return f;
}

ControllerParams hold_gains(const ControllerParams& c, double hold_gain) {
  ControllerParams h = c;
  h.kp = c.kp * (hold_gain * hold_gain);
  h.kd = c.kd * hold_gain;
  return h;
}

Excitation::Excitation(const ExcitationOptions& o, double duration_s)
    : o_((o.validate(), o)), end_s_(duration_s - o.tail_s),
      steps_(Vec4::Constant(o.amplitude), o.hold_min_s, o.hold_max_s, o.seed) {}

std::string Excitation::describe() const {
  return "excite: on, seed " + std::to_string(o_.seed) + ", amplitude " + format_fixed(o_.amplitude, 3) + ", hold gain " +
         format_fixed(o_.hold_gain, 2) + ", within " + format_fixed(o_.wander_m, 2) + " m, " + format_fixed(o_.wander_z_m, 2) +
         " m in z and " + format_fixed(o_.yaw_field_rad.value(), 3) + " rad in yaw";
}

void Excitation::guard(std::size_t i, double e, double limit) {
  // A positive level drives e up on every channel (u_vx along x_b, u_z up, u_yaw to the left).
  const bool out = std::abs(e) > 0.7 * limit;
  steps_.steer(i, out ? (e > 0.0 ? -1 : 1) : 0);
  if (std::abs(e) > limit && steps_.level(i) * e > 0.0) {
    steps_.drop(i);
    ++guarded_[i];
  }
}

Excitation::Step Excitation::at(double tm, const Vec8& x, const Vec4& ref, bool hover, double since_fix) {
  Step s;
  const double dt = last_tm_ ? tm - *last_tm_ : 0.0;
  last_tm_ = tm;
  if (state_ == State::kOff) return s;
  if (tm >= end_s_) {
    if (started_) s.event = "excite: off, holding before landing";
    state_ = State::kOff;
    return s;
  }
  if (tm < o_.settle_s) return s;
  const std::string why = hover ? "the safety hovers" : since_fix >= o_.pause_after_s ? "no visual fix for " + format_fixed(o_.pause_after_s, 1) + " s" : "";
  if (!why.empty()) {
    if (state_ != State::kPaused) s.event = std::string(started_ ? "excite: paused, " : "excite: waiting, ") + why;
    state_ = State::kPaused;
    return s;
  }
  if (state_ != State::kOn) s.event = started_ ? "excite: resumed" : describe();
  if (state_ == State::kOn) excited_s_ += dt;
  state_ = State::kOn;
  started_ = true;
  // The estimate projected ahead at its rates, as the offset from the hold point: horizontally in
  // the body frame, where u_vx and u_vy act.
  const double h = o_.lookahead_s;
  const Vec2 e_w = x.head<2>() - ref.head<2>() + h * x.segment<2>(kXDot);
  const Vec2 e_b = rotate_yaw<double>(-x(kPsi), e_w);
  guard(0, e_b(0), o_.wander_m);
  guard(1, e_b(1), o_.wander_m);
  guard(2, x(kZ) - ref(2) + h * x(kZDot), o_.wander_z_m);
  guard(3, wrap_angle(x(kPsi) - ref(3)) + h * x(kPsiDot), o_.yaw_field_rad.value());
  s.u = steps_.at(tm);
  return s;
}

}  // namespace colibri::flight
