// The front camera calibrated from chessboard images (calibration.hpp).
#include "colibri/vision/calibration.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "colibri/core/error.hpp"

namespace colibri::vision {

void ChessboardOptions::validate() const {
  if (corners_x < 3 || corners_y < 3) throw InputError("--board: at least 3x3 inner corners");
  if (!(square_m > 0) || !std::isfinite(square_m)) throw InputError("--square: must be > 0 m");
  if (min_views < 3) throw InputError("chessboard: min_views must be >= 3");
}

CameraCalibration calibrate_chessboard(const std::vector<std::pair<std::string, cv::Mat>>& images, const ChessboardOptions& o,
                                       const CameraParams& base) {
  o.validate();
  if (images.empty()) throw InputError("calibrate-camera: no images");
  const cv::Size size = images.front().second.size(), pattern(o.corners_x, o.corners_y);
  std::vector<cv::Point3f> board;
  for (int r = 0; r < o.corners_y; ++r)
    for (int c = 0; c < o.corners_x; ++c) board.emplace_back(static_cast<float>(c * o.square_m), static_cast<float>(r * o.square_m), 0.0f);
  CameraCalibration out;
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> corners;
  std::array<bool, 16> cells{};
  for (const auto& [name, img] : images) {
    if (img.size() != size)
      throw InputError(name + ": " + std::to_string(img.cols) + "x" + std::to_string(img.rows) + " px, the first image is " +
                       std::to_string(size.width) + "x" + std::to_string(size.height) + ": one camera, one size");
    cv::Mat grey;
    if (img.channels() == 1) grey = img;
    else cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
    std::vector<cv::Point2f> found;
    if (!cv::findChessboardCorners(grey, pattern, found, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
      out.failed.push_back(name);
      continue;
    }
    cv::cornerSubPix(grey, found, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 0.001));
    for (const cv::Point2f& p : found) {
      const int cx = std::clamp(static_cast<int>(4.0f * p.x / static_cast<float>(size.width)), 0, 3);
      const int cy = std::clamp(static_cast<int>(4.0f * p.y / static_cast<float>(size.height)), 0, 3);
      cells[static_cast<std::size_t>(4 * cy + cx)] = true;
    }
    corners.push_back(std::move(found));
    object.push_back(board);
    out.used.push_back(name);
  }
  if (static_cast<int>(corners.size()) < o.min_views) {
    std::string which;
    for (const std::string& f : out.failed) which += (which.empty() ? "" : ", ") + f;
    throw InputError("calibrate-camera: a " + std::to_string(o.corners_x) + "x" + std::to_string(o.corners_y) + " board found in " +
                     std::to_string(corners.size()) + " of " + std::to_string(images.size()) + " images, need " +
                     std::to_string(o.min_views) + (which.empty() ? "" : "; not found in: " + which));
  }
  cv::Mat k = cv::Mat::eye(3, 3, CV_64F), dist = cv::Mat::zeros(5, 1, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  out.rms_px = cv::calibrateCamera(object, corners, size, k, dist, rvecs, tvecs, o.fix_k3 ? cv::CALIB_FIX_K3 : 0,
                                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  out.camera = base;
  out.camera.width = size.width;
  out.camera.height = size.height;
  out.camera.fx = k.at<double>(0, 0);
  out.camera.fy = k.at<double>(1, 1);
  out.camera.cx = k.at<double>(0, 2);
  out.camera.cy = k.at<double>(1, 2);
  for (int i = 0; i < 5; ++i) out.camera.distortion[static_cast<std::size_t>(i)] = dist.at<double>(i);
  out.coverage = static_cast<double>(std::count(cells.begin(), cells.end(), true)) / 16.0;
  return out;
}

}  // namespace colibri::vision
