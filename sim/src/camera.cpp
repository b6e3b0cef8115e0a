// Rendering of the mark (OpenCV drawing) and the geometric fix model.
#include "colibri/sim/camera.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "colibri/core/error.hpp"

namespace colibri::sim {

cv::Mat camera_matrix(const CameraParams& c) {
  return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
}
cv::Mat dist_coeffs(const CameraParams& c) {
  return (cv::Mat_<double>(1, 5) << c.distortion[0], c.distortion[1], c.distortion[2], c.distortion[3],
          c.distortion[4]);
}

namespace {

// Off-axis limit: tan(60 deg). Beyond it a plumb_bob polynomial fitted to a 90-degree lens folds back.
constexpr double kMaxTanOffAxis = 1.7320508075688772;
constexpr int kCirclePoints = 32;   // polygon vertices per rendered blob
constexpr int kShift = 4;           // fillPoly sub-pixel bits: 1/16 px

// A camera-frame point the lens model (OpenCV's plumb_bob) holds for: in front, and not farther
// off axis than kMaxTanOffAxis, beyond which the polynomial distortion means nothing.
bool projectable(const cv::Point3d& p) { return p.z > 0.05 && std::hypot(p.x, p.y) <= kMaxTanOffAxis * p.z; }

// Projects camera-frame points; false if any is unusable.
bool project_all(const CameraParams& cam, const std::vector<cv::Point3d>& pts_c, std::vector<cv::Point2d>& px) {
  for (const auto& p : pts_c)
    if (!projectable(p)) return false;
  static const cv::Mat zero = cv::Mat::zeros(3, 1, CV_64F);
  cv::projectPoints(pts_c, zero, zero, camera_matrix(cam), dist_coeffs(cam), px);
  return true;
}

// The pixel of a camera-frame point under the plumb_bob model (k1, k2, p1, p2, k3), with the
// arithmetic of OpenCV's cv::projectPoints in its order (its x * (1 / z), its distortion terms),
// so that the two agree to the last bit (a test compares them). Hand-written for the visibility
// test alone, which projects four points at every camera capture of every simulated flight:
// there cv::projectPoints' set-up (conversions of its arguments to matrices, about 17,000
// instructions a call of four points) was a tenth of a geometric flight's time. Drawing, which projects
// hundreds of points a frame, and the vision keep OpenCV's.
cv::Point2d plumb_bob_pixel(const CameraParams& cam, const cv::Point3d& p) {
  const double iz = p.z != 0.0 ? 1.0 / p.z : 1.0;
  const double x = p.x * iz, y = p.y * iz;
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double a1 = 2 * x * y, a2 = r2 + 2 * x * x, a3 = r2 + 2 * y * y;
  const auto& k = cam.distortion;  // k1, k2, p1, p2, k3
  const double cdist = 1 + k[0] * r2 + k[1] * r4 + k[4] * r6;
  const double xd = x * cdist + k[2] * a1 + k[3] * a2;
  const double yd = y * cdist + k[2] * a3 + k[3] * a1;
  return {xd * cam.fx + cam.cx, yd * cam.fy + cam.cy};
}

// True if the segment a-b crosses the planar convex quad q (corners in order).
bool segment_hits_quad(const Vec3& a, const Vec3& b, const std::vector<Vec3>& q) {
  if (q.size() != 4) return false;
  const Vec3 n = (q[1] - q[0]).cross(q[2] - q[0]);
  const double da = n.dot(a - q[0]), db = n.dot(b - q[0]);
  if (da * db > 0.0 || da == db) return false;
  const Vec3 x = a + (b - a) * (da / (da - db));
  double sign = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    const double s = n.dot((q[(i + 1) % 4] - q[i]).cross(x - q[i]));
    if (sign == 0.0) sign = s;
    else if (s * sign < 0.0) return false;
  }
  return true;
}

}  // namespace

MarkVisibility mark_visibility(const CameraParams& cam, const MarkerParams& mark, const CameraSimParams& sim,
                               const CameraPose& pose) {
  MarkVisibility v;
  const auto pts_w = marker_points_w(mark);
  // The blobs in range and in front of the lens.
  for (std::size_t i = 0; i < 4; ++i) {
    const Vec3 p_c = pose.R_c_w * pts_w[i] + pose.t_c_w;
    if (p_c.norm() > sim.max_range) continue;
    const cv::Point3d q(p_c(0), p_c(1), p_c(2));
    if (!projectable(q)) continue;
    const cv::Point2d px = plumb_bob_pixel(cam, q);
    if (px.x < 0.0 || px.y < 0.0 || px.x > cam.width - 1.0 || px.y > cam.height - 1.0) continue;
    if (segment_hits_quad(pose.p_w_c, pts_w[i], sim.occluder_w)) continue;
    v.seen[i] = true;
    v.centre_px[i] = Vec2(px.x, px.y);
    ++v.count;
  }
  return v;
}

MarkRenderer::MarkRenderer(const CameraParams& cam, const MarkerParams& mark, const CameraSimParams& sim,
                           std::uint64_t seed)
    : cam_(cam), mark_(mark), sim_(sim), rng_(seed), points_w_(marker_points_w(mark)), r_w_m_(rotation_w_m(mark)) {
  const int w = cam.width, h = cam.height;
  // The wall: a beige-grey gradient with a few soft darker and lighter patches (fixed per seed).
  cv::Mat f(h, w, CV_32FC3);
  struct Patch {
    double x, y, r, amp;
  };
  std::vector<Patch> patches;
  for (int i = 0; i < 6; ++i)
    patches.push_back({rng_.uniform(0, w), rng_.uniform(0, h), rng_.uniform(0.1, 0.4) * w, rng_.uniform(-40, 40)});
  for (int y = 0; y < h; ++y) {
    auto* row = f.ptr<cv::Vec3f>(y);
    for (int x = 0; x < w; ++x) {
      double base = 150.0 + 40.0 * (static_cast<double>(y) / h) - 20.0 * (static_cast<double>(x) / w);
      for (const auto& p : patches) {
        const double d2 = ((x - p.x) * (x - p.x) + (y - p.y) * (y - p.y)) / (p.r * p.r);
        base += p.amp * std::exp(-d2);
      }
      row[x] = cv::Vec3f(static_cast<float>(base * 0.92), static_cast<float>(base * 0.97), static_cast<float>(base));
    }
  }
  f.convertTo(background_, CV_8UC3);
  // Sensor noise bank, split in its positive and negative parts for saturating add and subtract.
  cv::Mat n(2 * h, 2 * w, CV_32FC3);
  for (int y = 0; y < n.rows; ++y) {
    auto* row = n.ptr<cv::Vec3f>(y);
    for (int x = 0; x < n.cols; ++x)
      for (int c = 0; c < 3; ++c) row[x][c] = static_cast<float>(sim.pixel_noise * rng_.normal());
  }
  cv::Mat pos = cv::max(n, 0.0), neg = cv::max(-n, 0.0);
  pos.convertTo(noise_pos_, CV_8UC3);
  neg.convertTo(noise_neg_, CV_8UC3);
}

void MarkRenderer::set_wall(const cv::Mat& bgr) {
  if (bgr.type() != CV_8UC3 || bgr.cols != cam_.width || bgr.rows != cam_.height)
    throw InputError("render: the wall must be a " + std::to_string(cam_.width) + "x" + std::to_string(cam_.height) + " BGR image");
  bgr.copyTo(background_);
}

MarkVisibility MarkRenderer::render_into(const TruthState& truth, cv::Mat& out) {
  const CameraPose pose = camera_pose(cam_, truth.s.head<3>(), truth.roll, truth.pitch, truth.s(kPsi));
  // Draws that do not depend on the geometry come first, so every frame uses the same number.
  const double gain = std::clamp(1.0 + sim_.illumination_std * rng_.normal(), 0.5, 1.5);
  const int ox = static_cast<int>(rng_.uniform() * cam_.width);
  const int oy = static_cast<int>(rng_.uniform() * cam_.height);
  background_.convertTo(out, CV_8UC3, gain, 0.0);

  MarkVisibility vis = mark_visibility(cam_, mark_, sim_, pose);
  const cv::Scalar orange = sticker_bgr_ * gain;
  std::vector<cv::Point3d> circle_c(kCirclePoints);
  std::vector<cv::Point2d> px;
  std::vector<cv::Point> poly(kCirclePoints);
  const Vec3 ex = r_w_m_.col(0), ey = r_w_m_.col(1);
  for (std::size_t i = 0; i < 4; ++i) {
    const Vec3 c_c = pose.R_c_w * points_w_[i] + pose.t_c_w;
    if (c_c.norm() > sim_.max_range) continue;
    for (int k = 0; k < kCirclePoints; ++k) {
      const double a = 2.0 * std::numbers::pi * k / kCirclePoints;
      const Vec3 p_w = points_w_[i] + mark_.blob_radius * (std::cos(a) * ex + std::sin(a) * ey);
      const Vec3 p_c = pose.R_c_w * p_w + pose.t_c_w;
      circle_c[static_cast<std::size_t>(k)] = cv::Point3d(p_c(0), p_c(1), p_c(2));
    }
    if (!project_all(cam_, circle_c, px)) continue;
    for (int k = 0; k < kCirclePoints; ++k) {
      const auto& q = px[static_cast<std::size_t>(k)];
      poly[static_cast<std::size_t>(k)] = cv::Point(static_cast<int>(std::lround(q.x * (1 << kShift))),
                                                    static_cast<int>(std::lround(q.y * (1 << kShift))));
    }
    cv::fillPoly(out, std::vector<std::vector<cv::Point>>{poly}, orange, cv::LINE_AA, kShift);
  }
  // The occluder, drawn over the mark as a grey panel.
  if (sim_.occluder_w.size() == 4) {
    std::vector<cv::Point3d> q_c;
    for (const auto& q : sim_.occluder_w) {
      const Vec3 p_c = pose.R_c_w * q + pose.t_c_w;
      q_c.emplace_back(p_c(0), p_c(1), p_c(2));
    }
    if (project_all(cam_, q_c, px)) {
      std::vector<cv::Point> qp;
      for (const auto& q : px)
        qp.emplace_back(static_cast<int>(std::lround(q.x * (1 << kShift))), static_cast<int>(std::lround(q.y * (1 << kShift))));
      cv::fillPoly(out, std::vector<std::vector<cv::Point>>{qp}, cv::Scalar(90, 90, 95) * gain, cv::LINE_AA, kShift);
    }
  }
  if (sim_.blur_sigma > 0.0) cv::GaussianBlur(out, out, cv::Size(0, 0), sim_.blur_sigma);
  if (sim_.pixel_noise > 0.0) {
    const cv::Rect roi(ox, oy, cam_.width, cam_.height);
    cv::add(out, noise_pos_(roi), out);
    cv::subtract(out, noise_neg_(roi), out);
  }
  return vis;
}

RenderedFrame MarkRenderer::render(double t, const TruthState& truth) {
  RenderedFrame f;
  f.t_capture = t;
  f.visibility = render_into(truth, f.bgr);
  return f;
}

GeometricFixModel::GeometricFixModel(const CameraParams& cam, const MarkerParams& mark, const CameraSimParams& sim,
                                     Rng rng)
    : cam_(cam), mark_(mark), sim_(sim), rng_(std::move(rng)) {}

std::optional<VisualFix> GeometricFixModel::capture(double t, const TruthState& truth) {
  // Two draws per capture, seen or not, so visibility does not shift later noise.
  const double nx = rng_.normal(), ny = rng_.normal();
  const CameraPose pose = camera_pose(cam_, truth.s.head<3>(), truth.roll, truth.pitch, truth.s(kPsi));
  if (mark_visibility(cam_, mark_, sim_, pose).count != 4) return std::nullopt;
  return VisualFix{t, truth.s(kX) + sim_.fix_noise * nx, truth.s(kY) + sim_.fix_noise * ny};
}

}  // namespace colibri::sim
