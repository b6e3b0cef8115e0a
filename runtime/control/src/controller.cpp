// Inverse-dynamics control, eq. (12) corrected, and its delay-compensating predictor (controller.hpp).
#include "colibri/control/controller.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

#include "colibri/core/angles.hpp"

namespace colibri::control {

ControlOutput inverse_dynamics(const Vec8& x, const Reference& r, const ControllerParams& c, const ModelGains<double>& k,
                               const Vec3& d_w) {
  Vec4 e = r.x - x.head<4>();
  e(3) = wrap_angle(e(3));
  const Vec4 ed = r.xd - x.tail<4>();
  Vec4 nu = r.xdd + c.kp.cwiseProduct(e) + c.kd.cwiseProduct(ed);
  nu.head<3>() -= d_w;  // the thrust asked for less what the air already gives
  const double psi = x(kPsi);
  // Body-frame demand and velocity: R(-psi) applied to world-frame vectors.
  const Vec2 nu_b = rotate_yaw(-psi, Vec2(nu(0), nu(1)));
  const Vec2 v_b = rotate_yaw(-psi, Vec2(x(kXDot), x(kYDot)));
  Vec4 u;
  u(0) = (nu_b(0) + k(1) * v_b(0)) / k(0);
  u(1) = (nu_b(1) + k(3) * v_b(1)) / k(2);
  u(2) = (nu(2) + k(5) * x(kZDot)) / k(4);
  u(3) = (nu(3) + k(7) * x(kPsiDot)) / k(6);
  ControlOutput out;
  for (int i = 0; i < 4; ++i) {
    const double lim = c.u_max(i);
    out.saturated[static_cast<std::size_t>(i)] = !(std::abs(u(i)) <= lim);
    // A non-finite demand (a broken estimate) becomes 0, never a full-scale command.
    out.u(i) = std::isfinite(u(i)) ? std::clamp(u(i), -lim, lim) : 0.0;
  }
  return out;
}

DelayPredictor::DelayPredictor(const ModelParams& m, double step_s)
    : m_(m), step_s_(step_s) {}

Vec8 DelayPredictor::ahead(const Vec8& x, double t, double h, const CommandHistory& sent, bool horizontal,
                           const Vec3& d_w) const {
  Vec8 s = x;
  double tau = 0.0;
  CommandHistory::Reader commands(sent, m_.delay_s, {horizontal, horizontal, true, true});
  const bool disturbed = d_w != Vec3::Zero();
  while (tau < h - 1e-12) {
    const double dt = std::min(step_s_, h - tau);
    Vec4 u = commands.delayed(t + tau);
    Vec2 wind_w = Vec2::Zero();
    if (disturbed) {
      const DisturbanceInput d = disturbance_input(s(kPsi), d_w.head<2>(), d_w(2), m_.K);
      wind_w = d.wind_w;
      u(2) += d.u_z;
    }
    const ModelDiscretization<double>& q = discretizations_.get(m_.K, dt);
    if (horizontal) {
      s = model_step<double>(s, u, q, wind_w);
    } else {
      // z and yaw do not depend on the horizontal states in eq. (3): their rows of model_step.
      const AxisStep<double> z = axis_step<double, double>(s(kZ), s(kZDot), u(2), q.gz, q.z);
      const AxisStep<double> yaw = axis_step<double, double>(s(kPsi), s(kPsiDot), u(3), q.gyaw, q.yaw);
      s(kZ) = z.p;
      s(kZDot) = z.v;
      s(kPsi) = yaw.p;
      s(kPsiDot) = yaw.v;
    }
    tau += dt;
  }
  s(kPsi) = wrap_angle(s(kPsi));
  return s;
}

Vec8 predict_ahead(const Vec8& x, double t, double h, const ModelParams& m, const CommandHistory& sent, double step_s,
                   bool horizontal, const Vec3& d_w) {
  return DelayPredictor(m, step_s).ahead(x, t, h, sent, horizontal, d_w);
}

}  // namespace colibri::control
