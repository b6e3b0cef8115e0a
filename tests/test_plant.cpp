// The plants: the linear plant is eq. (3) exactly, delays are exact, the ardrone plant obeys the
// firmware limits and lags.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "colibri/core/angles.hpp"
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
  auto plant = make_linear_plant(m, dt, default_sim_params().ardrone);
  plant->reset(TruthState{});
  const Vec4 u(0.5, -0.3, 0.4, 0.6);
  // WHEN a step command is issued at t = 0 and held for 4 s (yaw turns, so compare z and yaw,
  // whose axes are independent of the heading, and the speed along the body axes below)
  const int n = 800;
  for (int i = 0; i < n; ++i) plant->step(u, Hover{}, Vec2::Zero());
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
  auto plant = make_linear_plant(m, 0.005, default_sim_params().ardrone);
  plant->reset(TruthState{});
  for (int i = 0; i < 20; ++i) plant->step(Vec4::Ones(), Hover{}, Vec2::Zero());
  EXPECT_EQ(plant->truth().s.norm(), 0.0);
  plant->step(Vec4::Ones(), Hover{}, Vec2::Zero());
  EXPECT_GT(plant->truth().s.norm(), 0.0);
}

TEST(LinearPlant, HorizontalStepAtZeroYawMatchesClosedForm) {
  ModelParams m = *default_params().model;
  m.delay_s = Vec4(0.0377, 0.0011, 0.0, 0.0);
  auto plant = make_linear_plant(m, 0.005, default_sim_params().ardrone);
  plant->reset(TruthState{});
  const Vec4 u(0.7, -0.2, 0.0, 0.0);
  for (int i = 0; i < 2000; ++i) plant->step(u, Hover{}, Vec2::Zero());
  const auto s = plant->truth().s;
  const auto& k = m.K;
  EXPECT_NEAR(s(kXDot), first_order_v(k(0), k(1), u(0), 10.0 - m.delay_s(0)), 1e-9);
  EXPECT_NEAR(s(kX), first_order_d(k(0), k(1), u(0), 10.0 - m.delay_s(0)), 1e-9);
  EXPECT_NEAR(s(kYDot), first_order_v(k(2), k(3), u(1), 10.0 - m.delay_s(1)), 1e-9);
  EXPECT_NEAR(s(kY), first_order_d(k(2), k(3), u(1), 10.0 - m.delay_s(1)), 1e-9);
}

TEST(ArdronePlant, FullForwardCommandTiltsToTheLimitAfterTheTransportDelay) {
  const ArdronePlantParams a = default_sim_params().ardrone;
  auto plant = make_ardrone_plant(a, 0.005);
  TruthState s0;
  s0.s(kZ) = 1.0;
  plant->reset(s0);
  // Nothing happens during the 60 ms transport delay.
  for (int i = 0; i < 12; ++i) plant->step(Vec4(1, 0, 0, 0), Hover{}, Vec2::Zero());
  EXPECT_EQ(plant->truth().pitch, 0.0);
  for (int i = 0; i < 400; ++i) plant->step(Vec4(1, 0, 0, 0), Hover{}, Vec2::Zero());
  const auto t = plant->truth();
  EXPECT_NEAR(t.pitch, a.euler_angle_max, 1e-4);  // settled to e^(-zeta wn t) ~ 1e-4
  EXPECT_GT(t.s(kXDot), 1.0);  // accelerating forward
  EXPECT_NEAR(t.s(kYDot), 0.0, 1e-12);
  // Terminal speed where g tan(12 deg) balances the drag: about 3.2 m/s.
  for (int i = 0; i < 8000; ++i) plant->step(Vec4(1, 0, 0, 0), Hover{}, Vec2::Zero());
  const double v = plant->truth().s(kXDot);
  EXPECT_NEAR(a.drag_linear * v + a.drag_quadratic * v * v, 9.81 * std::tan(a.euler_angle_max), 1e-6);
}

TEST(ArdronePlant, ClimbAndYawRatesReachTheFirmwareLimits) {
  const ArdronePlantParams a = default_sim_params().ardrone;
  auto plant = make_ardrone_plant(a, 0.005);
  TruthState s0;
  s0.s(kZ) = 0.5;
  plant->reset(s0);
  for (int i = 0; i < 400; ++i) plant->step(Vec4(0, 0, 1, 1), Hover{}, Vec2::Zero());  // 2 s, under the ceiling
  EXPECT_NEAR(plant->truth().s(kZDot), a.control_vz_max, 1e-3);
  for (int i = 0; i < 400; ++i) plant->step(Vec4(0, 0, 0, 1), Hover{}, Vec2::Zero());
  EXPECT_NEAR(plant->truth().s(kPsiDot), a.control_yaw, 1e-2);
  // Left command: banks right side up (negative roll) and accelerates along +y.
  plant->reset(s0);
  for (int i = 0; i < 200; ++i) plant->step(Vec4(0, 1, 0, 0), Hover{}, Vec2::Zero());
  EXPECT_LT(plant->truth().roll, -0.15);
  EXPECT_GT(plant->truth().s(kYDot), 0.5);
}

TEST(ArdronePlant, ItsVerticalAndYawLoopsAreModel3WithTheConstantsItNames) {
  // GIVEN the default drone and the K5..K8 and delays it names for identification to find
  const ArdronePlantParams a = default_sim_params().ardrone;
  const ExactVerticalYaw k = exact_vertical_yaw(a);
  EXPECT_NEAR(k.k5, 0.92 / 0.25, 1e-12);  // the paper preset's vz_max over its time constant
  EXPECT_NEAR(k.k8, 1.0 / 0.52, 1e-12);
  auto plant = make_ardrone_plant(a, 0.005);
  TruthState s0;
  s0.s(kZ) = 1.0;
  plant->reset(s0);
  // WHEN it climbs and turns at half command for 1.5 s
  const double u = 0.5, dt = 0.005;
  for (int i = 1; i <= 300; ++i) {
    plant->step(Vec4(0, 0, u, u), Hover{}, Vec2::Zero());
    const double t = i * dt;
    // THEN its vertical speed and yaw rate are eq. (2)'s with those constants, after those delays
    EXPECT_NEAR(plant->truth().s(kZDot), t > k.delay_z_s ? first_order_v(k.k5, k.k6, u, t - k.delay_z_s) : 0.0, 2e-3) << t;
    EXPECT_NEAR(plant->truth().s(kPsiDot), t > k.delay_yaw_s ? first_order_v(k.k7, k.k8, u, t - k.delay_yaw_s) : 0.0, 2e-3) << t;
  }
}

TEST(ArdronePlant, StopsClimbingAtTheAltitudeLimitAndStaysAboveTheGround) {
  const SimParams s = default_sim_params();
  auto plant = make_ardrone_plant(s.ardrone, 0.005);
  TruthState s0;
  s0.s(kZ) = 2.5;
  plant->reset(s0);
  for (int i = 0; i < 4000; ++i) plant->step(Vec4(0, 0, 1, 0), Hover{}, Vec2::Zero());
  EXPECT_LT(plant->truth().s(kZ), s.ardrone.altitude_max + 0.3);
  for (int i = 0; i < 4000; ++i) plant->step(Vec4(0, 0, -1, 0), Hover{}, Vec2::Zero());
  EXPECT_GE(plant->truth().s(kZ), 0.0);
  EXPECT_NEAR(plant->truth().s(kZ), 0.0, 1e-12);
}

// Carried sideways at `v0` (m/s, world y, yaw 0) when the hover flag is issued: where the brake
// stops the drone (under 1 cm/s or reversed; m from where the flag was issued), when (s), and how
// far it comes back (m).
struct Brake {
  double stop_m = 0.0, stop_s = 0.0, back_m = 0.0;
};
Brake brake_from(Plant& plant, double v0, const Vec2& bias_b) {
  TruthState s0;
  s0.s(kZ) = 1.0;
  s0.s(kYDot) = v0;
  plant.reset(s0);
  Brake b;
  double far = 0.0;
  for (int i = 1; i <= 2000; ++i) {  // 10 s
    plant.step(Vec4::Zero(), Hover{true, bias_b}, Vec2::Zero());
    const double y = plant.truth().s(kY), vy = plant.truth().s(kYDot);
    if (b.stop_s == 0.0 && vy <= 0.01) b.stop_m = y, b.stop_s = 0.005 * i;
    far = std::max(far, y);
  }
  b.back_m = far - plant.truth().s(kY);
  EXPECT_NEAR(plant.truth().s(kYDot), 0.0, 1e-3);
  return b;
}

// The default ardrone plant at s0, lifted to z (m).
std::unique_ptr<Plant> default_ardrone_at(TruthState s0, double z) {
  auto plant = make_ardrone_plant(default_sim_params().ardrone, 0.005);
  s0.s(kZ) = z;
  plant->reset(s0);
  return plant;
}

TEST(ArdronePlant, HoverBrakesAsTheRealDroneDid) {
  // A real AR.Drone 2.0 carried at 1.19 m/s in its firmware hover (flights/expData10_29_25,
  // OptiTrack, 3.8-4.5 s after take-off) stopped 0.52 m on, 0.7 s later, and came 0.05 m back.
  // At the indoor 12 deg limit the brake saturates and stops 0.1-0.15 s later.
  const SimParams s = default_sim_params();
  auto plant = make_ardrone_plant(s.ardrone, 0.005);
  const Brake b = brake_from(*plant, 1.19, Vec2::Zero());
  EXPECT_NEAR(b.stop_m, 0.52, 0.1);
  EXPECT_NEAR(b.stop_s, 0.75, 0.1);
  EXPECT_LT(b.back_m, 0.1);
  // From the circle's 0.8 m/s, within the 0.5 m the failsafes are held to.
  EXPECT_LT(brake_from(*plant, 0.8, Vec2::Zero()).stop_m, 0.5);
}

TEST(ArdronePlant, HoverDriftsByTheNavdataBias) {
  // The hold keeps its own estimate still: the truth moves at the bias's opposite, the drift of a
  // real hover.
  TruthState s0;
  s0.s(kPsi) = 0.5;
  auto plant = default_ardrone_at(s0, 1.0);
  const Vec2 bias_b(0.01, -0.02);
  for (int i = 0; i < 2000; ++i) plant->step(Vec4(0.0, 0.0, 0.0, 0.7), Hover{true, bias_b}, Vec2::Zero());
  const auto t = plant->truth();
  const Vec2 v_b = rotate_yaw<double>(-t.s(kPsi), Vec2(t.s.segment<2>(kXDot)));
  EXPECT_NEAR(v_b(0), -bias_b(0), 1e-4);
  EXPECT_NEAR(v_b(1), -bias_b(1), 1e-4);
  EXPECT_NEAR(t.s(kPsi), 0.5, 1e-12);  // the yaw command is not flown in a hover
  EXPECT_NEAR(t.s(kZ), 1.0, 1e-12);
}

TEST(ArdronePlant, HoverFlagTakesTheTransportDelay) {
  const SimParams s = default_sim_params();
  TruthState s0;
  s0.s(kXDot) = 0.8;
  auto plant = default_ardrone_at(s0, 2.0);
  // 12 steps of 5 ms are the 60 ms transport delay: until then the drone coasts level.
  for (int i = 0; i < 12; ++i) plant->step(Vec4::Zero(), Hover{true, Vec2::Zero()}, Vec2::Zero());
  EXPECT_EQ(plant->truth().pitch, 0.0);
  plant->step(Vec4::Zero(), Hover{true, Vec2::Zero()}, Vec2::Zero());
  EXPECT_LT(plant->truth().pitch, 0.0);  // nose up: braking
  // The climb command still flies in a hover: the firmware's landing descends while it holds.
  for (int i = 0; i < 600; ++i) plant->step(Vec4(0.0, 0.0, -0.6, 0.0), Hover{true, Vec2::Zero()}, Vec2::Zero());
  EXPECT_NEAR(plant->truth().s(kZDot), -0.6 * s.ardrone.control_vz_max, 1e-3);
  EXPECT_NEAR(plant->truth().s(kXDot), 0.0, 0.01);
}

TEST(ArdronePlant, HoverHoldsItsPointInAWind) {
  // The hold's position term takes the tilt a steady wind needs: the drone stops and stays.
  auto plant = default_ardrone_at(TruthState{}, 1.0);
  const Vec2 wind(0.3, -0.25);
  double far = 0.0;
  for (int i = 0; i < 6000; ++i) {  // 30 s
    plant->step(Vec4::Zero(), Hover{true, Vec2::Zero()}, wind);
    far = std::max(far, plant->truth().s.head<2>().norm());
  }
  EXPECT_LT(far, 0.15);
  EXPECT_LT(plant->truth().s.segment<2>(kXDot).norm(), 1e-3);
  // Without the hover the same wind carries it off.
  plant = default_ardrone_at(TruthState{}, 1.0);
  for (int i = 0; i < 6000; ++i) plant->step(Vec4::Zero(), Hover{}, wind);
  EXPECT_GT(plant->truth().s.head<2>().norm(), 5.0);
}

TEST(LinearPlant, HoverBrakesThroughTheModelsGains) {
  const auto p = default_params();
  ModelParams m = *p.model;
  m.delay_s = Vec4::Constant(0.05);
  auto plant = make_linear_plant(m, 0.005, default_sim_params().ardrone);
  const Brake b = brake_from(*plant, 0.8, Vec2::Zero());
  EXPECT_LT(b.stop_m, 0.5);
  EXPECT_GT(b.stop_m, 0.8 * 0.05);  // it coasts over the delay first
}

TEST(Plant, UnknownPlantNameIsAnInputError) { EXPECT_THROW(parse_plant("quadcopter"), InputError); }

}  // namespace
}  // namespace colibri::sim
