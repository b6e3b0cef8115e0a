// Yaw wrapping and rotations: invariants over many seeded random cases.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "colibri/core/angles.hpp"
#include "colibri/core/camera_geometry.hpp"

namespace colibri {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Angles, WrapLiesInHalfOpenIntervalAndKeepsTheAngle) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> d(-50.0, 50.0);
  for (int i = 0; i < 100000; ++i) {
    const double a = d(rng);
    const double w = wrap_angle(a);
    ASSERT_GT(w, -kPi);
    ASSERT_LE(w, kPi);
    const double turns = (a - w) / (2.0 * kPi);
    ASSERT_NEAR(turns, std::round(turns), 1e-9);
  }
  EXPECT_DOUBLE_EQ(wrap_angle(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(-kPi), kPi);
  EXPECT_NEAR(wrap_angle(3.0 * kPi / 2.0), -kPi / 2.0, 1e-15);
  EXPECT_DOUBLE_EQ(wrap_angle(0.25), 0.25);
}

TEST(Angles, PositivePitchTiltsThrustForwardAndPositiveRollToTheRight) {
  const Vec3 up(0, 0, 1);
  const Vec3 t_pitch = rotation_w_b(0.0, 0.2, 0.0) * up;
  EXPECT_GT(t_pitch(0), 0.19);  // forward (+x)
  const Vec3 t_roll = rotation_w_b(0.2, 0.0, 0.0) * up;
  EXPECT_LT(t_roll(1), -0.19);  // right (-y)
  const Vec3 fwd = rotation_w_b(0.0, 0.0, kPi / 2.0) * Vec3(1, 0, 0);
  EXPECT_NEAR(fwd(1), 1.0, 1e-15);  // yaw counter-clockwise turns x_b towards +y_w
}

TEST(Angles, RotationsAreOrthonormal) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> d(-3.0, 3.0);
  for (int i = 0; i < 1000; ++i) {
    const Mat3 r = rotation_w_b(d(rng), d(rng), d(rng));
    ASSERT_LT((r * r.transpose() - Mat3::Identity()).norm(), 1e-12);
    ASSERT_NEAR(r.determinant(), 1.0, 1e-12);
  }
}

TEST(CameraGeometry, DefaultCameraLooksForwardAndTheMarkFacesItsYaw) {
  CameraParams c;
  const Mat3 r = rotation_b_c(c);
  EXPECT_NEAR((r * Vec3(0, 0, 1) - Vec3(1, 0, 0)).norm(), 0.0, 1e-15);   // optical axis along x_b
  EXPECT_NEAR((r * Vec3(1, 0, 0) - Vec3(0, -1, 0)).norm(), 0.0, 1e-15);  // image right is -y_b
  EXPECT_NEAR((r * Vec3(0, 1, 0) - Vec3(0, 0, -1)).norm(), 0.0, 1e-15);  // image down is -z_b
  MarkerParams m;
  m.yaw_w = kPi;
  const Mat3 rm = rotation_w_m(m);
  EXPECT_NEAR((rm.col(2) - Vec3(-1, 0, 0)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((rm.col(0) - Vec3(0, -1, 0)).norm(), 0.0, 1e-15);
  EXPECT_NEAR(rm.determinant(), 1.0, 1e-15);
}

}  // namespace
}  // namespace colibri
