// The mark seen through the AR.Drone's video path: rendered images encoded to H.264 the way the
// emulator sends them, decoded the way the link receives them, then located by the marker vision.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "colibri/ardrone/pave.hpp"
#include "colibri/ardrone/video_decoder.hpp"
#include "colibri/core/files.hpp"
#include "colibri/core/params.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/sim/camera.hpp"
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "colibri/core/error.hpp"
#include "colibri/vision/colour_calibration.hpp"
#include "colibri/vision/colour_table.hpp"
#include "colibri/vision/marker.hpp"
#include "test_helpers.hpp"

namespace colibri {
namespace {

TEST(VideoVision, TheCodecMovesTheMarksFixesByLittle) {
  const Params p = read_params(std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml");
  sim::MarkRenderer renderer(*p.camera, *p.marker, sim::sim_params(p, "the test").camera, 7);
  const auto eight = missions::builtin("eight");
  ardrone::H264Encoder encoder(p.camera->width, p.camera->height, 30);
  ardrone::H264Decoder decoder;
  Vec3 sq = Vec3::Zero();  // sums of squared differences, decoded minus uncompressed: x, y (m), heading (rad)
  int n = 0, decoded_fixes = 0;
  constexpr int kFrames = 300;  // 10 s of the eight at 30 Hz
  for (int i = 0; i < kFrames; ++i) {
    const double t = 5.0 + i / 30.0;
    const Pose4 x = eight->at(t).x;
    TruthState s;
    s.s(kX) = x(0), s.s(kY) = x(1), s.s(kZ) = x(2), s.s(kPsi) = x(3);
    const sim::RenderedFrame f = renderer.render(t, s);
    ardrone::PaveFrame pf;
    bool idr = false;
    pf.codec = ardrone::kPaveCodecH264;
    pf.payload = encoder.encode(f.bgr, &idr);
    pf.frame_type = idr ? ardrone::kPaveFrameIdr : 3;
    pf.frame_number = static_cast<std::uint32_t>(i);
    const auto img = decoder.decode(pf, t);
    ASSERT_TRUE(img) << "frame " << i;  // low delay: one picture out for each frame in
    const auto a = vision::locate_mark(f.bgr, 0.0, 0.0, x(3), *p.camera, *p.marker);
    const auto b = vision::locate_mark(img->bgr, 0.0, 0.0, x(3), *p.camera, *p.marker);
    decoded_fixes += b.ok;
    if (!a.ok || !b.ok) continue;
    sq += Vec3(b.p_w_b(0) - a.p_w_b(0), b.p_w_b(1) - a.p_w_b(1), b.yaw_from_mark - a.yaw_from_mark).cwiseAbs2();
    ++n;
  }
  EXPECT_EQ(decoded_fixes, kFrames);
  ASSERT_GT(n, kFrames / 2);
  const Vec3 rms = (sq / n).cwiseSqrt();
  // Chroma copied to 2x2 blocks (swscale's fast path) moved them by 13.8 mm rms in x (the depth,
  // seen from the mark), 3.9 mm in y and 63 mrad in heading; interpolated, by 7.4 mm, 2.0 mm, 24 mrad.
  EXPECT_LT(rms(0), 0.009) << rms.transpose();
  EXPECT_LT(rms(1), 0.0025) << rms.transpose();
  EXPECT_LT(rms(2), 0.035) << rms.transpose();
}

// The 56 pictures of the real AR.Drone 2.0 capture of ../shared/fixtures (empty without it).
std::vector<cv::Mat> real_frames() {
  const auto dir = colibri::testing::fixtures_dir();
  if (dir.empty()) return {};
  const ardrone::PaveSplit s = ardrone::split_pave(read_file_bytes(dir / "video" / "python-ardrone_tcp5555.capture"));
  ardrone::H264Decoder dec;
  std::vector<cv::Mat> out;
  for (std::size_t i = 0; i < s.frames.size(); ++i)
    if (auto img = dec.decode(s.frames[i], 0.0)) out.push_back(img->bgr);
  for (auto& img : dec.flush()) out.push_back(img.bgr);
  return out;
}

TEST(VideoVision, TheMarkOnARealRoomsPicturesIsFoundAmongItsOrangeAndBrownThings) {
  // GIVEN the mark drawn onto each of the 56 real pictures (a room with a brown wooden table
  // inside the default orange range), seen from 1-3 m at a known attitude, and the raw pictures
  const std::vector<cv::Mat> frames = real_frames();
  if (frames.empty()) GTEST_SKIP() << "the real video capture is not in ../shared/fixtures: skipped";
  ASSERT_EQ(frames.size(), 56u);
  const Params p = read_params(std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml");
  sim::MarkRenderer renderer(*p.camera, *p.marker, sim::sim_params(p, "the test").camera, 12);
  std::vector<double> err;
  int raw_fixes = 0, several = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const double range = 1.0 + 2.0 * static_cast<double>(i) / 55.0;  // m, to the mark at x = 2.5 m
    TruthState s;
    s.s(kX) = 2.5 - range, s.s(kY) = 0.25 * std::sin(0.7 * static_cast<double>(i)), s.s(kZ) = 1.2 + 0.1 * std::cos(static_cast<double>(i));
    s.s(kPsi) = 0.1 * std::sin(1.3 * static_cast<double>(i));
    s.roll = 0.05 * std::cos(0.9 * static_cast<double>(i));
    s.pitch = -0.04;
    renderer.set_wall(frames[i]);
    const sim::RenderedFrame f = renderer.render(0.0, s);
    ASSERT_EQ(f.visibility.count, 4) << "frame " << i;
    const auto o = vision::locate_mark(f.bgr, s.roll, s.pitch, s.s(kPsi), *p.camera, *p.marker);
    several += o.blobs.size() > 4 ? 1 : 0;
    if (o.ok) err.push_back((o.p_w_b.head<2>() - s.s.head<2>()).norm());
    raw_fixes += vision::locate_mark(frames[i], s.roll, s.pitch, s.s(kPsi), *p.camera, *p.marker).ok ? 1 : 0;
  }
  // THEN many pictures hold more orange blobs than the mark's, and still at least 95 % give a fix,
  // within 5 mm at the median and 2 cm at the 95th percentile; the raw pictures give none
  EXPECT_GE(several, 12);  // 16 of the 56
  EXPECT_GE(err.size(), 54u);  // 95 % of 56, rounded up
  std::sort(err.begin(), err.end());
  ASSERT_FALSE(err.empty());
  EXPECT_LT(err[err.size() / 2], 0.005);
  EXPECT_LT(err[static_cast<std::size_t>(0.95 * static_cast<double>(err.size() - 1))], 0.02);
  EXPECT_EQ(raw_fixes, 0);
}

}  // namespace
}  // namespace colibri

namespace colibri {
namespace {

TEST(VideoVision, TheColourTableGivesOpenCVsMaskOnEveryRealPicture) {
  const std::vector<cv::Mat> frames = real_frames();
  if (frames.empty()) GTEST_SKIP() << "the real video capture is not in ../shared/fixtures: skipped";
  const Params p = default_params();
  const auto table = vision::colour_table(*p.marker);
  std::size_t orange = 0;
  for (const cv::Mat& f : frames) {
    cv::Mat want, got;
    vision::hsv_range_mask(f, *p.marker, want);
    table->mask(f, cv::Rect(0, 0, f.cols, f.rows), got);
    ASSERT_EQ(cv::countNonZero(want != got), 0);
    orange += static_cast<std::size_t>(cv::countNonZero(want));
  }
  EXPECT_GT(orange, 1000u);  // the room's table is inside the default range: the test compares something
}

}  // namespace
}  // namespace colibri

namespace colibri {
namespace {

// The mark in stickers of `bgr` drawn onto the real pictures, 1.2-3 m away, at the i-th pose.
struct StickerScene {
  Params p = read_params(std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml");
  sim::MarkRenderer renderer{*p.camera, *p.marker, sim::sim_params(p, "the test").camera, 31};
  TruthState pose(std::size_t i) const {
    TruthState s;
    s.s(kX) = 2.5 - (1.2 + 1.8 * static_cast<double>(i % 28) / 27.0);
    s.s(kY) = 0.3 * std::sin(0.9 * static_cast<double>(i));
    s.s(kZ) = 1.2 + 0.1 * std::cos(static_cast<double>(i));
    s.s(kPsi) = 0.1 * std::sin(1.7 * static_cast<double>(i));
    s.roll = 0.06 * std::cos(0.8 * static_cast<double>(i));
    s.pitch = -0.03;
    return s;
  }
  cv::Mat image(const cv::Mat& wall, std::size_t i) {
    renderer.set_wall(wall);
    return renderer.render(0.0, pose(i)).bgr;
  }
};

TEST(VideoVision, TheColourCalibratedOnAFewPicturesFindsStickersTheDefaultRangeMisses) {
  // GIVEN stickers of a pinkish red (H about 171, outside the default 3-25) drawn onto the real
  // room's pictures: 10 to calibrate on, the other 46 held out
  const std::vector<cv::Mat> frames = real_frames();
  if (frames.empty()) GTEST_SKIP() << "the real video capture is not in ../shared/fixtures: skipped";
  StickerScene sc;
  sc.renderer.set_sticker_colour(cv::Scalar(90, 40, 200));
  std::vector<std::pair<std::string, cv::Mat>> train;
  for (std::size_t i = 0; i < 56; i += 6) train.emplace_back(std::string("frame") + std::to_string(i), sc.image(frames[i], i));
  // WHEN the colour is calibrated on them
  const vision::ColourCalibration c = vision::calibrate_colour(train, *sc.p.camera, *sc.p.marker);
  // THEN the range holds the stickers' hue and not the brown table's (H 6-10), the stickers and
  // little else, and every training picture gave the mark
  const auto in_hue = [&](double h) { return c.hsv_low(0) <= c.hsv_high(0) ? h >= c.hsv_low(0) && h <= c.hsv_high(0) : h >= c.hsv_low(0) || h <= c.hsv_high(0); };
  EXPECT_TRUE(in_hue(171) && !in_hue(8)) << c.hsv_low.transpose() << " / " << c.hsv_high.transpose();
  EXPECT_GE(c.mark_in_range, 0.99);
  EXPECT_LE(c.background_in_range, 1e-3);
  for (const auto& im : c.images) EXPECT_TRUE(im.found) << im.name << ": " << im.reason;
  // and on the held-out pictures, at a known attitude, the calibrated range gives a fix in 95 % of
  // them within 5 mm at the median, the default range in none; the raw pictures give no fix
  MarkerParams calibrated = *sc.p.marker;
  calibrated.hsv_low = c.hsv_low;
  calibrated.hsv_high = c.hsv_high;
  std::vector<double> err;
  int held = 0, default_fixes = 0, raw_fixes = 0;
  for (std::size_t i = 0; i < 56; ++i) {
    if (i % 6 == 0) continue;
    ++held;
    const cv::Mat img = sc.image(frames[i], i);
    const TruthState s = sc.pose(i);
    const auto o = vision::locate_mark(img, s.roll, s.pitch, s.s(kPsi), *sc.p.camera, calibrated);
    if (o.ok) err.push_back((o.p_w_b.head<2>() - s.s.head<2>()).norm());
    default_fixes += vision::locate_mark(img, s.roll, s.pitch, s.s(kPsi), *sc.p.camera, *sc.p.marker).ok ? 1 : 0;
    raw_fixes += vision::locate_mark(frames[i], s.roll, s.pitch, s.s(kPsi), *sc.p.camera, calibrated).ok ? 1 : 0;
  }
  EXPECT_GE(static_cast<double>(err.size()), 0.95 * held);
  ASSERT_FALSE(err.empty());
  std::sort(err.begin(), err.end());
  EXPECT_LT(err[err.size() / 2], 0.005);
  EXPECT_EQ(default_fixes, 0);
  EXPECT_EQ(raw_fixes, 0);
}

TEST(VideoVision, TheColourCalibrationRefusesPicturesWithoutTheMark) {
  const std::vector<cv::Mat> frames = real_frames();
  if (frames.empty()) GTEST_SKIP() << "the real video capture is not in ../shared/fixtures: skipped";
  const Params p = default_params();
  const std::vector<std::pair<std::string, cv::Mat>> raw{{"room0", frames[0]}, {"room30", frames[30]}};
  try {
    vision::calibrate_colour(raw, *p.camera, *p.marker);
    FAIL() << "calibrated on pictures without the mark";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("room0, room30"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace colibri

namespace colibri {
namespace {

TEST(VideoVision, BlobSizesThatDenyThePosesRangeKeepTheRoomsOwnFoursOut) {
  // GIVEN the 56 real pictures, without the mark, each thresholded at 45 hue windows (20 wide, every
  // 4th hue) and searched for the mark with no heading known and the camera level within 20 degrees
  const std::vector<cv::Mat> frames = real_frames();
  if (frames.empty()) GTEST_SKIP() << "the real video capture is not in ../shared/fixtures: skipped";
  const Params p = default_params();
  vision::VisionOptions with, without;
  with.attitude_tolerance_rad = without.attitude_tolerance_rad = 0.35;
  with.max_heading_error_rad = without.max_heading_error_rad = 0.0;
  without.max_size_ratio = 0.0;
  with.max_range_m = without.max_range_m = 0.0;  // the size check alone
  int found_with = 0, found_without = 0;
  for (const cv::Mat& f : frames) {
    cv::Mat hsv, mask;
    cv::cvtColor(f, hsv, cv::COLOR_BGR2HSV);
    for (int c = 0; c < 180; c += 4) {
      MarkerParams m = *p.marker;
      m.hsv_low = Vec3(c < 10 ? c + 170 : c - 10, 70, 50);
      m.hsv_high = Vec3(c + 10 >= 180 ? c - 170 : c + 10, 255, 255);
      vision::hsv_in_range(hsv, m.hsv_low, m.hsv_high, mask);
      found_with += vision::locate_mark_in_mask(mask, 0, 0, 0, *p.camera, m, with).ok ? 1 : 0;
      found_without += vision::locate_mark_in_mask(mask, 0, 0, 0, *p.camera, m, without).ok ? 1 : 0;
    }
  }
  // THEN without the size check the room's own orange and brown things make the mark's shape in
  // 29 of the 2520 searches; with it, 4
  EXPECT_GE(found_without, 20);
  EXPECT_LE(found_with, 6);
  EXPECT_LT(found_with, found_without / 4);
}

}  // namespace
}  // namespace colibri

namespace colibri {
namespace {

TEST(VideoVision, CalibrateColourWritesTheMarkersRangeAndRefusesPicturesWithoutIt) {
  const std::vector<cv::Mat> frames = real_frames();
  if (frames.empty()) GTEST_SKIP() << "the real video capture is not in ../shared/fixtures: skipped";
  colibri::testing::TempDir dir;
  StickerScene sc;
  sc.renderer.set_sticker_colour(cv::Scalar(90, 40, 200));
  std::string with, without;
  for (std::size_t i = 3; i < 56; i += 9) {
    const auto a = dir / (std::string("mark") + std::to_string(i) + ".png"), b = dir / (std::string("room") + std::to_string(i) + ".png");
    ASSERT_TRUE(cv::imwrite(a.string(), sc.image(frames[i], i)) && cv::imwrite(b.string(), frames[i]));
    with += ' ';
    with += a.string();
    without += ' ';
    without += b.string();
  }
  const auto out = dir / "colour.yaml";
  const auto r = colibri::testing::run_colibri("vision calibrate-colour" + with + " --out " + out.string(), dir.path());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("from 6 of 6 images"), std::string::npos) << r.out;
  const Params q = read_params(out), d = default_params();
  EXPECT_NE(q.marker->hsv_low, d.marker->hsv_low);
  EXPECT_EQ(q.marker->points_m, d.marker->points_m);  // the rest of the section kept
  EXPECT_EQ(q.camera->fx, d.camera->fx);              // and the other sections
  ASSERT_EQ(q.meta.inputs.size(), 6u);
  // The room alone: exit 2, each picture named, nothing written.
  const auto bad = dir / "bad.yaml";
  const auto e = colibri::testing::run_colibri("vision calibrate-colour" + without + " --out " + bad.string(), dir.path());
  EXPECT_EQ(e.status, 2);
  EXPECT_NE(e.err.find("room3.png"), std::string::npos) << e.err;
  EXPECT_NE(e.err.find("room48.png"), std::string::npos) << e.err;
  EXPECT_FALSE(std::filesystem::exists(bad));
}

}  // namespace
}  // namespace colibri
