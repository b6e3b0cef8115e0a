// The AR.Drone's linear model: paper eq. (2) with its world-frame form eq. (3).
// The templated step functions serve the simulator's `linear` plant, the runtime filter's
// model-based prediction and Ceres' automatic differentiation in identification (docs/math.md).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>

#include <Eigen/Core>

#include "colibri/core/angles.hpp"

namespace colibri {

/// K1..K8 of eq. (2), normalized commands, SI units: K1, K3 in m/s^2, K5 in m/s^2, K7 in rad/s^2
/// per unit of command; K2, K4, K6, K8 in 1/s. Stored 0-based: K(0) is K1.
template <class T>
using ModelGains = Eigen::Matrix<T, 8, 1>;

template <class T>
using State8 = Eigen::Matrix<T, 8, 1>;

template <class T>
using Input4 = Eigen::Matrix<T, 4, 1>;

/// Time derivative of the 8-state [x, y, z, psi, xdot, ydot, zdot, psidot] (world frame) under
/// eq. (3): body-frame thrust K1 u_vx, K3 u_vy minus body-frame drag K2 vx_b, K4 vy_b, rotated into
/// the world frame by psi. The drag acts on the velocity relative to the air, wind_w (m/s, world
/// frame, horizontal); with zero wind this is eq. (3) exactly. The world-frame velocity persists
/// while the body yaws, which is what makes (3), not plain (2), the physical model (docs/math.md).
template <class T>
State8<T> model_derivative(const State8<T>& s, const Input4<T>& u, const ModelGains<T>& k,
                           const Eigen::Matrix<T, 2, 1>& wind_w) {
  using std::cos;
  using std::sin;
  const T c = cos(s(3));
  const T sn = sin(s(3));
  // Air-relative velocity in the body frame: v_b = R(-psi) (v_w - wind_w).
  const T ax = s(4) - wind_w(0);
  const T ay = s(5) - wind_w(1);
  const T vxb = c * ax + sn * ay;
  const T vyb = -sn * ax + c * ay;
  const T axb = k(0) * u(0) - k(1) * vxb;
  const T ayb = k(2) * u(1) - k(3) * vyb;
  State8<T> d;
  d(0) = s(4);
  d(1) = s(5);
  d(2) = s(6);
  d(3) = s(7);
  d(4) = c * axb - sn * ayb;
  d(5) = sn * axb + c * ayb;
  d(6) = k(4) * u(2) - k(5) * s(6);
  d(7) = k(6) * u(3) - k(7) * s(7);
  return d;
}

template <class T>
State8<T> model_derivative(const State8<T>& s, const Input4<T>& u, const ModelGains<T>& k) {
  return model_derivative<T>(s, u, k, Eigen::Matrix<T, 2, 1>::Zero());
}

/// One classical Runge-Kutta step of ds/dt = f(s) over dt (T is the scalar, S a fixed-size Eigen
/// vector), for plants without a closed-form step (the `ardrone` plant).
template <class T, class S, class F>
S rk4_step(const F& f, const S& s, const T& dt) {
  const T half = T(0.5) * dt;
  const S k1 = f(s);
  const S k2 = f(S(s + half * k1));
  const S k3 = f(S(s + half * k2));
  const S k4 = f(S(s + dt * k3));
  return s + (dt / T(6.0)) * (k1 + T(2.0) * k2 + T(2.0) * k3 + k4);
}

/// Exact step of one axis of eq. (2), p'' = k u - d p', over dt with u held: the position and
/// velocity of a first-order velocity loop (k > 0 the gain, d > 0 the damping). This is the
/// discretization the simulator's `linear` plant and identification share.
template <class T>
struct AxisStep {
  T p;  ///< position (m or rad)
  T v;  ///< velocity (m/s or rad/s)
};

/// The parts of axis_step that depend only on the damping d (1/s) and the step dt (s): computed
/// once and reused while the sample period stays the same (identification steps thousands of
/// samples per window at one period; the exponential dominates a step's cost under autodiff).
template <class T>
struct AxisDiscretization {
  T dt;  ///< s
  T a;   ///< exp(-d dt), the velocity's decay over the step
  T b;   ///< (1 - a) / d, s: how much of the velocity error the position collects
};

template <class T>
AxisDiscretization<T> axis_discretization(const T& d, const T& dt) {
  using std::exp;
  const T a = exp(-d * dt);
  return {dt, a, (T(1.0) - a) / d};
}

/// axis_step with its discretization precomputed; k_over_d (m/s or rad/s per unit command) is the
/// steady velocity per unit of command. U may be a plain double command under autodiff.
template <class T, class U>
AxisStep<T> axis_step(const T& p, const T& v, const U& u, const T& k_over_d, const AxisDiscretization<T>& q) {
  const T v_inf = k_over_d * u;  // steady velocity under u
  return {p + v_inf * q.dt + (v - v_inf) * q.b, v_inf + (v - v_inf) * q.a};
}

template <class T>
AxisStep<T> axis_step(const T& p, const T& v, const T& u, const T& k, const T& d, const T& dt) {
  return axis_step<T, T>(p, v, u, k / d, axis_discretization<T>(d, dt));
}

/// Horizontal part of eq. (3) over one step with the commands held, the heading given by its
/// cosine c and sine s (A may be a plain double under autodiff), the per-axis discretizations
/// qx (K2) and qy (K4) and steady gains K1/K2, K3/K4 precomputed: the world-frame velocity v_w
/// (m/s) is carried into the body frame, each body axis takes its exact axis_step, and the
/// result is turned back to the world. The drag acts on the velocity relative to the air (wind_w,
/// m/s). Returns [dx, dy, vx, vy] in the world frame.
template <class T, class A, class U>
Eigen::Matrix<T, 4, 1> horizontal_step(const Eigen::Matrix<T, 2, 1>& v_w, const A& c, const A& s, const U& u_vx,
                                       const U& u_vy, const T& gx, const T& gy, const AxisDiscretization<T>& qx,
                                       const AxisDiscretization<T>& qy, const Eigen::Matrix<T, 2, 1>& wind_w) {
  const T ax = v_w(0) - wind_w(0), ay = v_w(1) - wind_w(1);
  // Air-relative velocity in the body frame: R(-psi) (v_w - wind_w).
  const AxisStep<T> bx = axis_step<T, U>(T(0.0), c * ax + s * ay, u_vx, gx, qx);
  const AxisStep<T> by = axis_step<T, U>(T(0.0), -s * ax + c * ay, u_vy, gy, qy);
  Eigen::Matrix<T, 4, 1> out;
  out(0) = c * bx.p - s * by.p + wind_w(0) * qx.dt;
  out(1) = s * bx.p + c * by.p + wind_w(1) * qx.dt;
  out(2) = c * bx.v - s * by.v + wind_w(0);
  out(3) = s * bx.v + c * by.v + wind_w(1);
  return out;
}

/// Horizontal part of eq. (3) over dt with the commands held, at heading psi_mid (rad): the
/// step above with everything computed here. Exact while the heading is constant; with a yaw
/// rate, psi_mid is the heading at mid-step and the error per step is of order
/// (yaw rate * dt)^2 (docs/math.md).
template <class T>
Eigen::Matrix<T, 4, 1> horizontal_step(const Eigen::Matrix<T, 2, 1>& v_w, const T& psi_mid, const T& u_vx,
                                       const T& u_vy, const ModelGains<T>& k, const T& dt,
                                       const Eigen::Matrix<T, 2, 1>& wind_w) {
  using std::cos;
  using std::sin;
  return horizontal_step<T, T, T>(v_w, cos(psi_mid), sin(psi_mid), u_vx, u_vy, k(0) / k(1), k(2) / k(3),
                                  axis_discretization<T>(k(1), dt), axis_discretization<T>(k(3), dt), wind_w);
}

/// Everything of one eq. (3) step that depends only on K and dt: the per-axis discretizations
/// (horizontal at K2 and K4, z at K6, yaw at K8 over dt and over dt / 2 for the mid-step heading)
/// and the steady gains K1/K2, K3/K4, K5/K6, K7/K8. Computed once for loops that step many times
/// at one period (the flight loop's delay compensation); model_step below uses the same numbers.
template <class T>
struct ModelDiscretization {
  AxisDiscretization<T> x, y, z, yaw, yaw_half;
  T gx, gy, gz, gyaw;
};

template <class T>
ModelDiscretization<T> model_discretization(const ModelGains<T>& k, const T& dt) {
  return {axis_discretization<T>(k(1), dt), axis_discretization<T>(k(3), dt), axis_discretization<T>(k(5), dt),
          axis_discretization<T>(k(7), dt), axis_discretization<T>(k(7), T(0.5) * dt),
          k(0) / k(1), k(2) / k(3), k(4) / k(5), k(6) / k(7)};
}

/// model_discretization of K over the last few step lengths, kept: a loop that steps at one period
/// (and now and then over a part of one) pays the discretization's exponentials once per length
/// rather than once per step. A few, not one: a period's length as a difference of two time
/// stamps takes several values in its last bits. Keyed by K's values and dt, bit for bit.
class DiscretizationCache {
 public:
  const ModelDiscretization<double>& get(const ModelGains<double>& k, double dt) {
    for (const Slot& s : slots_)
      if (s.dt == dt && s.k == k) return s.q;
    Slot& s = slots_[next_];
    next_ = (next_ + 1) % slots_.size();
    s = {k, dt, model_discretization<double>(k, dt)};
    return s.q;
  }

 private:
  struct Slot {
    ModelGains<double> k = ModelGains<double>::Zero();
    double dt = -1.0;
    ModelDiscretization<double> q{};
  };
  std::array<Slot, 4> slots_{};
  std::size_t next_ = 0;  // the slot a miss replaces (round robin)
};

/// One step of eq. (3) with the command and wind held, its discretization precomputed: z and yaw
/// exactly, the horizontal axes by horizontal_step at the mid-step heading of the exact yaw
/// solution.
template <class T>
State8<T> model_step(const State8<T>& s, const Input4<T>& u, const ModelDiscretization<T>& q,
                     const Eigen::Matrix<T, 2, 1>& wind_w) {
  using std::cos;
  using std::sin;
  const AxisStep<T> z = axis_step<T, T>(s(2), s(6), u(2), q.gz, q.z);
  const AxisStep<T> yaw = axis_step<T, T>(s(3), s(7), u(3), q.gyaw, q.yaw);
  const T psi_mid = axis_step<T, T>(s(3), s(7), u(3), q.gyaw, q.yaw_half).p;
  const Eigen::Matrix<T, 4, 1> h = horizontal_step<T, T, T>(Eigen::Matrix<T, 2, 1>(s(4), s(5)), cos(psi_mid),
                                                            sin(psi_mid), u(0), u(1), q.gx, q.gy, q.x, q.y, wind_w);
  State8<T> out;
  out << s(0) + h(0), s(1) + h(1), z.p, yaw.p, h(2), h(3), z.v, yaw.v;
  return out;
}

/// One step of eq. (3) over dt with the command and wind held (the discretization computed here).
template <class T>
State8<T> model_step(const State8<T>& s, const Input4<T>& u, const ModelGains<T>& k, const T& dt,
                     const Eigen::Matrix<T, 2, 1>& wind_w) {
  return model_step<T>(s, u, model_discretization<T>(k, dt), wind_w);
}

template <class T>
State8<T> model_step(const State8<T>& s, const Input4<T>& u, const ModelGains<T>& k, const T& dt) {
  return model_step<T>(s, u, k, dt, Eigen::Matrix<T, 2, 1>::Zero());
}

/// A disturbance acceleration as eq. (3)'s own inputs: d_w (m/s^2, world frame, horizontal) as the
/// wind whose drag on a drone at rest is d_w, R(psi) diag(1/K2, 1/K4) R(-psi) d_w (m/s, world), and
/// d_z (m/s^2) as the command offset d_z / K5. Drag is linear in the air-relative velocity, so a
/// moving drone feels d_w too. The filter's prediction and the controller's predictor share it.
struct DisturbanceInput {
  Eigen::Vector2d wind_w = Eigen::Vector2d::Zero();
  double u_z = 0.0;
};
inline DisturbanceInput disturbance_input(double psi, const Eigen::Vector2d& d_w, double d_z, const ModelGains<double>& k) {
  const Eigen::Vector2d d_b = rotate_yaw<double>(-psi, d_w);
  return {rotate_yaw<double>(psi, Eigen::Vector2d(d_b(0) / k(1), d_b(1) / k(3))), d_z / k(4)};
}

}  // namespace colibri
