// The AR.Drone's linear model: paper eq. (2) with its world-frame form eq. (3).
// One templated function serves the simulator's `linear` plant, the runtime filter's model-based
// prediction and Ceres' automatic differentiation in identification (docs/math.md).
#pragma once

#include <cmath>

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
/// vector). Shared by every plant so that each integrates the same way.
template <class T, class S, class F>
S rk4_step(const F& f, const S& s, const T& dt) {
  const T half = T(0.5) * dt;
  const S k1 = f(s);
  const S k2 = f(S(s + half * k1));
  const S k3 = f(S(s + half * k2));
  const S k4 = f(S(s + dt * k3));
  return s + (dt / T(6.0)) * (k1 + T(2.0) * k2 + T(2.0) * k3 + k4);
}

/// One Runge-Kutta step of eq. (3) over dt seconds with the command and wind held constant.
/// Local error O((K dt)^5); at dt = 5 ms and the paper's constants it is below 1e-12.
template <class T>
State8<T> model_step(const State8<T>& s, const Input4<T>& u, const ModelGains<T>& k, const T& dt,
                     const Eigen::Matrix<T, 2, 1>& wind_w) {
  return rk4_step<T>([&](const State8<T>& x) { return model_derivative<T>(x, u, k, wind_w); }, s, dt);
}

template <class T>
State8<T> model_step(const State8<T>& s, const Input4<T>& u, const ModelGains<T>& k, const T& dt) {
  return model_step<T>(s, u, k, dt, Eigen::Matrix<T, 2, 1>::Zero());
}

}  // namespace colibri
