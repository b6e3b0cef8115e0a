// The camera calibrated from chessboard images rendered with known cameras: the default one and
// the two real AR.Drone 2.0 front calibrations of ../shared/fixtures (skipped, and said so, without
// them); and what a failed board or a mixed set of images says.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "colibri/core/angles.hpp"
#include "colibri/core/camera_info.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/params.hpp"
#include "colibri/sim/chessboard.hpp"
#include "colibri/vision/calibration.hpp"
#include "test_helpers.hpp"

namespace colibri::vision {
namespace {

constexpr int kCornersX = 9, kCornersY = 6;
constexpr double kSquare = 0.02;  // m

// Twelve views as a person takes them: the board's centre on a 4 x 3 grid of the image, 0.5-0.6 m
// away, tilted up to 0.25 rad either way, so that its corners reach the image's corners.
std::vector<std::pair<std::string, cv::Mat>> views(const CameraParams& cam) {
  const sim::ChessboardRenderer r(cam);
  std::vector<std::pair<std::string, cv::Mat>> out;
  const Vec3 half(0.5 * (kCornersX - 1) * kSquare, 0.5 * (kCornersY - 1) * kSquare, 0.0);
  int i = 0;
  for (double v : {0.27, 0.5, 0.73})
    for (double u : {0.2, 0.4, 0.6, 0.8}) {
      const double z = 0.5 + 0.025 * (i % 5);
      const double tilt_x = 0.3 * (v < 0.5 ? 1 : v > 0.5 ? -1 : 0), tilt_y = 0.3 * (u < 0.5 ? -1 : 1) * (i % 2);
      const Mat3 rot = rotation_w_b(tilt_x, tilt_y, 0.1 * ((i % 3) - 1));
      const Vec3 centre((u * cam.width - cam.cx) / cam.fx * z, (v * cam.height - cam.cy) / cam.fy * z, z);
      out.emplace_back(std::string("view") + std::to_string(i) + ".png", r.render(kCornersX, kCornersY, kSquare, rot, centre - rot * half));
      ++i;
    }
  return out;
}

void expect_recovered(const CameraParams& truth, const std::string& what) {
  ChessboardOptions o;
  o.corners_x = kCornersX;
  o.corners_y = kCornersY;
  o.square_m = kSquare;
  const CameraCalibration c = calibrate_chessboard(views(truth), o, *default_params().camera);
  EXPECT_EQ(c.used.size(), 12u) << what;
  EXPECT_TRUE(c.failed.empty()) << what << ": " << (c.failed.empty() ? "" : c.failed.front());
  EXPECT_NEAR(c.camera.fx, truth.fx, 0.005 * truth.fx) << what;
  EXPECT_NEAR(c.camera.fy, truth.fy, 0.005 * truth.fy) << what;
  EXPECT_NEAR(c.camera.cx, truth.cx, 0.005 * truth.cx) << what;
  EXPECT_NEAR(c.camera.cy, truth.cy, 0.005 * truth.cy) << what;
  EXPECT_NEAR(c.camera.distortion[0], truth.distortion[0], 0.02) << what;
  EXPECT_LT(c.rms_px, 0.3) << what;
  EXPECT_GE(c.coverage, 0.75) << what;
  EXPECT_EQ(c.camera.width, truth.width);
  EXPECT_EQ(c.camera.t_b_c, default_params().camera->t_b_c);  // the mount is the base's
}

TEST(CameraCalibration, RecoversTheDefaultCameraFromTwelveRenderedBoards) {
  expect_recovered(*default_params().camera, "the default camera");
}

TEST(CameraCalibration, RecoversBothRealFrontCalibrations) {
  const auto dir = colibri::testing::fixtures_dir();
  if (dir.empty()) GTEST_SKIP() << "the real camera calibrations are not in ../shared/fixtures: skipped";
  for (const char* f : {"ardrone_autonomy_front.yaml", "tum_ardrone2_front.yml"})
    expect_recovered(read_camera_info(dir / "camera" / f, *default_params().camera), f);
}

TEST(CameraCalibration, TooFewBoardsNameTheImagesThatFailedAndMixedSizesAreRefused) {
  auto v = views(*default_params().camera);
  v.resize(4);
  v.emplace_back("wall.png", cv::Mat(360, 640, CV_8UC1, cv::Scalar(128)));
  ChessboardOptions o;
  o.square_m = kSquare;
  try {
    calibrate_chessboard(v, o, *default_params().camera);
    ADD_FAILURE() << "calibrated from 4 boards";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "calibrate-camera: a 9x6 board found in 4 of 5 images, need 5; not found in: wall.png");
  }
  v.back() = {"small.png", cv::Mat(180, 320, CV_8UC1, cv::Scalar(128))};
  EXPECT_THROW(calibrate_chessboard(v, o, *default_params().camera), InputError);
  o.corners_x = 2;
  EXPECT_THROW(o.validate(), InputError);
}

TEST(CameraCalibration, TheCommandWritesTheCameraSectionAndSaysWhatFailed) {
  colibri::testing::TempDir dir;
  std::string args = "vision calibrate-camera";
  for (const auto& [name, img] : views(*default_params().camera)) {
    cv::imwrite((dir / name).string(), img);
    args += std::string(" ") + (dir / name).string();
  }
  cv::imwrite((dir / "wall.png").string(), cv::Mat(360, 640, CV_8UC1, cv::Scalar(128)));
  const auto r = colibri::testing::run_colibri(
      args + " " + (dir / "wall.png").string() + " --board 9x6 --square 0.02 --out " + (dir / "p.yaml").string(), dir.path());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("from 12 of 13 images"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("wall.png: no 9x6 board found"), std::string::npos) << r.err;
  const Params p = read_params(dir / "p.yaml");
  EXPECT_NEAR(p.camera->fx, default_params().camera->fx, 0.005 * default_params().camera->fx);
  // A board that is never found: exit 2, one line, nothing written
  const auto bad = colibri::testing::run_colibri("vision calibrate-camera " + (dir / "wall.png").string() + " --board 9x6 --square 0.02 --out " +
                                                     (dir / "q.yaml").string(),
                                                 dir.path());
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("found in 0 of 1 images, need 5; not found in: "), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "q.yaml"));
  const auto board = colibri::testing::run_colibri("vision calibrate-camera " + (dir / "wall.png").string() + " --board 9by6 --square 0.02 --out " +
                                                       (dir / "q.yaml").string(),
                                                   dir.path());
  EXPECT_EQ(board.status, 2);
  EXPECT_NE(board.err.find("--board: expected COLSxROWS of inner corners, like 9x6, got \"9by6\""), std::string::npos) << board.err;
}

}  // namespace
}  // namespace colibri::vision
