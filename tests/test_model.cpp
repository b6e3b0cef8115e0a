// Model (3) against its closed-form solution, and the property that separates (3) from plain (2).
#include <gtest/gtest.h>

#include <cmath>

#include "colibri/core/model.hpp"
#include "colibri/core/types.hpp"

namespace colibri {
namespace {

ModelGains<double> paper_k() {
  ModelGains<double> k;
  k << 4.72, 0.28, 6.23, 0.53, 2.65, 2.58, 2.38, 1.52;
  return k;
}

// First-order axis v' = a u - b v from v0: velocity and displacement after t.
struct Axis1 {
  double v, d;
};
Axis1 first_order(double a, double b, double u, double v0, double t) {
  const double vinf = a * u / b;
  const double e = std::exp(-b * t);
  return {vinf + (v0 - vinf) * e, vinf * t + (v0 - vinf) * (1.0 - e) / b};
}

TEST(Model, StepResponseMatchesClosedFormAtConstantYaw) {
  // GIVEN a drone at a fixed heading of 0.7 rad with some initial velocity, no yaw command
  const auto k = paper_k();
  const double psi0 = 0.7, dt = 0.005;
  State8<double> s;
  s << 0.3, -0.2, 1.0, psi0, 0.0, 0.0, 0.1, 0.0;
  const Vec2 v0_b(0.2, -0.1);
  s.segment<2>(4) = rotate_yaw<double>(psi0, v0_b);
  const State8<double> s0 = s;
  const Input4<double> u(0.6, -0.4, 0.5, 0.0);
  // WHEN eq. (3) is integrated for 10 s
  const int n = 2000;
  for (int i = 0; i < n; ++i) s = model_step<double>(s, u, k, dt);
  const double t = n * dt;
  // THEN each body axis follows its first-order closed form, rotated by the heading
  const Axis1 ax = first_order(k(0), k(1), u(0), v0_b(0), t);
  const Axis1 ay = first_order(k(2), k(3), u(1), v0_b(1), t);
  const Axis1 az = first_order(k(4), k(5), u(2), s0(6), t);
  const Vec2 v_w = rotate_yaw<double>(psi0, Vec2(ax.v, ay.v));
  const Vec2 d_w = rotate_yaw<double>(psi0, Vec2(ax.d, ay.d));
  EXPECT_NEAR(s(kXDot), v_w(0), 1e-9);
  EXPECT_NEAR(s(kYDot), v_w(1), 1e-9);
  EXPECT_NEAR(s(kZDot), az.v, 1e-9);
  EXPECT_NEAR(s(kX), s0(kX) + d_w(0), 1e-9);
  EXPECT_NEAR(s(kY), s0(kY) + d_w(1), 1e-9);
  EXPECT_NEAR(s(kZ), s0(kZ) + az.d, 1e-9);
  EXPECT_NEAR(s(kPsi), psi0, 1e-12);
}

TEST(Model, YawStepMatchesClosedForm) {
  const auto k = paper_k();
  State8<double> s = State8<double>::Zero();
  s(kPsiDot) = -0.3;
  const Input4<double> u(0.0, 0.0, 0.0, 0.8);
  for (int i = 0; i < 1000; ++i) s = model_step<double>(s, u, k, 0.005);
  const Axis1 a = first_order(k(6), k(7), u(3), -0.3, 5.0);
  EXPECT_NEAR(s(kPsiDot), a.v, 1e-9);
  EXPECT_NEAR(s(kPsi), a.d, 1e-9);
}

TEST(Model, WorldVelocityPersistsWhileTheBodyYaws) {
  // Eq. (3): with equal drag on both axes and no thrust, the world-frame velocity decays along a
  // fixed direction however the body turns; plain (2) would turn the velocity with the body.
  ModelGains<double> k = paper_k();
  k(3) = k(1);
  State8<double> s = State8<double>::Zero();
  s(kXDot) = 1.0;
  s(kPsiDot) = 1.0;
  const Input4<double> u(0.0, 0.0, 0.0, k(7) / k(6));  // holds the yaw rate at 1 rad/s
  for (int i = 0; i < 400; ++i) s = model_step<double>(s, u, k, 0.005);
  EXPECT_NEAR(s(kPsiDot), 1.0, 1e-12);
  EXPECT_NEAR(s(kPsi), 2.0, 1e-9);
  EXPECT_NEAR(s(kXDot), std::exp(-k(1) * 2.0), 1e-9);
  EXPECT_NEAR(s(kYDot), 0.0, 1e-9);
}

TEST(Model, DiscreteStepAgreesWithTheContinuousModelWhileYawing) {
  // The exact-per-axis step with the mid-step heading against a fine Runge-Kutta integration of
  // the derivative of eq. (3), for a flight that turns while it moves with unequal drags.
  const auto k = paper_k();
  State8<double> a, b;
  a << 0, 0, 1, 0.3, 0.8, -0.4, 0, 0.5;
  b = a;
  const Input4<double> u(0.5, 0.3, -0.2, 0.4);
  for (int i = 0; i < 1000; ++i) a = model_step<double>(a, u, k, 0.005);
  for (int i = 0; i < 50000; ++i)
    b = rk4_step<double>([&](const State8<double>& x) { return model_derivative<double>(x, u, k); }, b, 1e-4);
  EXPECT_LT((a - b).norm(), 1e-4);
  EXPECT_GT(std::abs(b(kPsi) - 0.3), 1.0);  // it did turn
}

TEST(Model, WindActsThroughTheDrag) {
  // In steady wind with no command the drone drifts at the wind's velocity.
  const auto k = paper_k();
  State8<double> s = State8<double>::Zero();
  const Eigen::Vector2d wind(0.4, -0.2);
  for (int i = 0; i < 20000; ++i) s = model_step<double>(s, Input4<double>::Zero(), k, 0.005, wind);
  EXPECT_NEAR(s(kXDot), 0.4, 1e-6);
  EXPECT_NEAR(s(kYDot), -0.2, 1e-6);
}

}  // namespace
}  // namespace colibri
