// Marker vision on rendered images: fixes at known poses, the blob-to-point matching under roll and
// yaw, the paper's four-blob rule, hue wrap-around.
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "colibri/sim/camera.hpp"
#include "colibri/vision/marker.hpp"

namespace colibri::vision {
namespace {

struct Scene {
  Params p = default_params();
  TruthState at(const Vec3& p_w, double yaw, double roll = 0.0, double pitch = 0.0) const {
    TruthState s;
    s.s.head<3>() = p_w;
    s.s(kPsi) = yaw;
    s.roll = roll;
    s.pitch = pitch;
    return s;
  }
};

TEST(Vision, FixesAndMatchesAtRollsUpToThirtyDegreesAndAnyVisibleYaw) {
  Scene sc;
  sim::MarkRenderer renderer(*sc.p.camera, *sc.p.marker, sc.p.sim->camera, 5);
  int checked = 0;
  for (const Vec3& pos : {Vec3(0, 0, 1.2), Vec3(0.6, 0.5, 1.0), Vec3(-0.8, -0.6, 1.5), Vec3(1.2, 0.2, 1.3)}) {
    for (double yaw : {0.0, 0.25, -0.3}) {
      for (double roll : {0.0, 0.52, -0.52}) {
        const TruthState truth = sc.at(pos, yaw, roll, 0.05);
        const sim::RenderedFrame f = renderer.render(0.0, truth);
        if (f.visibility.count != 4) continue;
        const MarkObservation o = locate_mark(f.bgr, roll, 0.05, yaw, *sc.p.camera, *sc.p.marker);
        ASSERT_TRUE(o.ok) << o.reason << " at " << pos.transpose() << " yaw " << yaw << " roll " << roll;
        EXPECT_NEAR(o.p_w_b(0), pos(0), 0.05) << pos.transpose() << " yaw " << yaw << " roll " << roll;
        EXPECT_NEAR(o.p_w_b(1), pos(1), 0.03) << pos.transpose() << " yaw " << yaw << " roll " << roll;
        EXPECT_NEAR(o.p_w_b(2), pos(2), 0.03);
        // The pose's own heading is a diagnostic: a 30 cm mark at 2-3.5 m fixes it to only about
        // 0.08 rad, which is why the position uses the navdata attitude.
        EXPECT_NEAR(o.yaw_from_mark, yaw, 0.1);
        EXPECT_LT(o.reprojection_rms_px, 1.5);
        // each mark point matched to the blob nearest where the renderer put it
        for (std::size_t i = 0; i < 4; ++i) {
          const Vec2& b = o.blobs[static_cast<std::size_t>(o.blob_of_point[i])].centre_px;
          EXPECT_LT((b - f.visibility.centre_px[i]).norm(), 2.0) << "point " << i;
        }
        ++checked;
      }
    }
  }
  EXPECT_GE(checked, 25);
}

TEST(Vision, NoMarkOrAFifthBlobIsABadObservation) {
  Scene sc;
  sim::MarkRenderer renderer(*sc.p.camera, *sc.p.marker, sc.p.sim->camera, 6);
  // facing away from the mark
  sim::RenderedFrame f = renderer.render(0.0, sc.at(Vec3(0, 0, 1.2), 3.0));
  MarkObservation o = locate_mark(f.bgr, 0, 0, 3.0, *sc.p.camera, *sc.p.marker);
  EXPECT_FALSE(o.ok);
  EXPECT_NE(o.reason.find("found 0 orange blobs"), std::string::npos) << o.reason;
  // an orange thing beside the mark
  f = renderer.render(0.0, sc.at(Vec3(0, 0, 1.2), 0.0));
  cv::circle(f.bgr, {60, 300}, 9, cv::Scalar(0, 120, 255), cv::FILLED);
  o = locate_mark(f.bgr, 0, 0, 0, *sc.p.camera, *sc.p.marker);
  EXPECT_FALSE(o.ok);
  EXPECT_EQ(o.blobs.size(), 5u);
  EXPECT_NE(o.reason.find("need exactly 4"), std::string::npos);
}

TEST(Vision, HueRangeMayWrapAroundRed) {
  Scene sc;
  sim::MarkRenderer renderer(*sc.p.camera, *sc.p.marker, sc.p.sim->camera, 7);
  const sim::RenderedFrame f = renderer.render(0.0, sc.at(Vec3(0, 0, 1.2), 0.0));
  MarkerParams wrap = *sc.p.marker;
  wrap.hsv_low(0) = 170;  // 170..180 and 0..25
  EXPECT_TRUE(locate_mark(f.bgr, 0, 0, 0, *sc.p.camera, wrap).ok);
  MarkerParams miss = *sc.p.marker;
  miss.hsv_low(0) = 100;  // blue-green only
  miss.hsv_high(0) = 130;
  EXPECT_FALSE(locate_mark(f.bgr, 0, 0, 0, *sc.p.camera, miss).ok);
}

TEST(Vision, AWrongAttitudeIsRefused) {
  // The image of a level drone, claimed to be taken at 40 degrees of roll: no upright assignment.
  Scene sc;
  sim::MarkRenderer renderer(*sc.p.camera, *sc.p.marker, sc.p.sim->camera, 8);
  const sim::RenderedFrame f = renderer.render(0.0, sc.at(Vec3(0, 0, 1.2), 0.0));
  const MarkObservation o = locate_mark(f.bgr, 0.7, 0, 0, *sc.p.camera, *sc.p.marker);
  EXPECT_FALSE(o.ok);
  EXPECT_NE(o.reason.find("upright"), std::string::npos) << o.reason;
}

}  // namespace
}  // namespace colibri::vision
