// Where the camera and the mark are: the fixed camera-to-body transform, the mark's frame in the
// world, and the camera's pose for a given vehicle pose (docs/conventions.md, paper Fig. 6).
#pragma once

#include <array>

#include "colibri/core/angles.hpp"
#include "colibri/core/params.hpp"
#include "colibri/core/types.hpp"

namespace colibri {

/// R_b_c: rotates camera-frame vectors (OpenCV: x right, y down, z along the optical axis) into the
/// body frame. With mount_rpy zero the camera looks along x_b.
inline Mat3 rotation_b_c(const CameraParams& c) {
  Mat3 r0;
  r0 << 0, 0, 1,  //
      -1, 0, 0,   //
      0, -1, 0;
  return rotation_w_b(c.mount_rpy(0), c.mount_rpy(1), c.mount_rpy(2)) * r0;
}

/// R_w_m: the mark is vertical; z_m points where it faces (heading yaw_w), y_m up, x_m to the right
/// of a viewer facing the mark.
inline Mat3 rotation_w_m(const MarkerParams& m) {
  const double c = std::cos(m.yaw_w), s = std::sin(m.yaw_w);
  Mat3 r;
  r.col(0) = Vec3(-s, c, 0.0);
  r.col(1) = Vec3(0.0, 0.0, 1.0);
  r.col(2) = Vec3(c, s, 0.0);
  return r;
}

/// Blob centres of the mark in the world frame, m.
inline std::array<Vec3, 4> marker_points_w(const MarkerParams& m) {
  const Mat3 r = rotation_w_m(m);
  std::array<Vec3, 4> out;
  for (std::size_t i = 0; i < 4; ++i) out[i] = m.position_w + r * m.points_m[i];
  return out;
}

/// Pose of the camera: x_c = R_c_w x_w + t_c_w.
struct CameraPose {
  Mat3 R_c_w = Mat3::Identity();
  Vec3 t_c_w = Vec3::Zero();
  Vec3 p_w_c = Vec3::Zero();  ///< m, camera centre in the world
};

/// Camera pose for a vehicle at p_w_b (m) with attitude roll, pitch, yaw (rad).
inline CameraPose camera_pose(const CameraParams& c, const Vec3& p_w_b, double roll, double pitch, double yaw) {
  const Mat3 r_w_b = rotation_w_b(roll, pitch, yaw);
  const Mat3 r_w_c = r_w_b * rotation_b_c(c);
  CameraPose pose;
  pose.p_w_c = p_w_b + r_w_b * c.t_b_c;
  pose.R_c_w = r_w_c.transpose();
  pose.t_c_w = -pose.R_c_w * pose.p_w_c;
  return pose;
}

}  // namespace colibri
