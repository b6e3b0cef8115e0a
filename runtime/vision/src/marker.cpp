// Marker detection, matching and pose (marker.hpp).
#include "colibri/vision/marker.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <optional>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "colibri/core/angles.hpp"
#include "colibri/core/camera_geometry.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"

namespace colibri::vision {

void VisionOptions::validate() const {
  if (morphology_px < 1 || morphology_px % 2 == 0)
    throw InputError("vision: morphology_px must be odd and >= 1, got " + std::to_string(morphology_px));
  if (!(max_reprojection_px > 0)) throw InputError("vision: max_reprojection_px must be > 0");
  if (!(attitude_tolerance_rad > 0)) throw InputError("vision: attitude_tolerance_rad must be > 0");
  if (!(max_heading_error_rad >= 0)) throw InputError("vision: max_heading_error_rad must be >= 0 (0: not checked)");
}

namespace {

// Blobs tried as stickers at most (the largest): C(8, 4) = 70 fours, 8 assignments each.
constexpr int kMaxCandidates = 8;
constexpr double kMaxAreaRatio = 3.0;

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
    const double w = stats.at<int>(i, cv::CC_STAT_WIDTH), h = stats.at<int>(i, cv::CC_STAT_HEIGHT);
    out.push_back({Vec2(centroids.at<double>(i, 0), centroids.at<double>(i, 1)), area, area / (w * h), std::max(w, h) / std::min(w, h)});
  }
  return out;
}

// Whether a blob can be a round sticker: a disc fills pi/4 of its box, and seen at up to 70 degrees
// it is at most 3 times longer than wide. Shadows, edges and table legs are not.
bool round_enough(const Blob& b) { return b.fill >= 0.5 && b.elongation <= 3.0; }

// The order of four 2-D points around their centroid, or nothing when one lies inside the others'
// triangle (not a convex quadrilateral).
std::optional<std::array<int, 4>> convex_order(const std::array<Vec2, 4>& q) {
  const Vec2 c = 0.25 * (q[0] + q[1] + q[2] + q[3]);
  std::array<int, 4> o{0, 1, 2, 3};
  std::sort(o.begin(), o.end(), [&](int a, int b) {
    const Vec2 da = q[static_cast<std::size_t>(a)] - c, db = q[static_cast<std::size_t>(b)] - c;
    return std::atan2(da(1), da(0)) < std::atan2(db(1), db(0));
  });
  const auto corner = [&](int i) { return q[static_cast<std::size_t>(o[static_cast<std::size_t>(i % 4)])]; };  // i-th around
  int sign = 0;
  for (int i = 0; i < 4; ++i) {
    const Vec2 a = corner(i + 1) - corner(i), b = corner(i + 2) - corner(i + 1);
    const int s = a(0) * b(1) - a(1) * b(0) > 0 ? 1 : -1;
    if (sign != 0 && s != sign) return std::nullopt;
    sign = s;
  }
  return o;
}

// The assignments of four image blobs (indices into `blobs`) to the mark's points worth trying: a
// convex mark projects to a convex quadrilateral in the same cyclic order (either way round, the
// pose's checks tell which), so 8 of the 24; all 24 for a mark that is not convex, or blobs that
// are not.
std::vector<std::array<int, 4>> assignments(const std::array<int, 4>& idx, const std::vector<Blob>& blobs,
                                            const std::optional<std::array<int, 4>>& mark_order) {
  std::vector<std::array<int, 4>> out;
  std::array<Vec2, 4> q;
  for (std::size_t i = 0; i < 4; ++i) q[i] = blobs[static_cast<std::size_t>(idx[i])].centre_px;
  const auto img = mark_order ? convex_order(q) : std::nullopt;
  if (!img) {
    std::array<int, 4> perm = idx;
    std::sort(perm.begin(), perm.end());
    do out.push_back(perm);
    while (std::next_permutation(perm.begin(), perm.end()));
    return out;
  }
  for (int dir : {1, -1})
    for (int start = 0; start < 4; ++start) {
      std::array<int, 4> a{};
      for (int k = 0; k < 4; ++k)
        a[static_cast<std::size_t>((*mark_order)[static_cast<std::size_t>(k)])] =
            idx[static_cast<std::size_t>((*img)[static_cast<std::size_t>(((start + dir * k) % 4 + 4) % 4)])];
      out.push_back(a);
    }
  return out;
}

// rad, world: the body's heading the pose alone gives, R_w_b = R_w_m R_m_c R_c_b.
double heading_from_pose(const MarkerParams& mark, const Mat3& r_c_m, const Mat3& r_c_b) {
  const Mat3 r_w_b = rotation_w_m(mark) * r_c_m.transpose() * r_c_b;
  return std::atan2(r_w_b(1, 0), r_w_b(0, 0));
}

// Candidates: with more than four blobs, the round ones, the largest first, at most
// kMaxCandidates; four blobs are all candidates (a sticker cut by the image's edge is not round,
// and is still the mark's). Returned in the blobs' own order, so that four blobs are tried as ever.
std::vector<int> candidates(const std::vector<Blob>& blobs) {
  std::vector<int> cand;
  for (std::size_t i = 0; i < blobs.size(); ++i)
    if (blobs.size() == 4 || round_enough(blobs[i])) cand.push_back(static_cast<int>(i));
  std::stable_sort(cand.begin(), cand.end(), [&](int a, int b) {
    return blobs[static_cast<std::size_t>(a)].area_px > blobs[static_cast<std::size_t>(b)].area_px;
  });
  if (cand.size() > static_cast<std::size_t>(kMaxCandidates)) cand.resize(static_cast<std::size_t>(kMaxCandidates));
  std::sort(cand.begin(), cand.end());
  return cand;
}

// The search for the pose among assignments of blobs to the mark's points, the best one kept.
struct PoseSearch {
  PoseSearch(const CameraParams& cam, const MarkerParams& m, const VisionOptions& opt, double roll, double pitch, double yaw_rad)
      : mark(m), o(opt), yaw(yaw_rad), k(cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1), dist(cam.distortion, true), object(4),
        r_c_b(rotation_b_c(cam).transpose()), r_w_b(rotation_w_b(roll, pitch, yaw_rad)) {
    for (std::size_t i = 0; i < 4; ++i) object[i] = {mark.points_m[i](0), mark.points_m[i](1), mark.points_m[i](2)};
    std::array<Vec2, 4> mark_2d;
    for (std::size_t i = 0; i < 4; ++i) mark_2d[i] = mark.points_m[i].head<2>();
    mark_order = convex_order(mark_2d);
    // "Up" seen from the camera, from the navdata roll and pitch (yaw does not change it).
    up_c = r_c_b * r_w_b.transpose() * Vec3::UnitZ();
  }

  // One assignment of blobs to the mark's points: IPPE's two poses, each kept if in front of the
  // camera, seen from its front, upright and heading the navdata's way.
  void try_assignment(const std::array<int, 4>& perm, const std::vector<Blob>& blobs) {
    std::vector<cv::Point2d> image(4);
    for (std::size_t i = 0; i < 4; ++i) {
      const Vec2& c = blobs[static_cast<std::size_t>(perm[i])].centre_px;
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
      if (o.max_heading_error_rad > 0) {
        const double e = std::abs(wrap_angle(heading_from_pose(mark, r_c_m, r_c_b) - yaw));
        nearest_heading = std::min(nearest_heading, e);
        if (e > o.max_heading_error_rad) continue;
      }
      const double err = errors.at<double>(static_cast<int>(s));
      if (err < best) {
        best = err;
        best_r = r_c_m;
        best_t = t_c_m;
        best_perm = perm;
      }
    }
  }

  // px: the mark's points under the best pose.
  std::array<Vec2, 4> reprojected() const {
    cv::Mat rvec;
    cv::Mat r(3, 3, CV_64F);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r.at<double>(i, j) = best_r(i, j);
    cv::Rodrigues(r, rvec);
    const cv::Mat tvec = (cv::Mat_<double>(3, 1) << best_t(0), best_t(1), best_t(2));
    std::vector<cv::Point2d> proj;
    cv::projectPoints(object, rvec, tvec, k, dist, proj);
    std::array<Vec2, 4> out;
    for (std::size_t i = 0; i < 4; ++i) out[i] = Vec2(proj[i].x, proj[i].y);
    return out;
  }

  const MarkerParams& mark;
  const VisionOptions& o;
  double yaw;  // rad, navdata
  cv::Matx33d k;
  cv::Mat dist;
  std::vector<cv::Point3d> object;
  std::optional<std::array<int, 4>> mark_order;  // the mark's points around their hull
  Mat3 r_c_b, r_w_b;
  Vec3 up_c = Vec3::Zero();
  double best = 1e300;             // px RMS, the best pose's reprojection
  bool upright_seen = false;
  double nearest_heading = 1e300;  // rad, the upright poses' least heading error
  Mat3 best_r = Mat3::Identity();
  Vec3 best_t = Vec3::Zero();
  std::array<int, 4> best_perm{};
};

}  // namespace

MarkObservation locate_mark(const cv::Mat& bgr, double roll, double pitch, double yaw, const CameraParams& cam,
                            const MarkerParams& mark, const VisionOptions& o) {
  MarkObservation obs;
  if (bgr.empty() || bgr.type() != CV_8UC3) {
    obs.reason = "not a BGR image";
    return obs;
  }
  obs.blobs = find_blobs(orange_mask(bgr, mark, o.morphology_px), mark.min_blob_area);
  const std::vector<int> cand = candidates(obs.blobs);
  if (cand.size() < 4) {
    obs.reason = "found " + std::to_string(obs.blobs.size()) + " orange blobs of at least " +
                 std::to_string(static_cast<int>(mark.min_blob_area)) + " px, " + std::to_string(cand.size()) + " of them round (need 4)";
    return obs;
  }
  PoseSearch search(cam, mark, o, roll, pitch, yaw);
  // Every four of the candidates whose areas are alike: four stickers of one size 30 cm apart,
  // seen from 1 m or more, differ by far less than kMaxAreaRatio.
  const std::size_t n = cand.size();
  const auto area = [&](int i) { return obs.blobs[static_cast<std::size_t>(i)].area_px; };
  bool sizes_seen = false;
  for (std::size_t i0 = 0; i0 < n; ++i0)
    for (std::size_t i1 = i0 + 1; i1 < n; ++i1)
      for (std::size_t i2 = i1 + 1; i2 < n; ++i2)
        for (std::size_t i3 = i2 + 1; i3 < n; ++i3) {
          const std::array<int, 4> idx{cand[i0], cand[i1], cand[i2], cand[i3]};
          const auto [lo, hi] = std::minmax({area(idx[0]), area(idx[1]), area(idx[2]), area(idx[3])});
          if (n > 4 && hi > kMaxAreaRatio * lo) continue;  // four blobs: as they are, a cut sticker too
          sizes_seen = true;
          for (const std::array<int, 4>& perm : assignments(idx, obs.blobs, search.mark_order)) search.try_assignment(perm, obs.blobs);
        }
  if (!sizes_seen) {
    obs.reason = "no four of the " + std::to_string(n) + " round orange blobs are alike in size (areas within " +
                 format_fixed(kMaxAreaRatio, 0) + "x)";
    return obs;
  }
  if (!search.upright_seen) {
    obs.reason = "no assignment of " + std::to_string(n) + " round orange blobs to the mark is upright within " +
                 std::to_string(o.attitude_tolerance_rad) + " rad of the navdata attitude";
    return obs;
  }
  if (search.best > 1e299) {
    obs.reason = "no upright assignment of " + std::to_string(n) + " round orange blobs agrees with the navdata yaw within " +
                 format_fixed(o.max_heading_error_rad, 2) + " rad (the nearest is " + format_fixed(search.nearest_heading, 2) + " rad off)";
    return obs;
  }
  obs.reprojection_rms_px = search.best;
  obs.blob_of_point = search.best_perm;
  obs.reprojected_px = search.reprojected();
  if (search.best > o.max_reprojection_px) {
    obs.reason = "best pose reprojects with " + std::to_string(search.best) + " px RMS (limit " +
                 std::to_string(o.max_reprojection_px) + ")";
    return obs;
  }
  // Camera to body (the fixed mount) to world (navdata attitude): the mark at t_c_m in the camera
  // frame puts the body at p_w_m - R_w_b (R_b_c t_c_m + t_b_c).
  const Mat3 r_b_c = rotation_b_c(cam);
  obs.p_w_b = mark.position_w - search.r_w_b * (r_b_c * search.best_t + cam.t_b_c);
  obs.yaw_from_mark = heading_from_pose(mark, search.best_r, search.r_c_b);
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
