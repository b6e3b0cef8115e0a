// A chessboard seen by a known camera (chessboard.hpp).
#include "colibri/sim/chessboard.hpp"

#include <cmath>

#include <opencv2/calib3d.hpp>

#include "colibri/sim/camera.hpp"

namespace colibri::sim {

namespace {
constexpr int kSide = 4;  // samples a pixel, along each side
}  // namespace

ChessboardRenderer::ChessboardRenderer(const CameraParams& cam) : width_(cam.width), height_(cam.height) {
  std::vector<cv::Point2d> px;
  px.reserve(static_cast<std::size_t>(kSide * kSide * width_ * height_));
  for (int v = 0; v < height_; ++v)
    for (int u = 0; u < width_; ++u)
      for (int j = 0; j < kSide; ++j)
        for (int i = 0; i < kSide; ++i) px.emplace_back(u + (i + 0.5) / kSide - 0.5, v + (j + 0.5) / kSide - 0.5);
  std::vector<cv::Point2d> n;
  // Iterated to 1e-12: the test is of the calibration, not of this inversion.
  cv::undistortPoints(px, n, camera_matrix(cam), dist_coeffs(cam), cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  rays_.reserve(n.size());
  for (const cv::Point2d& p : n) rays_.emplace_back(p.x, p.y, 1.0);
}

cv::Mat ChessboardRenderer::render(int corners_x, int corners_y, double square_m, const Mat3& r_c_board, const Vec3& t_c_board) const {
  cv::Mat img(height_, width_, CV_8UC1);
  const Vec3 normal = r_c_board.col(2);
  const double nt = normal.dot(t_c_board);
  const Mat3 r_board_c = r_c_board.transpose();
  auto shade = [&](const Vec3& ray) {
    const double nd = normal.dot(ray);
    if (std::abs(nd) < 1e-12) return 128.0;
    const double s = nt / nd;
    if (s <= 0) return 128.0;
    const Vec3 q = r_board_c * (s * ray - t_c_board);  // board frame, z = 0
    const double i = std::floor(q(0) / square_m), j = std::floor(q(1) / square_m);
    if (i < -2 || i > corners_x || j < -2 || j > corners_y) return 128.0;            // the wall
    if (i < -1 || i > corners_x - 1 || j < -1 || j > corners_y - 1) return 235.0;    // the margin
    return std::fmod(i + j + 4.0, 2.0) == 0.0 ? 25.0 : 235.0;
  };
  std::size_t r = 0;
  for (int v = 0; v < height_; ++v)
    for (int u = 0; u < width_; ++u) {
      double sum = 0.0;
      for (int k = 0; k < kSide * kSide; ++k) sum += shade(rays_[r++]);
      img.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(std::lround(sum / (kSide * kSide)));
    }
  return img;
}

}  // namespace colibri::sim
