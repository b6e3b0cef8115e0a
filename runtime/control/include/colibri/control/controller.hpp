// The inverse-dynamics controller of paper eq. (12), with the corrections of docs/math.md: the drag
// is cancelled with the measured (estimated) velocities, and the closed loop is
// e'' + kd e' + kp e = 0 per axis. Beyond the paper, a delay-compensating predictor.
#pragma once

#include <array>
#include <vector>

#include "colibri/core/command_history.hpp"
#include "colibri/core/model.hpp"
#include "colibri/core/params.hpp"
#include "colibri/core/types.hpp"
#include "colibri/missions/reference.hpp"

namespace colibri::control {

using missions::Reference;

struct ControlOutput {
  Vec4 u = Vec4::Zero();                  ///< [u_vx, u_vy, u_z, u_yaw], each in [-u_max, u_max]
  std::array<bool, 4> saturated{};        ///< the unsaturated law asked for more than u_max
};

/// Eq. (12): U = f1^-1 (nu + f2 Xdot), nu = Xdd_d + kp (X_d - X) + kd (Xd_d - Xdot), the yaw error
/// wrapped to (-pi, pi]. x: the eq. (5) state the law acts on (world frame). f1^-1 is closed-form:
/// rotate the horizontal demand into the body frame by -psi and divide by K1, K3 (K5, K7 for z and
/// yaw); f2 Xdot adds back the drag K2 vx_b, K4 vy_b, K6 zdot, K8 psidot. Each output saturated.
/// d_w (m/s^2; x, y world, z): a disturbance acceleration the filter estimates, cancelled by asking
/// nu - d_w of the thrust. It is an observer's estimate from the commands sent (saturated as
/// they are), not an integral of the error, so saturation does not wind it up (docs/runtime.md).
ControlOutput inverse_dynamics(const Vec8& x, const Reference& r, const ControllerParams& c, const ModelGains<double>& k,
                               const Vec3& d_w = Vec3::Zero());

/// Delay compensation (a Smith predictor over model (3)): the state at time t + h, from the
/// estimate x at t, with each axis driven by the commands it will still feel (those sent at
/// t + s - delay). The controller acts on this and on the reference at t + h, so that its command,
/// which the vehicle feels after the delay, is the right one when it takes effect. Steps of at most
/// `step_s`. With `horizontal` false only z, yaw and their rates are predicted (the horizontal
/// entries are x's), which is all the z and yaw groups need. d_w (m/s^2; x, y world, z): a
/// disturbance acceleration held over the horizon (disturbance_input).
class DelayPredictor {
 public:
  DelayPredictor(const ModelParams& m, double step_s = 0.01);
  Vec8 ahead(const Vec8& x, double t, double h, const CommandHistory& sent, bool horizontal = true,
             const Vec3& d_w = Vec3::Zero()) const;

 private:
  const ModelParams& m_;
  double step_s_;
  // The step's discretization and the horizon's remainder's: every cycle has the same ones.
  mutable DiscretizationCache discretizations_;
};

/// DelayPredictor(m, step_s).ahead(x, t, h, sent, horizontal, d_w), for a single prediction.
Vec8 predict_ahead(const Vec8& x, double t, double h, const ModelParams& m, const CommandHistory& sent,
                   double step_s = 0.01, bool horizontal = true, const Vec3& d_w = Vec3::Zero());

}  // namespace colibri::control
