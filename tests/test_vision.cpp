// Marker vision on rendered images: fixes at known poses, the blob-to-point matching under roll and
// yaw, the paper's four-blob rule, hue wrap-around.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include <opencv2/imgproc.hpp>

#include "colibri/sim/camera.hpp"
#include "colibri/vision/colour_table.hpp"
#include "colibri/vision/marker.hpp"

namespace colibri::vision {
namespace {

struct Scene {
  Params p = default_params();
  sim::SimParams sim = sim::default_sim_params();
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
  sim::MarkRenderer renderer(*sc.p.camera, *sc.p.marker, sc.sim.camera, 5);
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

TEST(Vision, NoMarkIsABadObservationAndAFifthBlobIsNoise) {
  Scene sc;
  sim::MarkRenderer renderer(*sc.p.camera, *sc.p.marker, sc.sim.camera, 6);
  // facing away from the mark
  sim::RenderedFrame f = renderer.render(0.0, sc.at(Vec3(0, 0, 1.2), 3.0));
  MarkObservation o = locate_mark(f.bgr, 0, 0, 3.0, *sc.p.camera, *sc.p.marker);
  EXPECT_FALSE(o.ok);
  EXPECT_NE(o.reason.find("found 0 orange blobs"), std::string::npos) << o.reason;
  // an orange thing beside the mark
  f = renderer.render(0.0, sc.at(Vec3(0, 0, 1.2), 0.0));
  cv::circle(f.bgr, {60, 300}, 9, cv::Scalar(0, 120, 255), cv::FILLED);
  o = locate_mark(f.bgr, 0, 0, 0, *sc.p.camera, *sc.p.marker);
  EXPECT_TRUE(o.ok) << o.reason;  // the mark's four are chosen; the paper refused the image
  EXPECT_EQ(o.blobs.size(), 5u);
  EXPECT_NEAR(o.p_w_b(0), 0.0, 0.05);
  EXPECT_NEAR(o.p_w_b(1), 0.0, 0.03);
  for (int b : o.blob_of_point) EXPECT_NE(b, 4) << "the disc at (60, 300) taken for a sticker";
  // three of the mark's blobs covered, the disc beside: two round blobs, too few
  for (std::size_t i = 1; i < 4; ++i) {
    const Vec2& c = f.visibility.centre_px[i];
    cv::circle(f.bgr, {static_cast<int>(c(0)), static_cast<int>(c(1))}, 12, cv::Scalar(150, 150, 150), cv::FILLED);
  }
  o = locate_mark(f.bgr, 0, 0, 0, *sc.p.camera, *sc.p.marker);
  EXPECT_FALSE(o.ok);
  EXPECT_NE(o.reason.find("found 2 orange blobs of at least 15 px, 2 of them round and no larger than a sticker at 0.4 m (need 4)"), std::string::npos) << o.reason;
}

TEST(Vision, HueRangeMayWrapAroundRed) {
  Scene sc;
  sim::MarkRenderer renderer(*sc.p.camera, *sc.p.marker, sc.sim.camera, 7);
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
  sim::MarkRenderer renderer(*sc.p.camera, *sc.p.marker, sc.sim.camera, 8);
  const sim::RenderedFrame f = renderer.render(0.0, sc.at(Vec3(0, 0, 1.2), 0.0));
  const MarkObservation o = locate_mark(f.bgr, 0.7, 0, 0, *sc.p.camera, *sc.p.marker);
  EXPECT_FALSE(o.ok);
  EXPECT_NE(o.reason.find("upright"), std::string::npos) << o.reason;
}

TEST(Vision, AHeadingThatDisagreesWithTheNavdataYawIsRefused) {
  Scene sc;
  sim::MarkRenderer renderer(*sc.p.camera, *sc.p.marker, sc.sim.camera, 9);
  const sim::RenderedFrame f = renderer.render(0.0, sc.at(Vec3(0, 0, 1.2), 0.0));
  // The image of a drone facing the mark, claimed to be taken at 0.5 rad of yaw
  MarkObservation o = locate_mark(f.bgr, 0, 0, 0.5, *sc.p.camera, *sc.p.marker);
  EXPECT_FALSE(o.ok);
  EXPECT_NE(o.reason.find("no upright assignment of 4 round orange blobs agrees with the navdata yaw within 0.22 rad (the nearest is 0.3"),
            std::string::npos)
      << o.reason;
  // Without the check (no yaw known yet) the fix comes, at the claimed yaw's world transform
  VisionOptions off;
  off.max_heading_error_rad = 0.0;
  o = locate_mark(f.bgr, 0, 0, 0.5, *sc.p.camera, *sc.p.marker, off);
  EXPECT_TRUE(o.ok) << o.reason;
  EXPECT_NEAR(o.yaw_from_mark, 0.0, 0.15);  // IPPE's heading on the 30 cm mark at 2.5 m: a tenth of a radian
}

TEST(Vision, AnOrangeDiscWhereAHiddenBlobShouldBeGivesNoWrongFix) {
  // GIVEN the mark seen from 3 m, one blob covered by the background and an orange disc of its
  // size 6-10 cm (in the mark's plane) from where the blob was, in 8 directions
  Scene sc;
  sim::MarkRenderer renderer(*sc.p.camera, *sc.p.marker, sc.sim.camera, 10);
  const Vec3 at(-0.5, 0.1, 1.2);  // the mark hangs at x = 2.5 m
  const sim::RenderedFrame clean = renderer.render(0.0, sc.at(at, 0.0));
  ASSERT_EQ(clean.visibility.count, 4);
  const double range = 3.0, r_px = sc.p.camera->fx * sc.p.marker->blob_radius / range;
  VisionOptions off;
  off.max_heading_error_rad = 0.0;
  int wrong_without = 0, wrong_with = 0, fixes_with = 0;
  for (std::size_t hidden = 0; hidden < 4; ++hidden)
    for (double d_m : {0.06, 0.08, 0.10})
      for (int k = 0; k < 8; ++k) {
        cv::Mat img = clean.bgr.clone();
        const Vec2 c = clean.visibility.centre_px[hidden];
        const cv::Point centre(static_cast<int>(std::lround(c(0))), static_cast<int>(std::lround(c(1))));
        const cv::Vec3b orange = clean.bgr.at<cv::Vec3b>(centre);
        const cv::Vec3b wall = clean.bgr.at<cv::Vec3b>(centre + cv::Point(0, static_cast<int>(3 * r_px) + 4));
        cv::circle(img, centre, static_cast<int>(r_px) + 3, cv::Scalar(wall[0], wall[1], wall[2]), cv::FILLED);
        const double a = k * std::numbers::pi / 4, off_px = sc.p.camera->fx * d_m / range;
        const cv::Point disc(static_cast<int>(std::lround(c(0) + off_px * std::cos(a))), static_cast<int>(std::lround(c(1) + off_px * std::sin(a))));
        cv::circle(img, disc, static_cast<int>(std::lround(r_px)), cv::Scalar(orange[0], orange[1], orange[2]), cv::FILLED, cv::LINE_AA);
        const auto wrong = [&](const MarkObservation& o) { return o.ok && (o.p_w_b.head<2>() - at.head<2>()).norm() > 0.1; };
        wrong_without += wrong(locate_mark(img, 0, 0, 0.0, *sc.p.camera, *sc.p.marker, off)) ? 1 : 0;
        const MarkObservation o = locate_mark(img, 0, 0, 0.0, *sc.p.camera, *sc.p.marker);
        wrong_with += wrong(o) ? 1 : 0;
        fixes_with += o.ok ? 1 : 0;
      }
  // THEN without the heading check some of the 96 images give a fix 10 cm or more wrong; with it none
  EXPECT_GT(wrong_without, 0);
  EXPECT_EQ(wrong_with, 0) << fixes_with << " fixes with the check";
}

TEST(Vision, UpToSixOrangeDiscsAnywhereAreNoiseNotARefusalAndNeverAWrongFix) {
  // GIVEN the mark from 1.5-3 m with 1 to 6 orange discs of a sticker's size (radius 2-8 px)
  // anywhere else in the image, 60 images
  Scene sc;
  sim::MarkRenderer renderer(*sc.p.camera, *sc.p.marker, sc.sim.camera, 11);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int fixes = 0, wrong = 0;
  for (int i = 0; i < 60; ++i) {
    const Vec3 at(-0.5 + 1.5 * u(rng), 0.4 * (u(rng) - 0.5), 1.0 + 0.4 * u(rng));
    const double yaw = 0.2 * (u(rng) - 0.5);
    sim::RenderedFrame f = renderer.render(0.0, sc.at(at, yaw));
    ASSERT_EQ(f.visibility.count, 4);
    const cv::Vec3b orange = f.bgr.at<cv::Vec3b>(cv::Point(static_cast<int>(f.visibility.centre_px[0](0)), static_cast<int>(f.visibility.centre_px[0](1))));
    for (int k = 0, placed = 0; placed < 1 + i % 6 && k < 100; ++k) {
      const Vec2 c(u(rng) * sc.p.camera->width, u(rng) * sc.p.camera->height);
      bool near_mark = false;
      for (const Vec2& b : f.visibility.centre_px) near_mark = near_mark || (c - b).norm() < 25.0;
      if (near_mark) continue;
      cv::circle(f.bgr, cv::Point(static_cast<int>(c(0)), static_cast<int>(c(1))), 2 + static_cast<int>(6 * u(rng)),
                 cv::Scalar(orange[0], orange[1], orange[2]), cv::FILLED, cv::LINE_AA);
      ++placed;
    }
    const MarkObservation o = locate_mark(f.bgr, 0, 0, yaw, *sc.p.camera, *sc.p.marker);
    fixes += o.ok ? 1 : 0;
    wrong += o.ok && (o.p_w_b.head<2>() - at.head<2>()).norm() > 0.1 ? 1 : 0;
  }
  // THEN the mark is found among them nearly always, and no fix is 0.1 m wrong
  EXPECT_GE(fixes, 57);
  EXPECT_EQ(wrong, 0);
}

}  // namespace
}  // namespace colibri::vision

namespace colibri::vision {
namespace {

// Images the colour table is held to: rendered marks, and noise over every hue, saturation and value.
std::vector<cv::Mat> colour_images() {
  Scene sc;
  sim::MarkRenderer renderer(*sc.p.camera, *sc.p.marker, sc.sim.camera, 21);
  std::vector<cv::Mat> out;
  for (const Vec3& pos : {Vec3(0, 0, 1.2), Vec3(1.2, 0.3, 1.0), Vec3(-0.5, -0.4, 1.5)}) out.push_back(renderer.render(0.0, sc.at(pos, 0.1)).bgr);
  cv::Mat noise(360, 640, CV_8UC3);
  cv::randu(noise, cv::Scalar::all(0), cv::Scalar::all(256));
  out.push_back(noise);
  return out;
}

TEST(ColourTable, GivesOpenCVsHsvRangeMaskExactlyWithAndWithoutTheHueWrap) {
  Scene sc;
  MarkerParams wrap = *sc.p.marker;
  wrap.hsv_low = Vec3(170, 60, 40);  // a red mark: H 170..180 and 0..12
  wrap.hsv_high = Vec3(12, 255, 230);
  for (const MarkerParams& mark : {*sc.p.marker, wrap}) {
    const auto table = colour_table(mark);
    EXPECT_EQ(colour_table(mark), table);  // built once, kept
    for (const cv::Mat& img : colour_images()) {
      cv::Mat want, got;
      hsv_range_mask(img, mark, want);
      table->mask(img, cv::Rect(0, 0, img.cols, img.rows), got);
      EXPECT_EQ(cv::countNonZero(want != got), 0) << "low H " << mark.hsv_low(0);
      EXPECT_GT(cv::countNonZero(want), 0);
      // A window's mask is the whole mask's window.
      const cv::Rect roi(101, 37, 211, 150);
      table->mask(img, roi, got);
      EXPECT_EQ(cv::countNonZero(want(roi) != got), 0);
    }
  }
}

TEST(Vision, TheTrackingWindowGivesTheWholeImagesFixToTheLastBit) {
  Scene sc;
  sim::MarkRenderer renderer(*sc.p.camera, *sc.p.marker, sc.sim.camera, 22);
  int windowed = 0, seen = 0;
  for (const Vec3& pos : {Vec3(0, 0, 1.2), Vec3(0.6, 0.5, 1.0), Vec3(-0.8, -0.6, 1.5), Vec3(1.2, 0.2, 1.3), Vec3(1.6, -0.1, 1.1)}) {
    for (double roll : {0.0, 0.3}) {
      const TruthState truth = sc.at(pos, 0.1, roll, 0.02);
      const sim::RenderedFrame f = renderer.render(0.0, truth);
      if (f.visibility.count != 4) continue;
      ++seen;
      const auto window = predict_window(*sc.p.camera, *sc.p.marker, pos, roll, 0.02, 0.1);
      ASSERT_TRUE(window.has_value());
      EXPECT_LT(window->area(), 640 * 360 / 2) << "a window, not the image";
      for (const Vec2& c : f.visibility.centre_px) EXPECT_TRUE(window->contains(cv::Point(static_cast<int>(c(0)), static_cast<int>(c(1)))));
      const MarkObservation whole = locate_mark(f.bgr, roll, 0.02, 0.1, *sc.p.camera, *sc.p.marker);
      const MarkObservation tracked = locate_mark(f.bgr, roll, 0.02, 0.1, *sc.p.camera, *sc.p.marker, {}, window);
      ASSERT_TRUE(whole.ok && tracked.ok) << whole.reason << tracked.reason;
      ASSERT_TRUE(tracked.window.has_value());
      EXPECT_FALSE(whole.window.has_value());
      EXPECT_EQ(tracked.p_w_b, whole.p_w_b);  // bit for bit
      EXPECT_EQ(tracked.yaw_from_mark, whole.yaw_from_mark);
      EXPECT_EQ(tracked.reprojection_rms_px, whole.reprojection_rms_px);
      ++windowed;
    }
  }
  EXPECT_GE(seen, 6);
  EXPECT_EQ(windowed, seen);
}

TEST(Vision, AWindowThatMissesOrCutsTheMarkFallsBackToTheWholeImage) {
  Scene sc;
  sim::MarkRenderer renderer(*sc.p.camera, *sc.p.marker, sc.sim.camera, 23);
  const sim::RenderedFrame f = renderer.render(0.0, sc.at(Vec3(0.2, 0.1, 1.2), 0.0));
  ASSERT_EQ(f.visibility.count, 4);
  const MarkObservation whole = locate_mark(f.bgr, 0.0, 0.0, 0.0, *sc.p.camera, *sc.p.marker);
  ASSERT_TRUE(whole.ok) << whole.reason;
  // A window in the image's corner, away from the mark; and one through the middle of a sticker.
  const Vec2 c0 = f.visibility.centre_px[0];
  const cv::Rect corner(0, 0, 80, 60);
  const cv::Rect cut(static_cast<int>(c0(0)), 0, 640 - static_cast<int>(c0(0)), 360);
  for (const cv::Rect& w : {corner, cut}) {
    const MarkObservation o = locate_mark(f.bgr, 0.0, 0.0, 0.0, *sc.p.camera, *sc.p.marker, {}, w);
    ASSERT_TRUE(o.ok) << o.reason;
    EXPECT_FALSE(o.window.has_value());
    EXPECT_TRUE(o.window_missed);
    EXPECT_EQ(o.p_w_b, whole.p_w_b);
  }
  // A mark behind the camera, or out of the image, gives no window.
  EXPECT_FALSE(predict_window(*sc.p.camera, *sc.p.marker, Vec3(0, 0, 1.2), 0.0, 0.0, std::numbers::pi).has_value());
  EXPECT_FALSE(predict_window(*sc.p.camera, *sc.p.marker, Vec3(0, 0, 1.2), 0.0, 0.0, 1.3).has_value());
}

}  // namespace
}  // namespace colibri::vision

namespace colibri::vision {
namespace {
TEST(Vision, OrangeThingsLargerThanAStickerDoNotCrowdTheStickersOut) {
  // GIVEN the mark from 3 m (stickers of about 75 px) and five round orange things of 12,000 px
  // each, larger than a sticker seen from 0.4 m
  Scene sc;
  sim::MarkRenderer renderer(*sc.p.camera, *sc.p.marker, sc.sim.camera, 24);
  const Vec3 at(-0.5, 0.0, 1.2);
  const sim::RenderedFrame f = renderer.render(0.0, sc.at(at, 0.0));
  ASSERT_EQ(f.visibility.count, 4);
  cv::Mat img = f.bgr.clone();
  const Vec2 c = f.visibility.centre_px[0];
  const cv::Vec3b orange = f.bgr.at<cv::Vec3b>(cv::Point(static_cast<int>(std::lround(c(0))), static_cast<int>(std::lround(c(1)))));
  for (const cv::Point q : {cv::Point(75, 75), cv::Point(75, 285), cv::Point(565, 75), cv::Point(565, 285), cv::Point(320, 295)})
    cv::circle(img, q, 62, cv::Scalar(orange[0], orange[1], orange[2]), cv::FILLED, cv::LINE_AA);
  // THEN the stickers are still the candidates, and the fix is right
  const MarkObservation o = locate_mark(img, 0.0, 0.0, 0.0, *sc.p.camera, *sc.p.marker);
  ASSERT_TRUE(o.ok) << o.reason;
  EXPECT_EQ(o.blobs.size(), 9u);
  EXPECT_LT((o.p_w_b.head<2>() - at.head<2>()).norm(), 0.05);
}

TEST(Vision, TheBlobSizesOfACleanMarkAgreeWithItsRangeWithinTheBound) {
  // GIVEN clean renders from 0.7 to 3.5 m, rolled up to 30 degrees, turned up to 0.3 rad
  Scene sc;
  sim::MarkRenderer renderer(*sc.p.camera, *sc.p.marker, sc.sim.camera, 5);
  VisionOptions unchecked;
  unchecked.max_size_ratio = 0.0;
  double worst = 0.0;
  int fixes = 0, refused = 0;
  for (double x : {-1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 1.8})
    for (const Vec3& off : {Vec3(0, 0, 1.2), Vec3(0, 0.5, 1.0), Vec3(0, -0.6, 1.5)})
      for (double yaw : {0.0, 0.25, -0.3})
        for (double roll : {0.0, 0.52, -0.52}) {
          const TruthState truth = sc.at(Vec3(x, off(1), off(2)), yaw, roll, 0.05);
          const sim::RenderedFrame f = renderer.render(0.0, truth);
          if (f.visibility.count != 4) continue;
          const MarkObservation m = locate_mark(f.bgr, roll, 0.05, yaw, *sc.p.camera, *sc.p.marker, unchecked);
          if (!m.ok) continue;
          ++fixes;
          worst = std::max(worst, m.size_ratio);
          refused += locate_mark(f.bgr, roll, 0.05, yaw, *sc.p.camera, *sc.p.marker).ok ? 0 : 1;
        }
  // THEN every blob's area is within 1.8x of its sticker's from the pose (1.68 at worst), under
  // the bound of 2, and the check refuses none of them
  EXPECT_GE(fixes, 100);
  EXPECT_GT(worst, 1.0);
  EXPECT_LT(worst, 1.8);
  EXPECT_EQ(refused, 0);
}
}  // namespace
}  // namespace colibri::vision

namespace colibri::vision {
namespace {

TEST(Vision, AMarkFartherThanTheRangeLimitGivesNoFixAndSaysSo) {
  Scene sc;
  sim::MarkRenderer renderer(*sc.p.camera, *sc.p.marker, sc.sim.camera, 25);
  const sim::RenderedFrame f = renderer.render(0.0, sc.at(Vec3(-0.5, 0.0, 1.2), 0.0));  // the camera 2.9 m from the mark
  ASSERT_EQ(f.visibility.count, 4);
  EXPECT_TRUE(locate_mark(f.bgr, 0.0, 0.0, 0.0, *sc.p.camera, *sc.p.marker).ok);
  VisionOptions near;
  near.max_range_m = 2.5;
  const MarkObservation o = locate_mark(f.bgr, 0.0, 0.0, 0.0, *sc.p.camera, *sc.p.marker, near);
  EXPECT_FALSE(o.ok);
  EXPECT_NE(o.reason.find("the mark is 2.9 m away, farther than the 2.5 m its fixes are good to"), std::string::npos) << o.reason;
}

}  // namespace
}  // namespace colibri::vision
