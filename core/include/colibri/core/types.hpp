// Value types shared by every colibri library: commands, navdata, visual fixes, full states.
// Frames and units: docs/conventions.md (world z up, body x forward / y left / z up, SI units).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace colibri {

using Vec2 = Eigen::Matrix<double, 2, 1>;
using Vec3 = Eigen::Matrix<double, 3, 1>;
using Vec4 = Eigen::Matrix<double, 4, 1>;
using Vec8 = Eigen::Matrix<double, 8, 1>;
using Mat3 = Eigen::Matrix<double, 3, 3>;

/// Index of each channel in a command vector u = [u_vx, u_vy, u_z, u_yaw] (paper eq. (11)).
enum Axis : int { kAxisVx = 0, kAxisVy = 1, kAxisZ = 2, kAxisYaw = 3 };
inline constexpr int kAxes = 4;
inline constexpr const char* kAxisNames[kAxes] = {"vx", "vy", "z", "yaw"};

/// Index of each component of the 8-state vector of paper eq. (5), world frame:
/// [x, y, z, psi, xdot, ydot, zdot, psidot] in m, rad, m/s, rad/s.
enum StateIndex : int { kX = 0, kY = 1, kZ = 2, kPsi = 3, kXDot = 4, kYDot = 5, kZDot = 6, kPsiDot = 7 };

/// A normalized command, in force from time t.
struct Command {
  double t = 0.0;          ///< s, time from which the command is in force
  Vec4 u = Vec4::Zero();   ///< [u_vx, u_vy, u_z, u_yaw], each in [-1, 1]
};

/// One navdata sample as colibri sees it (already in colibri's frame and SI units).
struct NavSample {
  double t = 0.0;      ///< s, time of the sample
  double vx_b = 0.0;   ///< m/s, velocity along x_b (forward), as reported
  double vy_b = 0.0;   ///< m/s, velocity along y_b (left), as reported
  double z = 0.0;      ///< m, altitude above the ground, as reported
  double roll = 0.0;   ///< rad, rotation about x_b (positive: right side down)
  double pitch = 0.0;  ///< rad, rotation about y_b (positive: nose down)
  double yaw = 0.0;    ///< rad, counter-clockwise from x_w, wrapped to (-pi, pi]
};

/// A visual position fix of the drone, world frame.
struct VisualFix {
  double t_capture = 0.0;  ///< s, capture time of the image the fix comes from
  double x_w = 0.0;        ///< m
  double y_w = 0.0;        ///< m
};

/// Full kinematic truth of the vehicle: the 8-state of eq. (5) plus the tilt angles.
struct TruthState {
  Vec8 s = Vec8::Zero();  ///< [x, y, z, psi, xdot, ydot, zdot, psidot], world frame
  double roll = 0.0;      ///< rad
  double pitch = 0.0;     ///< rad
};

/// A desired pose X_d = [x_d, y_d, z_d, psi_d] (paper section IV), world frame, m and rad.
using Pose4 = Vec4;

}  // namespace colibri
