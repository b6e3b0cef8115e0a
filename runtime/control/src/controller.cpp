// Inverse-dynamics control, eq. (12) corrected, and its delay-compensating predictor (controller.hpp).
#include "colibri/control/controller.hpp"

#include <algorithm>
#include <cmath>

#include "colibri/core/angles.hpp"

namespace colibri::control {

ControlOutput inverse_dynamics(const Vec8& x, const Reference& r, const ControllerParams& c, const ModelGains<double>& k) {
  Vec4 e = r.x - x.head<4>();
  e(3) = wrap_angle(e(3));
  const Vec4 ed = r.xd - x.tail<4>();
  const Vec4 nu = r.xdd + c.kp.cwiseProduct(e) + c.kd.cwiseProduct(ed);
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

void CommandHistory::push(double t, const Vec4& u) {
  if (!cmds_.empty() && cmds_.back().t == t) cmds_.back().u = u;
  else cmds_.push_back({t, u});
}

Vec4 CommandHistory::at(double t) const {
  // Newest first: the loop asks about recent times.
  for (auto it = cmds_.rbegin(); it != cmds_.rend(); ++it)
    if (it->t <= t) return it->u;
  return Vec4::Zero();
}

Vec4 CommandHistory::delayed(double t, const Vec4& delay_s) const {
  Vec4 u;
  for (int a = 0; a < 4; ++a) u(a) = at(t - delay_s(a))(a);
  return u;
}

void CommandHistory::trim(double t, double keep_s) {
  // Keep the newest command older than t - keep_s: it is still in force there.
  while (cmds_.size() > 1 && cmds_[1].t <= t - keep_s) cmds_.pop_front();
}

Vec8 predict_ahead(const Vec8& x, double t, double h, const ModelParams& m, const CommandHistory& sent, double step_s,
                   bool horizontal) {
  Vec8 s = x;
  double tau = 0.0;
  // Every step but the last has the period step_s: its discretization is computed once.
  const ModelDiscretization<double> full = model_discretization<double>(m.K, step_s);
  while (tau < h - 1e-12) {
    const double dt = std::min(step_s, h - tau);
    const Vec4 u = sent.delayed(t + tau, m.delay_s);
    const ModelDiscretization<double> q = dt == step_s ? full : model_discretization<double>(m.K, dt);
    if (horizontal) {
      s = model_step<double>(s, u, q, Vec2::Zero());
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

}  // namespace colibri::control
