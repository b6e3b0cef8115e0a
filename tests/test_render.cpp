// The rendered camera: blob centroids land on the projected points; range, field of view and the
// occluder hide blobs; the geometric fix model agrees with what is drawn.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "colibri/sim/camera.hpp"

namespace colibri::sim {
namespace {

struct Fixture {
  Params p = default_params();
  SimParams sim = default_sim_params();
  CameraSimParams quiet() const {
    CameraSimParams s = sim.camera;
    s.pixel_noise = 0.0;
    s.illumination_std = 0.0;
    return s;
  }
};

TruthState pose(double x, double y, double z, double roll, double pitch, double yaw) {
  TruthState t;
  t.s << x, y, z, yaw, 0, 0, 0, 0;
  t.roll = roll;
  t.pitch = pitch;
  return t;
}

// Orange pixels by their red-minus-blue excess, centroids of the connected blobs.
std::vector<cv::Point2d> blob_centroids(const cv::Mat& bgr) {
  std::vector<cv::Mat> ch;
  cv::split(bgr, ch);
  cv::Mat diff, mask;
  cv::subtract(ch[2], ch[0], diff, cv::noArray(), CV_16S);
  mask = diff > 80;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids);
  std::vector<cv::Point2d> out;
  for (int i = 1; i < n; ++i) {
    // Intensity-weighted centroid over the blob's pixels (anti-aliased edges count partially).
    const cv::Rect r(stats.at<int>(i, 0) - 2, stats.at<int>(i, 1) - 2, stats.at<int>(i, 2) + 4, stats.at<int>(i, 3) + 4);
    const cv::Rect roi = r & cv::Rect(0, 0, bgr.cols, bgr.rows);
    double sw = 0, sx = 0, sy = 0;
    for (int y = roi.y; y < roi.y + roi.height; ++y)
      for (int x = roi.x; x < roi.x + roi.width; ++x) {
        const double w = std::max(0, diff.at<short>(y, x) - 40);
        sw += w;
        sx += w * x;
        sy += w * y;
      }
    out.emplace_back(sx / sw, sy / sw);
  }
  return out;
}

TEST(Render, BlobCentroidsLieWithinHalfAPixelOfTheProjectedPoints) {
  Fixture f;
  const auto cs = f.quiet();
  MarkRenderer r(*f.p.camera, *f.p.marker, cs, 3);
  int checked = 0;
  // Distances 1 to 2.5 m from the mark, sideways offsets, yaw, roll and pitch.
  for (double x : {0.0, 0.8, 1.5})
    for (double y : {-0.3, 0.0, 0.3})
      for (double yaw : {-0.15, 0.0, 0.15})
        for (double tilt : {-0.1, 0.1}) {
          const TruthState t = pose(x, y, 1.2, tilt, -tilt / 2.0, yaw);
          const auto frame = r.render(0.0, t);
          const auto& vis = frame.visibility;
          if (vis.count != 4) continue;
          const auto c = blob_centroids(frame.bgr);
          ASSERT_EQ(c.size(), 4u) << "x " << x << " y " << y << " yaw " << yaw;
          for (std::size_t i = 0; i < 4; ++i) {
            double best = 1e9;
            for (const auto& q : c) best = std::min(best, std::hypot(q.x - vis.centre_px[i](0), q.y - vis.centre_px[i](1)));
            EXPECT_LT(best, 0.5) << "blob " << i << " at x " << x << " y " << y << " yaw " << yaw << " tilt " << tilt;
          }
          ++checked;
        }
  EXPECT_GE(checked, 40);
}

TEST(Render, BlobsBeyondRangeOrOutOfViewAreNotDrawn) {
  Fixture f;
  const auto cs = f.quiet();
  MarkRenderer r(*f.p.camera, *f.p.marker, cs, 3);
  // 4.2 m from the mark (beyond 3.5 m): nothing orange.
  auto far = r.render(0.0, pose(-1.7, 0.0, 1.2, 0, 0, 0));
  EXPECT_EQ(far.visibility.count, 0);
  EXPECT_TRUE(blob_centroids(far.bgr).empty());
  // Facing away from the mark.
  auto away = r.render(0.0, pose(0.0, 0.0, 1.2, 0, 0, 3.0));
  EXPECT_EQ(away.visibility.count, 0);
  EXPECT_TRUE(blob_centroids(away.bgr).empty());
}

TEST(Render, AnOccluderHidesTheBlobsBehindIt) {
  Fixture f;
  auto cs = f.quiet();
  // A panel half-way to the mark covering its left half (y_w > 0 is the left seen from the origin).
  cs.occluder_w = {Vec3(1.2, 0.0, 0.8), Vec3(1.2, 0.6, 0.8), Vec3(1.2, 0.6, 1.6), Vec3(1.2, 0.0, 1.6)};
  MarkRenderer r(*f.p.camera, *f.p.marker, cs, 3);
  const auto fr = r.render(0.0, pose(0.0, 0.0, 1.2, 0, 0, 0));
  EXPECT_EQ(fr.visibility.count, 2);
  EXPECT_EQ(blob_centroids(fr.bgr).size(), 2u);
  GeometricFixModel g(*f.p.camera, *f.p.marker, cs, Rng(1));
  EXPECT_FALSE(g.capture(0.0, pose(0.0, 0.0, 1.2, 0, 0, 0)).has_value());
}

TEST(Render, FramesAreDeterministicAndNoisy) {
  Fixture f;
  MarkRenderer a(*f.p.camera, *f.p.marker, f.sim.camera, 11), b(*f.p.camera, *f.p.marker, f.sim.camera, 11);
  const auto t = pose(0.5, 0.1, 1.1, 0.05, 0.0, 0.1);
  const auto fa = a.render(0.0, t), fb = b.render(0.0, t);
  EXPECT_EQ(cv::norm(fa.bgr, fb.bgr, cv::NORM_INF), 0.0);
  const auto fa2 = a.render(0.0, t);  // same pose, next frame: new noise and illumination
  EXPECT_GT(cv::norm(fa.bgr, fa2.bgr, cv::NORM_L1), 1000.0);
  EXPECT_EQ(fa.bgr.cols, 640);
  EXPECT_EQ(fa.bgr.rows, 360);
  EXPECT_EQ(fa.bgr.type(), CV_8UC3);
}

TEST(Visibility, BlobCentresAreOpenCvsProjectionToTheLastBit) {
  // mark_visibility projects the centres with its own plumb_bob arithmetic (OpenCV's order);
  // every term of the distortion is on, and the poses sweep the image out to its edges.
  Fixture f;
  for (const std::array<double, 5>& dist :
       {f.p.camera->distortion, std::array<double, 5>{-0.31, 0.12, 0.0013, -0.0021, -0.025}}) {
    CameraParams cam = *f.p.camera;
    cam.distortion = dist;
    const cv::Mat k = (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
    const cv::Mat d = (cv::Mat_<double>(1, 5) << cam.distortion[0], cam.distortion[1], cam.distortion[2],
                       cam.distortion[3], cam.distortion[4]);
    const cv::Mat zero = cv::Mat::zeros(3, 1, CV_64F);
    const auto pts_w = marker_points_w(*f.p.marker);
    int compared = 0;
    for (int i = 0; i < 400; ++i) {
      const TruthState t = pose(-0.5 + 0.004 * i, 0.9 * std::sin(0.37 * i), 0.6 + 0.002 * i, 0.1 * std::sin(0.11 * i),
                                0.1 * std::cos(0.13 * i), 0.6 * std::sin(0.07 * i));
      const CameraPose cp = camera_pose(cam, t.s.head<3>(), t.roll, t.pitch, t.s(kPsi));
      const MarkVisibility v = mark_visibility(cam, *f.p.marker, f.sim.camera, cp);
      for (std::size_t b = 0; b < 4; ++b) {
        if (!v.seen[b]) continue;
        const Vec3 p_c = cp.R_c_w * pts_w[b] + cp.t_c_w;
        std::vector<cv::Point2d> px;
        cv::projectPoints(std::vector<cv::Point3d>{{p_c(0), p_c(1), p_c(2)}}, zero, zero, k, d, px);
        EXPECT_EQ(v.centre_px[b](0), px[0].x) << "pose " << i << ", blob " << b;
        EXPECT_EQ(v.centre_px[b](1), px[0].y) << "pose " << i << ", blob " << b;
        ++compared;
      }
    }
    EXPECT_GT(compared, 600);
  }
}

TEST(GeometricFix, NoisyAroundTheTruthWhenTheMarkIsInView) {
  Fixture f;
  GeometricFixModel g(*f.p.camera, *f.p.marker, f.sim.camera, Rng(4));
  double se = 0;
  int n = 0;
  for (int i = 0; i < 2000; ++i) {
    const auto fix = g.capture(i / 30.0, pose(0.3, -0.2, 1.2, 0, 0, 0.1));
    ASSERT_TRUE(fix.has_value());
    se += (fix->x_w - 0.3) * (fix->x_w - 0.3);
    ++n;
  }
  EXPECT_NEAR(std::sqrt(se / n), f.sim.camera.fix_noise, 0.1 * f.sim.camera.fix_noise);
}

}  // namespace
}  // namespace colibri::sim
