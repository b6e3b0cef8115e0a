// The inverse-dynamics controller of eq. (12) (corrected) and its delay compensation.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "colibri/control/controller.hpp"
#include "colibri/core/model.hpp"

namespace colibri::control {
namespace {

ControllerParams gains() { return *default_params().controller; }
ModelGains<double> k() { return default_params().model->K; }

TEST(Controller, ClosedLoopIsTheCorrectedSecondOrderErrorDynamics) {
  // GIVEN the exact model (3), no delay, an initial error of 0.4 m in x and a hover reference
  const ControllerParams c = gains();
  Vec8 x = Vec8::Zero();
  x(kX) = -0.4;
  x(kZ) = 1.0;
  Reference r;
  r.x = Vec4(0, 0, 1, 0);
  // WHEN the loop runs at 1 kHz for 3 s
  const double dt = 1e-3;
  for (int i = 0; i < 3000; ++i) x = model_step<double>(x, inverse_dynamics(x, r, c, k()).u, k(), dt);
  // THEN the error follows e'' + kd e' + kp e = 0 (eq. (13) corrected: kd damps, kp stiffens)
  const double kp = c.kp(0), kd = c.kd(0);
  const double zeta = kd / (2 * std::sqrt(kp)), wn = std::sqrt(kp);
  ASSERT_LT(zeta, 1.0);
  const double wd = wn * std::sqrt(1 - zeta * zeta), t = 3.0;
  const double e = 0.4 * std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta * wn / wd * std::sin(wd * t));
  EXPECT_NEAR(-x(kX), e, 2e-3 * 0.4);
  EXPECT_NEAR(x(kY), 0.0, 1e-12);
}

TEST(Controller, CancelsTheDragWithTheMeasuredBodyVelocity) {
  // GIVEN a drone heading +90 degrees flying 1 m/s along +y (forward in its body frame), exactly on
  // a reference that moves the same way
  Vec8 x = Vec8::Zero();
  x(kPsi) = std::numbers::pi / 2;
  x(kYDot) = 1.0;
  Reference r;
  r.x = x.head<4>();
  r.xd = x.tail<4>();
  // WHEN the law is evaluated
  const ControlOutput o = inverse_dynamics(x, r, gains(), k());
  // THEN it holds the speed against the forward drag: u_vx = K2 vx_b / K1, nothing sideways
  EXPECT_NEAR(o.u(0), k()(1) * 1.0 / k()(0), 1e-12);
  EXPECT_NEAR(o.u(1), 0.0, 1e-12);
  EXPECT_NEAR(o.u(2), 0.0, 1e-12);
}

TEST(Controller, WrapsTheYawErrorAndSaturates) {
  Vec8 x = Vec8::Zero();
  x(kPsi) = -3.1;
  Reference r;
  r.x(3) = 3.1;  // 0.083 rad clockwise of the heading, not 6.2 rad anticlockwise
  ControlOutput o = inverse_dynamics(x, r, gains(), k());
  EXPECT_LT(o.u(3), 0.0);
  EXPECT_GT(o.u(3), -0.2);
  // A 10 m error saturates, and says so, per axis.
  r.x(0) = 10.0;
  o = inverse_dynamics(x, r, gains(), k());
  EXPECT_TRUE(o.saturated[0]);
  EXPECT_FALSE(o.saturated[2]);
  EXPECT_LE(std::abs(o.u(0)), 1.0);
  EXPECT_LE(std::abs(o.u(1)), 1.0);
  // A non-finite estimate gives zero commands, not full scale.
  x(kX) = std::nan("");
  o = inverse_dynamics(x, r, gains(), k());
  EXPECT_EQ(o.u(0), 0.0);
}

TEST(Controller, CancelsTheDisturbanceSoThatTheModelAccelerationIsTheDemand) {
  // GIVEN a drone heading 0.7 rad, moving and climbing, pushed by a disturbance acceleration in
  // the world frame, and a reference it is off
  Vec8 x;
  x << 0.2, -0.1, 1.1, 0.7, 0.3, -0.2, 0.1, 0.05;
  Reference r;
  r.x = Vec4(0.25, -0.05, 1.15, 0.72);
  r.xd = Vec4(0.35, -0.15, 0.0, 0.0);
  r.xdd = Vec4(0.1, 0.2, 0.0, 0.0);
  const Vec3 d_w(0.3, -0.4, 0.2);  // m/s^2
  // WHEN the law cancels it
  const ControllerParams c = gains();
  const ControlOutput o = inverse_dynamics(x, r, c, k(), d_w);
  ASSERT_FALSE(o.saturated[0] || o.saturated[1] || o.saturated[2]);
  // THEN model (3) with the disturbance as its inputs (the filter's and the predictor's
  // disturbance_input) accelerates as eq. (12)'s demand nu asks, in the world frame
  const DisturbanceInput in = disturbance_input(x(kPsi), d_w.head<2>(), d_w(2), k());
  Vec4 u = o.u;
  u(2) += in.u_z;
  const Vec8 xd = model_derivative<double>(x, u, k(), in.wind_w);
  Vec4 e = r.x - x.head<4>();
  const Vec4 nu = r.xdd + c.kp.cwiseProduct(e) + c.kd.cwiseProduct(r.xd - x.tail<4>());
  for (int a = 0; a < 4; ++a) EXPECT_NEAR(xd(4 + a), nu(a), 1e-12) << "axis " << a;
  // and without the cancellation the disturbance is left over: the plain law's acceleration is nu + d
  const ControlOutput plain = inverse_dynamics(x, r, c, k());
  Vec4 up = plain.u;
  up(2) += in.u_z;
  const Vec8 xp = model_derivative<double>(x, up, k(), in.wind_w);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(xp(4 + a), nu(a) + d_w(a), 1e-12) << "axis " << a;
}

TEST(CommandHistory, DelayedLooksUpEachAxisAtItsOwnDelay) {
  CommandHistory h;
  h.push(0.0, Vec4(0.1, 0.1, 0.1, 0.1));
  h.push(1.0, Vec4(0.2, 0.2, 0.2, 0.2));
  h.push(2.0, Vec4(0.3, 0.3, 0.3, 0.3));
  const Vec4 u = h.delayed(2.05, Vec4(0.0, 0.1, 1.1, 3.0));
  EXPECT_EQ(u, Vec4(0.3, 0.2, 0.1, 0.0));
  h.trim(2.05, 0.5);
  EXPECT_EQ(h.at(1.6)(0), 0.2);  // still in force at 1.6
}

TEST(CommandHistory, AReaderGivesWhatDelayedGivesAtEachStep) {
  // GIVEN 300 commands 1/128 s apart, each axis its own values; times, delays and steps are
  // binary fractions, so that many lookups land exactly on a command's time
  CommandHistory h;
  for (int k = 0; k < 300; ++k) h.push(k / 128.0, Vec4(k, 1000 + k, 2000 + k, 3000 + k));
  const Vec4 delay(0.25, 0.25, 0.0625, 0.0);
  // WHEN a reader steps 1/64 s at a time from before the first command to past the last
  CommandHistory::Reader r(h, delay);
  int exact = 0;
  for (double t = -0.125; t < 2.75; t += 1.0 / 64.0) {
    // THEN each step is the search's answer (a command sent at t - delay is in force at t)
    EXPECT_EQ(r.delayed(t), h.delayed(t, delay)) << "t = " << t;
    exact += t >= 0.25 && t < 2.5;
  }
  EXPECT_GT(exact, 100);
  // and a reader that starts late searches its first lookup
  CommandHistory::Reader late(h, delay);
  EXPECT_EQ(late.delayed(1.25), Vec4(128, 1128, 2152, 3160));  // sent at 1, 1, 1.1875, 1.25
  // and one of z and yaw alone reads those and 0 for the others
  CommandHistory::Reader vertical(h, delay, {false, false, true, true});
  EXPECT_EQ(vertical.delayed(1.25), Vec4(0, 0, 2152, 3160));
  EXPECT_EQ(vertical.delayed(1.5), Vec4(0, 0, h.delayed(1.5, delay)(2), h.delayed(1.5, delay)(3)));
}

TEST(CommandHistory, ACommandStampedBeforeTheNewestReplacesIt) {
  CommandHistory h;
  h.push(1.0, Vec4::Constant(0.1));
  h.push(2.0, Vec4::Constant(0.2));
  h.push(1.9, Vec4::Constant(0.3));  // a clock stepped back: the times still only increase
  EXPECT_EQ(h.at(1.95), Vec4::Constant(0.1));
  EXPECT_EQ(h.at(2.0), Vec4::Constant(0.3));
}

TEST(CommandHistory, BetweenGivesTheChangesInsideAStepAndNotThoseAtItsEnds) {
  CommandHistory h;
  for (int i = 0; i <= 4; ++i) h.push(0.1 * i, Vec4::Constant(i));
  // A step from 0.1 to 0.35: the command of 0.1 is in force at its start, 0.2 and 0.3 change
  // inside it.
  auto inside = h.between(0.1, 0.35);
  ASSERT_EQ(inside.size(), 2u);
  EXPECT_EQ(inside[0].u, Vec4::Constant(2));
  EXPECT_EQ(inside[1].t, 0.1 * 3);
  // An end that lands on a command by the rounding of a subtraction (0.3 - 1e-12) leaves it to the
  // next step, which starts with it in force.
  inside = h.between(0.15, 0.3 - 1e-12);
  ASSERT_EQ(inside.size(), 1u);
  EXPECT_EQ(inside[0].u, Vec4::Constant(2));
  EXPECT_TRUE(h.between(0.3 - 1e-12, 0.4 - 1e-12).empty());
  // A walk over steps with one cursor gives what each step's own search gives.
  std::vector<Command> walked;
  std::size_t cursor = 0;
  for (int i = 0; i < 9; ++i) {
    const double t0 = 0.05 * i - 0.02, t1 = 0.05 * (i + 1) - 0.02;
    h.between(t0, t1, walked, cursor);
    const std::vector<Command> searched = h.between(t0, t1);
    ASSERT_EQ(walked.size(), searched.size()) << "step " << i;
    for (std::size_t k = 0; k < walked.size(); ++k) EXPECT_EQ(walked[k].t, searched[k].t) << "step " << i;
  }
}

TEST(PredictAhead, IsTheModelDrivenByTheCommandsStillInFlight) {
  // GIVEN commands sent over the last 0.3 s, a horizontal delay of 0.3 s
  ModelParams m = *default_params().model;
  m.delay_s = Vec4(0.3, 0.3, 0.0, 0.0);
  CommandHistory h;
  h.push(-1.0, Vec4::Zero());
  h.push(-0.2, Vec4(0.5, 0, 0, 0));
  Vec8 x = Vec8::Zero();
  // WHEN the state 0.3 s ahead is predicted from t = 0
  const Vec8 p = predict_ahead(x, 0.0, 0.3, m, h, 0.01);
  // THEN the vehicle feels the 0.5 command from 0.1 s on (sent at -0.2, 0.3 s late): 0.2 s of it
  const double v = m.K(0) * 0.5 * (1 - std::exp(-m.K(1) * 0.2)) / m.K(1);
  EXPECT_NEAR(p(kXDot), v, 1e-9);
  // and with no delay there is nothing to predict
  EXPECT_EQ(predict_ahead(x, 0.0, 0.0, m, h), x);
}

TEST(PredictAhead, HoldsTheDisturbanceOverTheHorizon) {
  // GIVEN a drone at rest heading 0.5 rad, no command in flight, a disturbance acceleration
  ModelParams m = *default_params().model;
  CommandHistory h;
  h.push(-1.0, Vec4::Zero());
  Vec8 x = Vec8::Zero();
  x(kZ) = 1.0;
  x(kPsi) = 0.5;
  const Vec3 d_w(0.4, -0.3, 0.2);  // m/s^2, world frame
  // WHEN 0.3 s ahead is predicted with it
  const Vec8 p = predict_ahead(x, 0.0, 0.3, m, h, 0.01, true, d_w);
  // THEN each body axis accelerates against its own drag: v_b = d_b (1 - exp(-K t)) / K, and z
  // the same with K6
  const double t = 0.3;
  const Vec2 d_b = rotate_yaw(-0.5, Vec2(d_w(0), d_w(1)));
  const Vec2 v_b(d_b(0) * (1 - std::exp(-m.K(1) * t)) / m.K(1), d_b(1) * (1 - std::exp(-m.K(3) * t)) / m.K(3));
  const Vec2 v_w = rotate_yaw(0.5, v_b);
  EXPECT_NEAR(p(kXDot), v_w(0), 1e-9);
  EXPECT_NEAR(p(kYDot), v_w(1), 1e-9);
  EXPECT_NEAR(p(kZDot), d_w(2) * (1 - std::exp(-m.K(5) * t)) / m.K(5), 1e-9);
  EXPECT_NEAR(p(kPsi), 0.5, 1e-12);
}

TEST(PredictAhead, ZAndYawAloneMatchTheFullPrediction) {
  // GIVEN a turning, climbing, moving state and commands on every axis over a 0.064 s delay
  // (not a whole number of 0.01 s steps)
  ModelParams m = *default_params().model;
  m.delay_s = Vec4(0.064, 0.064, 0.064, 0.064);
  CommandHistory h;
  h.push(-1.0, Vec4(0.2, -0.1, 0.3, -0.4));
  h.push(-0.03, Vec4(-0.5, 0.4, -0.2, 0.6));
  Vec8 x;
  x << 1.0, -2.0, 1.5, 0.7, 0.4, -0.3, 0.2, 0.5;
  // WHEN z and yaw alone are predicted, and everything
  const Vec8 all = predict_ahead(x, 0.0, 0.064, m, h, 0.01, true);
  const Vec8 zy = predict_ahead(x, 0.0, 0.064, m, h, 0.01, false);
  // THEN z, yaw and their rates agree to rounding, and the horizontal entries are left as they were
  for (int i : {kZ, kPsi, kZDot, kPsiDot}) EXPECT_NEAR(zy(i), all(i), 1e-12) << i;
  for (int i : {kX, kY, kXDot, kYDot}) EXPECT_EQ(zy(i), x(i)) << i;
  EXPECT_GT(std::abs(all(kZ) - x(kZ)), 0.005);  // the prediction did move z
}

}  // namespace
}  // namespace colibri::control
