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
