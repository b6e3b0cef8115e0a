// The plants: the linear plant is eq. (3) exactly, delays are exact, the ardrone plant obeys the
// firmware limits and lags.
#include <gtest/gtest.h>

#include <cmath>

#include "colibri/core/model.hpp"
#include "colibri/core/error.hpp"
#include "colibri/sim/plant.hpp"

namespace colibri::sim {
namespace {

double first_order_v(double a, double b, double u, double t) { return a * u / b * (1.0 - std::exp(-b * t)); }
double first_order_d(double a, double b, double u, double t) {
  return a * u / b * (t - (1.0 - std::exp(-b * t)) / b);
}

TEST(LinearPlant, DelayedStepMatchesClosedFormForAnyDelay) {
  // GIVEN delays that are, and are not, multiples of the 5 ms step
  ModelParams m = *default_params().model;
  m.delay_s = Vec4(0.0123, 0.05, 0.0, 0.2871);
  const double dt = 0.005;
  auto plant = make_linear_plant(m, dt);
  plant->reset(TruthState{});
  const Vec4 u(0.5, -0.3, 0.4, 0.6);
  // WHEN a step command is issued at t = 0 and held for 4 s (yaw turns, so compare z and yaw,
  // whose axes are independent of the heading, and the speed along the body axes below)
  const int n = 800;
  for (int i = 0; i < n; ++i) plant->step(u, Vec2::Zero());
  const double t = n * dt;
  const auto s = plant->truth().s;
  const auto& k = m.K;
  // THEN each axis is its first-order solution started at its delay
  EXPECT_NEAR(s(kZDot), first_order_v(k(4), k(5), u(2), t - m.delay_s(2)), 1e-9);
  EXPECT_NEAR(s(kZ), first_order_d(k(4), k(5), u(2), t - m.delay_s(2)), 1e-9);
  EXPECT_NEAR(s(kPsiDot), first_order_v(k(6), k(7), u(3), t - m.delay_s(3)), 1e-9);
  EXPECT_NEAR(s(kPsi), wrap_angle(first_order_d(k(6), k(7), u(3), t - m.delay_s(3))), 1e-9);
}

TEST(LinearPlant, NothingMovesBeforeTheDelay) {
  ModelParams m = *default_params().model;
  m.delay_s = Vec4::Constant(0.1);
  auto plant = make_linear_plant(m, 0.005);
  plant->reset(TruthState{});
  for (int i = 0; i < 20; ++i) plant->step(Vec4::Ones(), Vec2::Zero());
  EXPECT_EQ(plant->truth().s.norm(), 0.0);
  plant->step(Vec4::Ones(), Vec2::Zero());
  EXPECT_GT(plant->truth().s.norm(), 0.0);
}

TEST(LinearPlant, HorizontalStepAtZeroYawMatchesClosedForm) {
  ModelParams m = *default_params().model;
  m.delay_s = Vec4(0.0377, 0.0011, 0.0, 0.0);
  auto plant = make_linear_plant(m, 0.005);
  plant->reset(TruthState{});
  const Vec4 u(0.7, -0.2, 0.0, 0.0);
  for (int i = 0; i < 2000; ++i) plant->step(u, Vec2::Zero());
  const auto s = plant->truth().s;
  const auto& k = m.K;
  EXPECT_NEAR(s(kXDot), first_order_v(k(0), k(1), u(0), 10.0 - m.delay_s(0)), 1e-9);
  EXPECT_NEAR(s(kX), first_order_d(k(0), k(1), u(0), 10.0 - m.delay_s(0)), 1e-9);
  EXPECT_NEAR(s(kYDot), first_order_v(k(2), k(3), u(1), 10.0 - m.delay_s(1)), 1e-9);
  EXPECT_NEAR(s(kY), first_order_d(k(2), k(3), u(1), 10.0 - m.delay_s(1)), 1e-9);
}

TEST(ArdronePlant, FullForwardCommandTiltsToTheLimitAfterTheTransportDelay) {
  const auto p = default_params();
  const auto& a = p.sim->ardrone;
  auto plant = make_ardrone_plant(a, 0.005);
  TruthState s0;
  s0.s(kZ) = 1.0;
  plant->reset(s0);
  // Nothing happens during the 60 ms transport delay.
  for (int i = 0; i < 12; ++i) plant->step(Vec4(1, 0, 0, 0), Vec2::Zero());
  EXPECT_EQ(plant->truth().pitch, 0.0);
  for (int i = 0; i < 400; ++i) plant->step(Vec4(1, 0, 0, 0), Vec2::Zero());
  const auto t = plant->truth();
  EXPECT_NEAR(t.pitch, a.euler_angle_max, 1e-4);  // settled to e^(-zeta wn t) ~ 1e-4
  EXPECT_GT(t.s(kXDot), 1.0);  // accelerating forward
  EXPECT_NEAR(t.s(kYDot), 0.0, 1e-12);
  // Terminal speed where g tan(12 deg) balances the drag: about 3.2 m/s.
  for (int i = 0; i < 8000; ++i) plant->step(Vec4(1, 0, 0, 0), Vec2::Zero());
  const double v = plant->truth().s(kXDot);
  EXPECT_NEAR(a.drag_linear * v + a.drag_quadratic * v * v, 9.81 * std::tan(a.euler_angle_max), 1e-6);
}

TEST(ArdronePlant, ClimbAndYawRatesReachTheFirmwareLimits) {
  const auto p = default_params();
  const auto& a = p.sim->ardrone;
  auto plant = make_ardrone_plant(a, 0.005);
  TruthState s0;
  s0.s(kZ) = 0.5;
  plant->reset(s0);
  for (int i = 0; i < 600; ++i) plant->step(Vec4(0, 0, 1, 1), Vec2::Zero());  // 3 s
  const auto t = plant->truth();
  EXPECT_NEAR(t.s(kZDot), a.control_vz_max, 1e-3);
  EXPECT_NEAR(t.s(kPsiDot), a.control_yaw, 1e-2);
  // Left command: banks right side up (negative roll) and accelerates along +y.
  plant->reset(s0);
  for (int i = 0; i < 200; ++i) plant->step(Vec4(0, 1, 0, 0), Vec2::Zero());
  EXPECT_LT(plant->truth().roll, -0.15);
  EXPECT_GT(plant->truth().s(kYDot), 0.5);
}

TEST(ArdronePlant, StopsClimbingAtTheAltitudeLimitAndStaysAboveTheGround) {
  const auto p = default_params();
  auto plant = make_ardrone_plant(p.sim->ardrone, 0.005);
  TruthState s0;
  s0.s(kZ) = 2.5;
  plant->reset(s0);
  for (int i = 0; i < 4000; ++i) plant->step(Vec4(0, 0, 1, 0), Vec2::Zero());
  EXPECT_LT(plant->truth().s(kZ), p.sim->ardrone.altitude_max + 0.3);
  for (int i = 0; i < 4000; ++i) plant->step(Vec4(0, 0, -1, 0), Vec2::Zero());
  EXPECT_GE(plant->truth().s(kZ), 0.0);
  EXPECT_NEAR(plant->truth().s(kZ), 0.0, 1e-12);
}

TEST(Plant, UnknownPlantNameIsAnInputError) { EXPECT_THROW(parse_plant("quadcopter"), InputError); }

}  // namespace
}  // namespace colibri::sim
