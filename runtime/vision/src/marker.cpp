// Marker detection, matching and pose (marker.hpp).
#include "colibri/vision/marker.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "colibri/core/angles.hpp"
#include "colibri/core/camera_geometry.hpp"
#include "colibri/core/error.hpp"

namespace colibri::vision {

void VisionOptions::validate() const {
  if (morphology_px < 1 || morphology_px % 2 == 0)
    throw InputError("vision: morphology_px must be odd and >= 1, got " + std::to_string(morphology_px));
  if (!(max_reprojection_px > 0)) throw InputError("vision: max_reprojection_px must be > 0");
  if (!(attitude_tolerance_rad > 0)) throw InputError("vision: attitude_tolerance_rad must be > 0");
}

namespace {

Mat3 to_eigen(const cv::Mat& r) {
  Mat3 m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = r.at<double>(i, j);
  return m;
}

cv::Mat orange_mask(const cv::Mat& bgr, const MarkerParams& mark, int morph) {
  cv::Mat hsv, mask;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  const Vec3& lo = mark.hsv_low;
  const Vec3& hi = mark.hsv_high;
  if (lo(0) <= hi(0)) {
    cv::inRange(hsv, cv::Scalar(lo(0), lo(1), lo(2)), cv::Scalar(hi(0), hi(1), hi(2)), mask);
  } else {
    // Hue wraps (red-orange straddles H = 0): [lo, 180) or [0, hi].
    cv::Mat a, b;
    cv::inRange(hsv, cv::Scalar(lo(0), lo(1), lo(2)), cv::Scalar(180, hi(1), hi(2)), a);
    cv::inRange(hsv, cv::Scalar(0, lo(1), lo(2)), cv::Scalar(hi(0), hi(1), hi(2)), b);
    cv::bitwise_or(a, b, mask);
  }
  if (morph > 1) cv::morphologyEx(mask, mask, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_RECT, {morph, morph}));
  return mask;
}

std::vector<Blob> find_blobs(const cv::Mat& mask, double min_area) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S, cv::CCL_BBDT);
  std::vector<Blob> out;
  for (int i = 1; i < n; ++i) {
    const double area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area < min_area) continue;
    out.push_back({Vec2(centroids.at<double>(i, 0), centroids.at<double>(i, 1)), area});
  }
  return out;
}

}  // namespace

MarkObservation locate_mark(const cv::Mat& bgr, double roll, double pitch, double yaw, const CameraParams& cam,
                            const MarkerParams& mark, const VisionOptions& o) {
  MarkObservation obs;
  if (bgr.empty() || bgr.type() != CV_8UC3) {
    obs.reason = "not a BGR image";
    return obs;
  }
  obs.blobs = find_blobs(orange_mask(bgr, mark, o.morphology_px), mark.min_blob_area);
  if (obs.blobs.size() != 4) {
    obs.reason = "found " + std::to_string(obs.blobs.size()) + " orange blobs of at least " +
                 std::to_string(static_cast<int>(mark.min_blob_area)) + " px (need exactly 4)";
    return obs;
  }
  const cv::Matx33d k(cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  const cv::Mat dist(cam.distortion, true);
  std::vector<cv::Point3d> object(4);
  for (std::size_t i = 0; i < 4; ++i) object[i] = {mark.points_m[i](0), mark.points_m[i](1), mark.points_m[i](2)};
  // "Up" seen from the camera, from the navdata roll and pitch (yaw does not change it).
  const Mat3 r_c_b = rotation_b_c(cam).transpose();
  const Mat3 r_w_b = rotation_w_b(roll, pitch, yaw);
  const Vec3 up_c = r_c_b * r_w_b.transpose() * Vec3::UnitZ();
  std::array<int, 4> perm{0, 1, 2, 3};
  double best = 1e300;
  bool upright_seen = false;
  Mat3 best_r = Mat3::Identity();
  Vec3 best_t = Vec3::Zero();
  std::array<int, 4> best_perm{};
  do {
    std::vector<cv::Point2d> image(4);
    for (std::size_t i = 0; i < 4; ++i) {
      const Vec2& c = obs.blobs[static_cast<std::size_t>(perm[i])].centre_px;
      image[i] = {c(0), c(1)};
    }
    std::vector<cv::Mat> rvecs, tvecs;
    cv::Mat errors;
    cv::solvePnPGeneric(object, image, k, dist, rvecs, tvecs, false, cv::SOLVEPNP_IPPE, cv::noArray(), cv::noArray(), errors);
    for (std::size_t s = 0; s < rvecs.size(); ++s) {
      cv::Mat r;
      cv::Rodrigues(rvecs[s], r);
      const Mat3 r_c_m = to_eigen(r);
      const Vec3 t_c_m(tvecs[s].at<double>(0), tvecs[s].at<double>(1), tvecs[s].at<double>(2));
      if (t_c_m(2) <= 0) continue;                                 // behind the camera
      if ((r_c_m * Vec3::UnitZ()).dot(t_c_m) >= 0) continue;       // seen from behind
      const double tilt = std::acos(std::clamp((r_c_m * Vec3::UnitY()).dot(up_c), -1.0, 1.0));  // y_m is up
      if (tilt > o.attitude_tolerance_rad) continue;
      upright_seen = true;
      const double err = errors.at<double>(static_cast<int>(s));
      if (err < best) {
        best = err;
        best_r = r_c_m;
        best_t = t_c_m;
        best_perm = perm;
      }
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  if (!upright_seen) {
    obs.reason = "no assignment of the 4 blobs to the mark is upright within " +
                 std::to_string(o.attitude_tolerance_rad) + " rad of the navdata attitude";
    return obs;
  }
  obs.reprojection_rms_px = best;
  obs.blob_of_point = best_perm;
  {
    cv::Mat rvec;
    cv::Mat r(3, 3, CV_64F);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r.at<double>(i, j) = best_r(i, j);
    cv::Rodrigues(r, rvec);
    const cv::Mat tvec = (cv::Mat_<double>(3, 1) << best_t(0), best_t(1), best_t(2));
    std::vector<cv::Point2d> proj;
    cv::projectPoints(object, rvec, tvec, k, dist, proj);
    for (std::size_t i = 0; i < 4; ++i) obs.reprojected_px[i] = Vec2(proj[i].x, proj[i].y);
  }
  if (best > o.max_reprojection_px) {
    obs.reason = "best pose reprojects with " + std::to_string(best) + " px RMS (limit " +
                 std::to_string(o.max_reprojection_px) + ")";
    return obs;
  }
  // Camera to body (the fixed mount) to world (navdata attitude): the mark at t_c_m in the camera
  // frame puts the body at p_w_m - R_w_b (R_b_c t_c_m + t_b_c).
  const Mat3 r_b_c = rotation_b_c(cam);
  obs.p_w_b = mark.position_w - r_w_b * (r_b_c * best_t + cam.t_b_c);
  // The heading the pose alone gives: R_w_b = R_w_m R_m_c R_c_b.
  const Mat3 r_w_b_mark = rotation_w_m(mark) * best_r.transpose() * r_c_b;
  obs.yaw_from_mark = std::atan2(r_w_b_mark(1, 0), r_w_b_mark(0, 0));
  obs.ok = true;
  return obs;
}

void annotate(cv::Mat& bgr, const MarkObservation& obs) {
  const cv::Scalar green(0, 200, 0), red(0, 0, 255), white(255, 255, 255);
  for (const Blob& b : obs.blobs) {
    const double r = std::sqrt(b.area_px / 3.14159265358979);
    cv::circle(bgr, {static_cast<int>(std::lround(b.centre_px(0))), static_cast<int>(std::lround(b.centre_px(1)))},
               static_cast<int>(std::lround(r + 3)), green, 1, cv::LINE_AA);
  }
  for (std::size_t i = 0; i < 4; ++i) {
    if (obs.blob_of_point[i] < 0) continue;
    const Vec2& c = obs.blobs[static_cast<std::size_t>(obs.blob_of_point[i])].centre_px;
    cv::putText(bgr, std::to_string(i), {static_cast<int>(c(0)) + 8, static_cast<int>(c(1)) - 8}, cv::FONT_HERSHEY_SIMPLEX,
                0.5, white, 1, cv::LINE_AA);
    const cv::Point p(static_cast<int>(std::lround(obs.reprojected_px[i](0))), static_cast<int>(std::lround(obs.reprojected_px[i](1))));
    cv::drawMarker(bgr, p, red, cv::MARKER_CROSS, 10, 1, cv::LINE_AA);
  }
  const std::string text = obs.ok ? "fix: x " + std::to_string(obs.p_w_b(0)).substr(0, 6) + " y " +
                                        std::to_string(obs.p_w_b(1)).substr(0, 6) + " m"
                                  : "no fix: " + obs.reason;
  cv::putText(bgr, text, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, obs.ok ? green : red, 1, cv::LINE_AA);
}

}  // namespace colibri::vision
