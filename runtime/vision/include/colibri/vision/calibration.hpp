// The front camera's intrinsics from images of a printed chessboard (OpenCV's corner finder and
// calibrateCamera), for the parameter file's `camera` section (docs/marker.md, "Calibrating the
// camera").
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "colibri/core/params.hpp"

namespace colibri::vision {

struct ChessboardOptions {
  int corners_x = 9, corners_y = 6;  ///< inner corners along the board's rows and columns (OpenCV's, and ROS's --size)
  double square_m = 0.025;           ///< m, side of one square as printed
  int min_views = 5;                 ///< boards found, at least
  bool fix_k3 = true;                ///< k3 held at 0, as ROS camera_calibration does by default
  void validate() const;             ///< throws InputError naming the bad field
};

struct CameraCalibration {
  CameraParams camera;            ///< `base` with the size, fx, fy, cx, cy and distortion calibrated
  double rms_px = 0.0;            ///< px, RMS reprojection error over every corner
  std::vector<std::string> used;  ///< images whose board was found
  std::vector<std::string> failed;  ///< images whose board was not
  /// Of the image's 4 x 4 cells, the fraction holding at least one corner: where the distortion
  /// was seen. Under about 0.75 the corners' distortion is a guess.
  double coverage = 0.0;
};

/// Finds the board in each (name, image) pair, refines its corners to a tenth of a pixel, and
/// calibrates. Throws InputError when images differ in size, or when the board is found in fewer
/// than min_views images (the message names the images that failed).
CameraCalibration calibrate_chessboard(const std::vector<std::pair<std::string, cv::Mat>>& images, const ChessboardOptions& o,
                                       const CameraParams& base);

}  // namespace colibri::vision
