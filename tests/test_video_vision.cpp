// The mark seen through the AR.Drone's video path: rendered images encoded to H.264 the way the
// emulator sends them, decoded the way the link receives them, then located by the marker vision.
#include <gtest/gtest.h>

#include <cmath>

#include "colibri/ardrone/pave.hpp"
#include "colibri/ardrone/video_decoder.hpp"
#include "colibri/core/params.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/sim/camera.hpp"
#include "colibri/vision/marker.hpp"

namespace colibri {
namespace {

TEST(VideoVision, TheCodecMovesTheMarksFixesByLittle) {
  const Params p = read_params(std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml");
  sim::MarkRenderer renderer(*p.camera, *p.marker, p.sim->camera, 7);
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

}  // namespace
}  // namespace colibri
