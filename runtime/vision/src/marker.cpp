// Marker detection, matching and pose (marker.hpp).
#include "colibri/vision/marker.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <numeric>
#include <optional>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "colibri/core/angles.hpp"
#include "colibri/core/camera_geometry.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/vision/colour_table.hpp"

namespace colibri::vision {

void VisionOptions::validate() const {
  if (morphology_px < 1 || morphology_px % 2 == 0)
    throw InputError("vision: morphology_px must be odd and >= 1, got " + std::to_string(morphology_px));
  if (!(max_reprojection_px > 0)) throw InputError("vision: max_reprojection_px must be > 0");
  if (!(attitude_tolerance_rad > 0)) throw InputError("vision: attitude_tolerance_rad must be > 0");
  if (!(max_heading_error_rad >= 0)) throw InputError("vision: max_heading_error_rad must be >= 0 (0: not checked)");
  if (!(max_size_ratio == 0 || max_size_ratio > 1)) throw InputError("vision: max_size_ratio must be > 1 (0: not checked)");
  if (!(max_range_m >= 0)) throw InputError("vision: max_range_m must be >= 0 (0: not checked)");
}

void remove_speckle(cv::Mat& mask, int morph_px) {
  if (morph_px > 1) cv::morphologyEx(mask, mask, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_RECT, {morph_px, morph_px}));
}

namespace {

// Blobs tried as stickers at most (the largest): C(8, 4) = 70 fours, 4 assignments each.
constexpr int kMaxCandidates = 8;
constexpr double kMaxAreaRatio = 3.0;
constexpr double kNearest_m = 0.4;  // m: no sticker is seen from closer (the paper flies 0.5-3.5 m)

Mat3 to_eigen(const cv::Mat& r) {
  Mat3 m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = r.at<double>(i, j);
  return m;
}

// The mark's colour in `roi` of the image (the colour table: OpenCV's HSV range, exactly), less
// the speckle an opening of morph x morph px removes.
cv::Mat orange_mask(const cv::Mat& bgr, const cv::Rect& roi, const MarkerParams& mark, int morph) {
  cv::Mat mask;
  colour_table(mark)->mask(bgr, roi, mask);
  remove_speckle(mask, morph);
  return mask;
}

// The blobs of a mask of `roi`, in image coordinates. In a window (roi smaller than the image),
// a blob within 2 px of a side that is not the image's is dropped: it may go on outside, and the
// opening there saw a border, not the image.
std::vector<Blob> find_blobs(const cv::Mat& mask, const cv::Rect& roi, const cv::Size& image, double min_area) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S, cv::CCL_BBDT);
  constexpr int kEdge = 2;  // px
  const bool cut_left = roi.x > 0, cut_top = roi.y > 0, cut_right = roi.x + roi.width < image.width,
             cut_bottom = roi.y + roi.height < image.height;
  std::vector<Blob> out;
  for (int i = 1; i < n; ++i) {
    const double area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area < min_area) continue;
    const int x0 = stats.at<int>(i, cv::CC_STAT_LEFT), y0 = stats.at<int>(i, cv::CC_STAT_TOP);
    const int wi = stats.at<int>(i, cv::CC_STAT_WIDTH), hi = stats.at<int>(i, cv::CC_STAT_HEIGHT);
    if ((cut_left && x0 < kEdge) || (cut_top && y0 < kEdge) || (cut_right && x0 + wi > roi.width - kEdge) ||
        (cut_bottom && y0 + hi > roi.height - kEdge))
      continue;
    const double w = wi, h = hi;
    const bool at_edge = roi.x + x0 == 0 || roi.y + y0 == 0 || roi.x + x0 + wi == image.width || roi.y + y0 + hi == image.height;
    // The centroid the whole image gives, to the last bit: OpenCV divides whole sums of the
    // pixels' coordinates by the area, and area x centroid rounds back to the window's sum.
    const auto centre = [&](int axis, int offset) {
      return (std::round(centroids.at<double>(i, axis) * area) + area * offset) / area;
    };
    out.push_back({Vec2(centre(0, roi.x), centre(1, roi.y)), area, area / (w * h), std::max(w, h) / std::min(w, h), at_edge});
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
// convex mark seen from its front projects to a convex quadrilateral in the reverse cyclic order
// (the mark's y is up, the image's down, and no pose seen from the front mirrors the plane; roll
// only turns it), so 4 of the 24, one per starting point; all 24 for a mark that is not convex,
// or blobs that are not.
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
  for (int start = 0; start < 4; ++start) {
    std::array<int, 4> a{};
    for (int k = 0; k < 4; ++k)
      a[static_cast<std::size_t>((*mark_order)[static_cast<std::size_t>(k)])] =
          idx[static_cast<std::size_t>((*img)[static_cast<std::size_t>(((start - k) % 4 + 4) % 4)])];
    out.push_back(a);
  }
  return out;
}

// rad, world: the body's heading the pose alone gives, R_w_b = R_w_m R_m_c R_c_b.
double heading_from_pose(const MarkerParams& mark, const Mat3& r_c_m, const Mat3& r_c_b) {
  const Mat3 r_w_b = rotation_w_m(mark) * r_c_m.transpose() * r_c_b;
  return std::atan2(r_w_b(1, 0), r_w_b(0, 0));
}

// Candidates: with more than four blobs, the round ones no larger than a sticker can be (max_area,
// px), the largest first, at most kMaxCandidates; four blobs are all candidates (a sticker cut by
// the image's edge is not round, and is still the mark's). Returned in the blobs' own order, so
// that four blobs are tried as ever.
std::vector<int> candidates(const std::vector<Blob>& blobs, double max_area) {
  std::vector<int> cand;
  for (std::size_t i = 0; i < blobs.size(); ++i)
    if (blobs.size() == 4 || (round_enough(blobs[i]) && blobs[i].area_px <= max_area)) cand.push_back(static_cast<int>(i));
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
      heading_seen = true;
      const double f = size_mismatch(r_c_m, t_c_m, perm, blobs);
      nearest_size = std::min(nearest_size, f);
      if (o.max_size_ratio > 0 && f > o.max_size_ratio) continue;
      const double err = errors.at<double>(static_cast<int>(s));
      if (err < best) {
        best = err;
        best_size = f;
        best_r = r_c_m;
        best_t = t_c_m;
        best_perm = perm;
      }
    }
  }

  // The largest factor between a blob's area and the area its sticker (a disc of blob_radius)
  // projects to under the pose r_c_m, t_c_m; a blob at the image's edge may be cut, so only its
  // being too large counts.
  double size_mismatch(const Mat3& r_c_m, const Vec3& t_c_m, const std::array<int, 4>& perm, const std::vector<Blob>& blobs) const {
    const Vec3 n_c = r_c_m * Vec3::UnitZ();
    double worst = 1.0;
    for (std::size_t i = 0; i < 4; ++i) {
      const Vec3 p_c = r_c_m * mark.points_m[i] + t_c_m;
      const double cos_view = std::abs(n_c.dot(p_c)) / p_c.norm();
      const double r = mark.blob_radius / p_c(2);
      const double predicted = std::numbers::pi * (k(0, 0) * r) * (k(1, 1) * r) * cos_view;  // px
      const Blob& b = blobs[static_cast<std::size_t>(perm[i])];
      const double f = b.at_edge ? b.area_px / predicted : std::max(b.area_px / predicted, predicted / b.area_px);
      worst = std::max(worst, f);
    }
    return worst;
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
  bool heading_seen = false;       // an upright pose heading the navdata's way
  double nearest_heading = 1e300;  // rad, the upright poses' least heading error
  double nearest_size = 1e300;     // the heading poses' least size mismatch
  double best_size = 0.0;          // the best pose's
  Mat3 best_r = Mat3::Identity();
  Vec3 best_t = Vec3::Zero();
  std::array<int, 4> best_perm{};
};

// The search in the mask of `roi` of an image of size `image` (the whole of it, or a window), the
// opening done.
MarkObservation locate_in(const cv::Mat& mask, const cv::Rect& roi, const cv::Size& image, double roll, double pitch, double yaw,
                          const CameraParams& cam, const MarkerParams& mark, const VisionOptions& o) {
  MarkObservation obs;
  obs.blobs = find_blobs(mask, roi, image, mark.min_blob_area);
  // px: a sticker seen from kNearest_m, twice over (the size check's bound); anything larger is not one.
  const double r_px = cam.fx * mark.blob_radius / kNearest_m;
  const double max_area = 2.0 * std::numbers::pi * r_px * r_px;
  const std::vector<int> cand = candidates(obs.blobs, max_area);
  if (cand.size() < 4) {
    obs.reason = "found " + std::to_string(obs.blobs.size()) + " orange blobs of at least " +
                 std::to_string(static_cast<int>(mark.min_blob_area)) + " px, " + std::to_string(cand.size()) +
                 " of them round and no larger than a sticker at " + format_fixed(kNearest_m, 1) + " m (need 4)";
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
  if (!search.heading_seen) {
    obs.reason = "no upright assignment of " + std::to_string(n) + " round orange blobs agrees with the navdata yaw within " +
                 format_fixed(o.max_heading_error_rad, 2) + " rad (the nearest is " + format_fixed(search.nearest_heading, 2) + " rad off)";
    return obs;
  }
  if (search.best > 1e299) {
    obs.reason = "no upright assignment of " + std::to_string(n) + " round orange blobs has the blob sizes its range gives (within " +
                 format_fixed(o.max_size_ratio, 1) + "x; the nearest is " + format_fixed(search.nearest_size, 1) + "x off)";
    return obs;
  }
  obs.reprojection_rms_px = search.best;
  obs.size_ratio = search.best_size;
  obs.blob_of_point = search.best_perm;
  obs.reprojected_px = search.reprojected();
  if (search.best > o.max_reprojection_px) {
    obs.reason = "best pose reprojects with " + std::to_string(search.best) + " px RMS (limit " +
                 std::to_string(o.max_reprojection_px) + ")";
    return obs;
  }
  if (o.max_range_m > 0 && search.best_t.norm() > o.max_range_m) {
    obs.reason = "the mark is " + format_fixed(search.best_t.norm(), 1) + " m away, farther than the " + format_fixed(o.max_range_m, 1) +
                 " m its fixes are good to";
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

}  // namespace

MarkObservation locate_mark(const cv::Mat& bgr, double roll, double pitch, double yaw, const CameraParams& cam,
                            const MarkerParams& mark, const VisionOptions& o, const std::optional<cv::Rect>& window) {
  if (bgr.empty() || bgr.type() != CV_8UC3) {
    MarkObservation obs;
    obs.reason = "not a BGR image";
    return obs;
  }
  const cv::Rect whole(0, 0, bgr.cols, bgr.rows);
  if (window) {
    const cv::Rect w = *window & whole;
    if (w.area() > 0 && w != whole) {
      MarkObservation obs = locate_in(orange_mask(bgr, w, mark, o.morphology_px), w, bgr.size(), roll, pitch, yaw, cam, mark, o);
      if (obs.ok) {
        obs.window = w;
        return obs;
      }
    }
  }
  MarkObservation obs = locate_in(orange_mask(bgr, whole, mark, o.morphology_px), whole, bgr.size(), roll, pitch, yaw, cam, mark, o);
  obs.window_missed = window.has_value();
  return obs;
}

MarkObservation locate_mark_in_mask(const cv::Mat& mask, double roll, double pitch, double yaw, const CameraParams& cam,
                                    const MarkerParams& mark, const VisionOptions& o) {
  CV_Assert(mask.type() == CV_8U);
  cv::Mat opened = mask.clone();
  remove_speckle(opened, o.morphology_px);
  const cv::Rect whole(0, 0, mask.cols, mask.rows);
  return locate_in(opened, whole, mask.size(), roll, pitch, yaw, cam, mark, o);
}

std::optional<cv::Rect> predict_window(const CameraParams& cam, const MarkerParams& mark, const Vec3& p_w_b, double roll, double pitch,
                                       double yaw, double margin_px) {
  const CameraPose pose = camera_pose(cam, p_w_b, roll, pitch, yaw);
  std::vector<cv::Point3d> pts;
  for (const Vec3& p_w : marker_points_w(mark)) {
    const Vec3 p_c = pose.R_c_w * p_w + pose.t_c_w;
    if (p_c(2) <= 0.05) return std::nullopt;  // m: behind the camera, or in its lens
    // Far outside the field the distortion polynomial folds back into the image: no window.
    if (std::abs(p_c(0) / p_c(2)) > cam.width / cam.fx || std::abs(p_c(1) / p_c(2)) > cam.height / cam.fy) return std::nullopt;
    pts.emplace_back(p_c(0), p_c(1), p_c(2));
  }
  const cv::Matx33d k(cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  std::vector<cv::Point2d> px;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, cv::Mat(cam.distortion, true), px);
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const cv::Point2d& q : px) {
    x0 = std::min(x0, q.x);
    y0 = std::min(y0, q.y);
    x1 = std::max(x1, q.x);
    y1 = std::max(y1, q.y);
  }
  // Grown by half the mark's own size on each side (the stickers' radius, the estimate's error
  // growing with the range's inverse as the mark does) and by margin_px.
  const double gx = 0.5 * (x1 - x0) + margin_px, gy = 0.5 * (y1 - y0) + margin_px;
  const cv::Rect box(cv::Point(static_cast<int>(std::floor(x0 - gx)), static_cast<int>(std::floor(y0 - gy))),
                     cv::Point(static_cast<int>(std::ceil(x1 + gx)), static_cast<int>(std::ceil(y1 + gy))));
  const cv::Rect w = box & cv::Rect(0, 0, cam.width, cam.height);
  if (w.area() == 0) return std::nullopt;
  return w;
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
