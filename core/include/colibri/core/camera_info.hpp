// A ROS camera_info YAML (what the ROS camera_calibration tool and ardrone_autonomy write) as the
// intrinsics of the parameter file's `camera` section (docs/formats.md).
#pragma once

#include <filesystem>

#include "colibri/core/params.hpp"

namespace colibri {

/// `base` with the image size, fx, fy, cx, cy and the plumb_bob distortion of the camera_info file;
/// the camera's place on the body (t_b_c, mount_rpy) stays base's. Throws InputError naming
/// "file:line: key: what": another distortion model, a skewed or non-pinhole camera matrix, a list
/// of the wrong size, a missing or unknown key.
CameraParams read_camera_info(const std::filesystem::path& path, const CameraParams& base);

}  // namespace colibri
