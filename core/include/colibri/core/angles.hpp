// Angle wrapping and the planar and 3D rotations used across colibri (docs/conventions.md).
#pragma once

#include <cmath>
#include <numbers>
#include <vector>

#include <Eigen/Core>

namespace colibri {

/// Wraps an angle to (-pi, pi]. Works for any finite input.
template <class T>
T wrap_angle(const T& a) {
  using std::ceil;
  const double two_pi = 2.0 * std::numbers::pi;
  // a - 2 pi * ceil((a - pi) / (2 pi)) lies in (-pi, pi].
  return a - two_pi * ceil((a - std::numbers::pi) / two_pi);
}

/// A sequence of angles (rad) made continuous: each step taken as its wrapped difference, so a yaw
/// crossing +-pi does not jump (for derivatives and interpolation of headings).
inline std::vector<double> unwrap_angles(std::vector<double> a) {
  for (std::size_t i = 1; i < a.size(); ++i) a[i] = a[i - 1] + wrap_angle(a[i] - a[i - 1]);
  return a;
}

/// Rotates a body-frame horizontal vector into the world frame by yaw psi (paper eq. (7)).
template <class T>
Eigen::Matrix<T, 2, 1> rotate_yaw(const T& psi, const Eigen::Matrix<T, 2, 1>& v) {
  using std::cos;
  using std::sin;
  const T c = cos(psi);
  const T s = sin(psi);
  return {c * v(0) - s * v(1), s * v(0) + c * v(1)};
}

/// R_w_b for z-up frames: yaw psi about z, then pitch theta about y, then roll phi about x
/// (R = Rz(psi) Ry(theta) Rx(phi)). Positive pitch tilts the nose down, positive roll the right
/// side down (docs/conventions.md).
inline Eigen::Matrix3d rotation_w_b(double roll, double pitch, double yaw) {
  const double cr = std::cos(roll), sr = std::sin(roll);
  const double cp = std::cos(pitch), sp = std::sin(pitch);
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  Eigen::Matrix3d r;
  r << cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,  //
      sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,   //
      -sp, cp * sr, cp * cr;
  return r;
}

}  // namespace colibri
