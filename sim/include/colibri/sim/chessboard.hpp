// Images of a printed chessboard seen by a known camera, to test a camera calibration against.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "colibri/core/params.hpp"
#include "colibri/core/types.hpp"

namespace colibri::sim {

/// Each pixel's ray, through the camera's distortion, cast onto the board; 4 x 4 samples a pixel
/// (with 2 x 2 the corners' own error, 0.15 px, is what a calibration then measures).
class ChessboardRenderer {
 public:
  explicit ChessboardRenderer(const CameraParams& cam);
  /// A grey image of a board of corners_x x corners_y inner corners of square_m squares, in a white
  /// margin of one square, on a mid-grey wall. Pose: r_c_board turns the board's frame (x along a
  /// row of corners, y down a column, z into the board) into the camera's; t_c_board (m, camera
  /// frame) is the board's first inner corner.
  cv::Mat render(int corners_x, int corners_y, double square_m, const Mat3& r_c_board, const Vec3& t_c_board) const;

 private:
  int width_, height_;
  std::vector<Vec3> rays_;  // camera frame, z = 1: 16 a pixel, row by row
};

}  // namespace colibri::sim
