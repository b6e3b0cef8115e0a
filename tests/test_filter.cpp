// The paper's Kalman filter: the equations' exact values, invariants over random cases, the gate,
// and late-fix fusion against fusing in capture order.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Dense>

#include "colibri/core/angles.hpp"
#include "colibri/core/error.hpp"
#include "colibri/estimation/filter.hpp"
#include "colibri/estimation/heading_bias.hpp"

namespace colibri::estimation {
namespace {

FilterParams params() { return *default_params().filter; }

TEST(Filter, ConstantVelocityPredictionAndItsProcessNoise) {
  // GIVEN an exactly known state moving at (1, -2, 0.5, 0.1)
  FilterState s;
  s.x << 1, 2, 1.2, 0.3, 1, -2, 0.5, 0.1;
  s.P.setZero();
  const FilterParams f = params();
  // WHEN it is predicted 0.1 s with eq. (6)
  const FilterState p = predict(s, 0.1, f);
  // THEN positions advance by v dt and P is the white-noise-acceleration Q
  EXPECT_NEAR(p.x(kX), 1.1, 1e-12);
  EXPECT_NEAR(p.x(kY), 1.8, 1e-12);
  EXPECT_NEAR(p.x(kPsi), 0.31, 1e-12);
  EXPECT_DOUBLE_EQ(p.x(kXDot), 1.0);
  const double q2 = f.process_accel(0) * f.process_accel(0);
  EXPECT_NEAR(p.P(kX, kX), q2 * 1e-3 / 3.0 + f.position_walk * f.position_walk * 0.1, 1e-15);
  EXPECT_NEAR(p.P(kZ, kZ), f.process_accel(2) * f.process_accel(2) * 1e-3 / 3.0, 1e-15);
  EXPECT_NEAR(p.P(kX, kXDot), q2 * 1e-2 / 2.0, 1e-15);
  EXPECT_NEAR(p.P(kXDot, kXDot), q2 * 0.1, 1e-15);
  EXPECT_EQ(p.P(kX, kY), 0.0);
}

TEST(Filter, NavdataUpdateWrapsTheYawInnovation) {
  // GIVEN an estimate heading 3.1 rad and a reported yaw of -3.1 rad (0.083 rad further on)
  FilterState s;
  s.x(kPsi) = 3.1;
  s.P = MatF::Identity() * 0.01;
  NavSample nav;
  nav.yaw = -3.1;
  nav.z = 0.0;
  // WHEN fused
  const UpdateResult r = update_navdata(s, nav, params());
  // THEN the estimate moves forward across pi, not back through 0, and stays wrapped
  const double moved = wrap_angle(r.s.x(kPsi) - 3.1);
  EXPECT_GT(moved, 0.0);
  EXPECT_LT(moved, 2 * std::numbers::pi - 6.2 + 1e-9);
  EXPECT_LE(std::abs(r.s.x(kPsi)), std::numbers::pi);
  EXPECT_EQ(r.dof, 4);
  // S = P + R: log det S from its diagonal (P diagonal here, R's velocity block rotated)
  const FilterParams f = params();
  const double c = std::cos(-3.1), sn = std::sin(-3.1);
  const double sxx = 0.01 + c * c * f.meas_vx * f.meas_vx + sn * sn * f.meas_vy * f.meas_vy;
  const double syy = 0.01 + sn * sn * f.meas_vx * f.meas_vx + c * c * f.meas_vy * f.meas_vy;
  const double sxy = c * sn * (f.meas_vx * f.meas_vx - f.meas_vy * f.meas_vy);
  const double expect = std::log(0.01 + f.meas_z * f.meas_z) + std::log(0.01 + f.meas_yaw * f.meas_yaw) + std::log(sxx * syy - sxy * sxy);
  EXPECT_NEAR(r.log_det_s, expect, 1e-9);
}

TEST(Filter, AReplaysUpdateFromTheStoredMeasurementIsTheSameUpdate) {
  // The replay of late fusion reuses each sample's measurement and skips the figures: the state
  // must come out bit for bit as the cycle's own update made it.
  FilterState s;
  s.x << 0.3, -0.2, 1.1, 2.9, 0.4, -0.1, 0.05, 0.2;
  s.P = MatF::Identity() * 0.02;
  s.P(kXDot, kPsi) = s.P(kPsi, kXDot) = 0.003;
  NavSample nav;
  nav.yaw = -3.05;
  nav.z = 1.13;
  nav.vx_b = 0.35;
  nav.vy_b = -0.2;
  const UpdateResult direct = update_navdata(s, nav, params());
  const UpdateResult replay = update_navdata(s, navdata_measurement(nav, params()), false);
  EXPECT_EQ(replay.s.x, direct.s.x);
  EXPECT_EQ(replay.s.P, direct.s.P);
  EXPECT_EQ(replay.nis, 0.0);
  EXPECT_EQ(replay.log_det_s, 0.0);
  EXPECT_GT(direct.nis, 0.0);
}

TEST(Filter, BodyVelocitiesAreRotatedIntoTheWorldFrame) {
  // GIVEN a drone heading +90 degrees that reports 1 m/s forward (eq. (7))
  FilterState s;
  s.P = MatF::Identity() * 100.0;
  NavSample nav;
  nav.yaw = std::numbers::pi / 2;
  nav.vx_b = 1.0;
  // WHEN fused into a very uncertain estimate
  const UpdateResult r = update_navdata(s, nav, params());
  // THEN the world velocity points along +y
  EXPECT_NEAR(r.s.x(kXDot), 0.0, 1e-3);
  EXPECT_NEAR(r.s.x(kYDot), 1.0, 1e-3);
}

TEST(Filter, CovarianceStaysSymmetricPositiveDefiniteOverRandomSequences) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  const FilterParams f = params();
  ModelParams m = *default_params().model;
  for (int model = 0; model < 2; ++model) {
    FilterState s;
    s.x << 0, 0, 1, 3.0, 0, 0, 0, 0;
    s.P = MatF::Identity();
    for (int k = 1; k <= 3000; ++k) {
      const PredictionModel pm{model ? &m : nullptr};
      s = predict(s, k * 0.005, f, pm, Vec4(0.3 * n(rng), 0.3 * n(rng), 0.2 * n(rng), 0.5 * n(rng)));
      NavSample nav;
      nav.t = s.t;
      nav.z = 1 + 0.1 * n(rng);
      nav.yaw = wrap_angle(3.0 + n(rng));
      nav.vx_b = n(rng);
      nav.vy_b = n(rng);
      s = update_navdata(s, nav, f).s;
      if (k % 7 == 0) s = update_fix(s, VisualFix{s.t, n(rng), n(rng)}, f, 0.0).s;
      ASSERT_LE(std::abs(s.x(kPsi)), std::numbers::pi + 1e-12) << k;
      ASSERT_LT((s.P - s.P.transpose()).norm(), 1e-12) << k;
      ASSERT_GT(Eigen::SelfAdjointEigenSolver<Mat8>(s.eq5_covariance()).eigenvalues().minCoeff(), 0.0) << k;
    }
  }
}

TEST(Filter, GateRejectsAFixFarOffAndCountsIt) {
  KalmanFilter kf(params(), FilterOptions{}, std::nullopt);
  kf.reset(0.0, Vec8::Zero(), Vec8::Constant(0.05));
  NavSample nav;
  nav.t = 0.005;
  kf.add_navdata(nav);
  EXPECT_FALSE(kf.add_fix({0.005, 2.0, 0.0}));
  EXPECT_EQ(kf.stats().fixes_rejected, 1u);
  EXPECT_NEAR(kf.state().x(kX), 0.0, 1e-12);
  EXPECT_GT(kf.last_fix_nis(), 100.0);
  EXPECT_TRUE(kf.add_fix({0.005, 0.02, 0.0}));
  // Without the gate the same far fix is fused.
  FilterOptions o;
  o.gate = false;
  KalmanFilter open(params(), o, std::nullopt);
  open.reset(0.0, Vec8::Zero(), Vec8::Constant(0.05));
  open.add_navdata(nav);
  EXPECT_TRUE(open.add_fix({0.005, 2.0, 0.0}));
  EXPECT_GT(open.state().x(kX), 0.1);
}

// Navdata of a drone flying at 0.5 m/s along x, 200 Hz, noise-free.
NavSample nav_at(int k) {
  NavSample n;
  n.t = 0.005 * k;
  n.vx_b = 0.5;
  n.z = 1.0;
  return n;
}

TEST(Filter, LateFixAtItsCaptureTimeEqualsFusingItInOrder) {
  // GIVEN two filters fed the same navdata; a fix captured at sample 40
  const VisualFix fix{0.005 * 40, 0.3, 0.1};
  KalmanFilter in_order(params(), FilterOptions{}, std::nullopt), late(params(), FilterOptions{}, std::nullopt);
  in_order.reset(0.0, Vec8::Zero(), Vec8::Constant(0.2));
  late.reset(0.0, Vec8::Zero(), Vec8::Constant(0.2));
  // WHEN one gets it right after sample 40 and the other 20 samples (100 ms) later
  for (int k = 1; k <= 60; ++k) {
    in_order.add_navdata(nav_at(k));
    late.add_navdata(nav_at(k));
    if (k == 40) in_order.add_fix(fix);
    if (k == 60) late.add_fix(fix);
  }
  // THEN the estimates agree to rounding
  EXPECT_LT((in_order.state().x - late.state().x).norm(), 1e-9);
  EXPECT_LT((in_order.state().P - late.state().P).norm(), 1e-9);
  // and fusing it as if current (the paper) gives a different, wrong-time answer
  FilterOptions paper;
  paper.late_fusion = false;
  KalmanFilter as_current(params(), paper, std::nullopt);
  as_current.reset(0.0, Vec8::Zero(), Vec8::Constant(0.2));
  for (int k = 1; k <= 60; ++k) {
    as_current.add_navdata(nav_at(k));
    if (k == 60) as_current.add_fix(fix);
  }
  EXPECT_GT((as_current.state().x - late.state().x).norm(), 1e-3);
}

TEST(Filter, ALateFixLeavesTheVerticalEstimateAsItWas) {
  // GIVEN two filters with the model's prediction fed the same navdata and commands (climbing,
  // turning), one of which gets a fix captured between samples 30 and 31, 25 samples late
  const ModelParams model = *default_params().model;
  KalmanFilter with_fix(params(), FilterOptions{}, model), without(params(), FilterOptions{}, model);
  with_fix.reset(0.0, Vec8::Zero(), Vec8::Constant(0.2));
  without.reset(0.0, Vec8::Zero(), Vec8::Constant(0.2));
  const Vec4 u(0.2, -0.1, 0.5, 0.3);
  for (int k = 1; k <= 55; ++k) {
    NavSample n = nav_at(k);
    n.z = 1.0 + 0.01 * k;
    n.yaw = 0.002 * k;
    with_fix.add_navdata(n, u);
    without.add_navdata(n, u);
  }
  ASSERT_TRUE(with_fix.add_fix({0.005 * 30.5, 0.05, -0.03}));
  // THEN the fix moved the horizontal estimate, and z, zdot and their covariance not at all: the
  // fix says nothing of them, and nothing couples them to x and y
  EXPECT_GT(std::abs(with_fix.state().x(kX) - without.state().x(kX)), 1e-3);
  for (int i : {kZ, kZDot}) {
    EXPECT_EQ(with_fix.state().x(i), without.state().x(i));
    for (int j : {kZ, kZDot}) EXPECT_EQ(with_fix.state().P(i, j), without.state().P(i, j));
    for (int j : {kX, kY, kPsi, kXDot, kYDot, kPsiDot}) EXPECT_EQ(with_fix.state().P(i, j), 0.0);
  }
}

TEST(Filter, FixOlderThanTheHistoryIsFusedAsCurrentAndCounted) {
  FilterOptions o;
  o.history_s = 0.05;
  KalmanFilter kf(params(), o, std::nullopt);
  kf.reset(0.0, Vec8::Zero(), Vec8::Constant(0.2));
  for (int k = 1; k <= 60; ++k) kf.add_navdata(nav_at(k));
  EXPECT_TRUE(kf.add_fix({0.005 * 10, 0.1, 0.0}));
  EXPECT_EQ(kf.stats().fixes_too_late, 1u);
}

TEST(Filter, ModelPredictionFollowsTheCommandedAcceleration) {
  // GIVEN a drone at rest commanded u_vx = 0.5 (heading 0) for 0.2 s
  ModelParams m = *default_params().model;
  FilterState s;
  s.P = MatF::Identity() * 1e-4;
  // WHEN predicted with model (3) against constant velocity
  const FilterState with_model = predict(s, 0.2, params(), PredictionModel{&m}, Vec4(0.5, 0, 0, 0));
  const FilterState cv = predict(s, 0.2, params());
  // THEN only the model's estimate gains K1 u (1 - e^-K2 t) / K2 of forward speed
  const double v = m.K(0) * 0.5 * (1 - std::exp(-m.K(1) * 0.2)) / m.K(1);
  EXPECT_NEAR(with_model.x(kXDot), v, 1e-6);
  EXPECT_EQ(cv.x(kXDot), 0.0);
}

TEST(HeadingBias, FindsTheNavdataYawOffsetAcrossPiAndGatesABadPose) {
  // GIVEN navdata yaw 0.05 rad ahead of the truth, the truth near pi, and mark headings with
  // 0.05 rad of noise at 30 Hz
  HeadingBias hb(params());
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 0.05);
  for (int i = 0; i < 300; ++i) {
    const double truth = wrap_angle(3.12 + 0.001 * i);
    hb.add(i / 30.0, wrap_angle(truth + 0.05), wrap_angle(truth + n(rng)));
  }
  // THEN after 10 s the offset is known to about 0.01 rad, and corrects across the wrap
  EXPECT_NEAR(hb.offset(), 0.05, 0.012);
  EXPECT_LT(hb.offset_std(), 0.012);
  EXPECT_NEAR(hb.corrected(wrap_angle(3.14 + 0.05)), 3.14, 0.012);
  // a pose 0.5 rad off is refused (and the noise's own 3-sigma tails rarely are)
  const auto before = hb.rejected();
  EXPECT_LE(before, 3u);
  EXPECT_FALSE(hb.add(10.1, 0.05, -0.45));
  EXPECT_EQ(hb.rejected(), before + 1);
}

TEST(HeadingBias, AWildFirstHeadingDoesNotSetTheOffset) {
  // One pose 0.5 rad off among good ones (the planar mark's flip ambiguity) at the start.
  HeadingBias hb(params());
  hb.add(0.0, 0.02, -0.48);
  for (int i = 1; i < 30; ++i) hb.add(i / 30.0, 0.02, 0.0);
  EXPECT_NEAR(hb.offset(), 0.02, 0.005);
}

TEST(Filter, GateReopensWhenTheEstimateHasLostTheMark) {
  // GIVEN an estimate sure of being at the origin, and the mark saying 1 m away again and again
  KalmanFilter kf(params(), FilterOptions{}, std::nullopt);
  kf.reset(0.0, Vec8::Zero(), Vec8::Constant(0.01));
  int accepted = 0;
  for (int k = 1; k <= 40; ++k) {
    NavSample nav = nav_at(k);
    nav.vx_b = 0.0;
    kf.add_navdata(nav);
    accepted += kf.add_fix({nav.t, 1.0, 0.0}) ? 1 : 0;
  }
  // THEN after 30 rejections in a row the gate reopens once and the estimate follows the mark
  EXPECT_EQ(kf.stats().gate_resets, 1u);
  EXPECT_GE(accepted, 10);
  EXPECT_NEAR(kf.state().x(kX), 1.0, 0.05);
}

constexpr int kPlanarStates[] = {kX, kY, kPsi, kXDot, kYDot, kPsiDot, kBiasVx, kBiasVy, kDistX, kDistY, kYawOffset};
constexpr int kVerticalStates[] = {kZ, kZDot, kDistZ, kAltOffset};

// A random symmetric positive definite P over the first n states (the rest: identity); with
// `coupled` false it has no covariance between the vertical states and the planar ones, the
// structure a flight's P keeps.
MatF random_covariance(std::mt19937_64& rng, bool coupled, int n_states = 8) {
  std::normal_distribution<double> n(0.0, 1.0);
  MatF l = MatF::Zero();
  for (int i = 0; i < n_states; ++i)
    for (int j = 0; j < n_states; ++j) l(i, j) = 0.1 * n(rng);
  MatF p = l * l.transpose() + 0.01 * MatF::Identity();
  for (int i = n_states; i < kFilterStates; ++i) p(i, i) = 1.0;
  if (!coupled)
    for (int i : kPlanarStates)
      for (int j : kVerticalStates) p(i, j) = p(j, i) = 0.0;
  return p;
}

// The textbook Joseph-form update with dense matrices over the first N states: x + K nu and
// (I - K H) P (I - K H)^T + K R K^T.
template <int M, int N = 8>
void textbook_update(const FilterState& s, const Eigen::Matrix<double, M, N>& h, const Eigen::Matrix<double, M, 1>& nu,
                     const Eigen::Matrix<double, M, M>& r, Eigen::Matrix<double, N, 1>& x,
                     Eigen::Matrix<double, N, N>& p, double& nis) {
  const Eigen::Matrix<double, N, N> p0 = s.P.topLeftCorner<N, N>();
  const Eigen::Matrix<double, M, M> sm = h * p0 * h.transpose() + r;
  const Eigen::Matrix<double, N, M> k = p0 * h.transpose() * sm.inverse();
  const Eigen::Matrix<double, N, N> ikh = Eigen::Matrix<double, N, N>::Identity() - k * h;
  x = s.x.head<N>() + k * nu;
  p = ikh * p0 * ikh.transpose() + k * r * k.transpose();
  nis = nu.dot(sm.inverse() * nu);
}

// Eq. (6)'s process noise over dt, per axis q^2 [dt^3/3, dt^2/2; dt^2/2, dt], plus the position walk.
MatF white_acceleration_q(const FilterParams& f, double dt) {
  MatF q = MatF::Zero();
  for (int i = 0; i < 4; ++i) {
    const double q2 = f.process_accel(i) * f.process_accel(i);
    q(i, i) = q2 * dt * dt * dt / 3.0;
    q(i, i + 4) = q(i + 4, i) = q2 * dt * dt / 2.0;
    q(i + 4, i + 4) = q2 * dt;
  }
  q(kX, kX) += f.position_walk * f.position_walk * dt;
  q(kY, kY) += f.position_walk * f.position_walk * dt;
  return q;
}

// A random estimate over the first n states and a navdata sample near it.
struct RandomCase {
  FilterState s;
  NavSample nav;
};
RandomCase random_case(std::mt19937_64& rng, bool coupled, int n_states) {
  std::normal_distribution<double> n(0.0, 1.0);
  RandomCase c;
  for (int i = 0; i < n_states; ++i) c.s.x(i) = 0.5 * n(rng);
  c.s.P = random_covariance(rng, coupled, n_states);
  c.nav.z = c.s.x(kZ) + 0.1 * n(rng);
  c.nav.yaw = wrap_angle(c.s.x(kPsi) + 0.1 * n(rng));
  c.nav.vx_b = n(rng);
  c.nav.vy_b = n(rng);
  return c;
}

TEST(Filter, UpdatesAndPredictionsAreTheTextbookOnesWhetherOrNotZIsCoupled) {
  // The filter updates z and zdot apart from the other states when P allows it, and the whole P
  // otherwise: both must be the textbook filter.
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  const FilterParams f = params();
  for (int coupled = 0; coupled < 2; ++coupled) {
    for (int trial = 0; trial < 20; ++trial) {
      const auto [s, nav] = random_case(rng, coupled, 8);
      const NavMeasurement m = navdata_measurement(nav, f);
      // Navdata, eq. (8): H selects z, psi, xdot, ydot.
      Eigen::Matrix<double, 4, 8> h8 = Eigen::Matrix<double, 4, 8>::Zero();
      h8(0, kZ) = h8(1, kPsi) = h8(2, kXDot) = h8(3, kYDot) = 1.0;
      const Vec4 nu(m.z(0) - s.x(kZ), wrap_angle(m.z(1) - s.x(kPsi)), m.z(2) - s.x(kXDot), m.z(3) - s.x(kYDot));
      Vec8 x;
      Mat8 p;
      double nis = 0;
      textbook_update<4>(s, h8, nu, m.r, x, p, nis);
      const UpdateResult r = update_navdata(s, m);
      EXPECT_LT((r.s.eq5() - x).norm(), 1e-12) << coupled << " " << trial;
      EXPECT_LT((r.s.eq5_covariance() - p).norm(), 1e-12 * p.norm()) << coupled << " " << trial;
      EXPECT_NEAR(r.nis, nis, 1e-10 * nis);
      EXPECT_NEAR(r.log_det_s, std::log((h8 * s.eq5_covariance() * h8.transpose() + m.r).determinant()), 1e-10);
      // Fix, eq. (10): H selects x, y.
      const VisualFix fix{0.0, s.x(kX) + 0.05 * n(rng), s.x(kY) + 0.05 * n(rng)};
      Eigen::Matrix<double, 2, 8> h2 = Eigen::Matrix<double, 2, 8>::Zero();
      h2(0, kX) = h2(1, kY) = 1.0;
      const Eigen::Matrix2d r2 = Eigen::Vector2d(f.meas_vis_x * f.meas_vis_x, f.meas_vis_y * f.meas_vis_y).asDiagonal();
      textbook_update<2>(s, h2, Vec2(fix.x_w - s.x(kX), fix.y_w - s.x(kY)), r2, x, p, nis);
      const UpdateResult rf = update_fix(s, fix, f, 0.0);
      x(kPsi) = wrap_angle(x(kPsi));
      EXPECT_LT((rf.s.eq5() - x).norm(), 1e-12);
      EXPECT_LT((rf.s.eq5_covariance() - p).norm(), 1e-12 * p.norm());
      EXPECT_NEAR(rf.nis, nis, 1e-10 * nis);
      // Constant-velocity prediction, eq. (6): F = [I, dt I; 0, I], Q per axis.
      const double dt = 0.005;
      Mat8 fm = Mat8::Identity();
      fm.topRightCorner<4, 4>() = dt * Eigen::Matrix4d::Identity();
      const Mat8 q = white_acceleration_q(f, dt).topLeftCorner<8, 8>();
      const FilterState pr = predict(s, s.t + dt, f);
      EXPECT_LT((pr.eq5_covariance() - (fm * s.eq5_covariance() * fm.transpose() + q)).norm(), 1e-12 * s.P.norm());
      // The extra states, off, are neither read nor written.
      for (const FilterState* out : {&r.s, &rf.s, &pr}) {
        EXPECT_EQ((out->P.bottomRightCorner<kFilterStates - 8, kFilterStates - 8>()),
                  (s.P.bottomRightCorner<kFilterStates - 8, kFilterStates - 8>()));
        EXPECT_EQ((out->x.tail<kFilterStates - 8>()), (s.x.tail<kFilterStates - 8>()));
      }
      if (!coupled) {
        // The structure holds: no covariance between {z, zdot} and the rest, exactly.
        for (const MatF* out : {&r.s.P, &rf.s.P, &pr.P})
          for (int i : {kX, kY, kPsi, kXDot, kYDot, kPsiDot})
            for (int j : {kZ, kZDot}) EXPECT_EQ((*out)(i, j), 0.0);
      }
    }
  }
}

// The filter with every extra state on (docs/math.md).
FilterParams with_extra_states() {
  FilterParams f = params();
  f.velocity_bias = 0.05;
  f.velocity_bias_time = 20.0;
  f.disturbance_xy = 0.1;
  f.disturbance_z = 0.2;
  f.altitude_offset = 0.03;
  f.altitude_offset_time = 10.0;
  f.heading_offset = 0.2;
  return f;
}

// What a navdata sample measures with the extra states, written out independently of the filter:
// [z + offset, psi + heading offset, v_w + R(psi) b_b].
Vec4 navdata_h(const VecF& x) {
  const Vec2 v = Vec2(x(kXDot), x(kYDot)) + rotate_yaw<double>(x(kPsi), Vec2(x(kBiasVx), x(kBiasVy)));
  return Vec4(x(kZ) + x(kAltOffset), x(kPsi) + x(kYawOffset), v(0), v(1));
}

// Which of the extra states f holds.
std::array<bool, kFilterStates> states_on(const FilterParams& f) {
  std::array<bool, kFilterStates> on{};
  for (int i = 0; i < 8; ++i) on[static_cast<std::size_t>(i)] = true;
  on[kBiasVx] = on[kBiasVy] = f.velocity_bias > 0.0;
  on[kDistX] = on[kDistY] = f.disturbance_xy > 0.0;
  on[kDistZ] = f.disturbance_z > 0.0;
  on[kAltOffset] = f.altitude_offset > 0.0;
  on[kYawOffset] = f.heading_offset > 0.0;
  return on;
}

// Random states and covariances over the states f holds (those off zero, with zero variance, as
// reset() leaves them), with and without coupling between the vertical and the planar ones: the
// filter's navdata and fix updates and its constant-velocity prediction are the textbook
// extended Kalman filter's.
void expect_the_textbook_filter(const FilterParams& f, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  const std::array<bool, kFilterStates> on = states_on(f);
  for (int coupled = 0; coupled < 2; ++coupled) {
    for (int trial = 0; trial < 20; ++trial) {
      auto [s, nav] = random_case(rng, coupled, kFilterStates);
      for (int i = 0; i < kFilterStates; ++i) {
        if (on[static_cast<std::size_t>(i)]) continue;
        s.x(i) = 0.0;
        s.P.row(i).setZero();
        s.P.col(i).setZero();
      }
      const NavMeasurement m = navdata_measurement(nav, f);
      // H by central differences of h
      Eigen::Matrix<double, 4, kFilterStates> h;
      for (int c = 0; c < kFilterStates; ++c) {
        VecF xp = s.x, xm = s.x;
        xp(c) += 1e-6;
        xm(c) -= 1e-6;
        h.col(c) = (navdata_h(xp) - navdata_h(xm)) / 2e-6;
        if (!on[static_cast<std::size_t>(c)]) h.col(c).setZero();  // a state off is not in h
      }
      Vec4 nu = m.z - navdata_h(s.x);
      nu(1) = wrap_angle(nu(1));
      VecF x;
      MatF p;
      double nis = 0;
      textbook_update<4, kFilterStates>(s, h, nu, m.r, x, p, nis);
      x(kPsi) = wrap_angle(x(kPsi));
      // THEN the navdata update is the extended Kalman filter's, to the differences' rounding
      const UpdateResult r = update_navdata(s, m);
      EXPECT_LT((r.s.x - x).norm(), 1e-8) << coupled << " " << trial;
      EXPECT_LT((r.s.P - p).norm(), 1e-8 * p.norm()) << coupled << " " << trial;
      EXPECT_NEAR(r.nis, nis, 1e-7 * nis);
      // the fix's, H selecting x and y
      const VisualFix fix{0.0, s.x(kX) + 0.05 * n(rng), s.x(kY) + 0.05 * n(rng)};
      Eigen::Matrix<double, 2, kFilterStates> h2 = Eigen::Matrix<double, 2, kFilterStates>::Zero();
      h2(0, kX) = h2(1, kY) = 1.0;
      const Eigen::Matrix2d r2 = Eigen::Vector2d(f.meas_vis_x * f.meas_vis_x, f.meas_vis_y * f.meas_vis_y).asDiagonal();
      textbook_update<2, kFilterStates>(s, h2, Vec2(fix.x_w - s.x(kX), fix.y_w - s.x(kY)), r2, x, p, nis);
      x(kPsi) = wrap_angle(x(kPsi));
      const UpdateResult rf = update_fix(s, fix, f, 0.0);
      EXPECT_LT((rf.s.x - x).norm(), 1e-12);
      EXPECT_LT((rf.s.P - p).norm(), 1e-12 * p.norm());
      // and the constant-velocity prediction's: F = I + A dt + A^2 dt^2 / 2, where A moves each
      // position by its rate, each rate by its disturbance, and decays the bias and the offset
      // (and the vertical disturbance, given its time constant)
      const double dt = 0.005;
      MatF a = MatF::Zero();
      for (int i = 0; i < 4; ++i) a(i, i + 4) = 1.0;
      if (on[kDistX]) a(kXDot, kDistX) = a(kYDot, kDistY) = 1.0;
      if (on[kDistZ]) a(kZDot, kDistZ) = 1.0;
      if (on[kBiasVx]) a(kBiasVx, kBiasVx) = a(kBiasVy, kBiasVy) = -1.0 / f.velocity_bias_time;
      if (on[kAltOffset]) a(kAltOffset, kAltOffset) = -1.0 / f.altitude_offset_time;
      if (on[kDistZ] && f.disturbance_z_time > 0.0) a(kDistZ, kDistZ) = -1.0 / f.disturbance_z_time;
      const MatF fm = MatF::Identity() + a * dt + a * a * (dt * dt / 2);
      MatF q = white_acceleration_q(f, dt);
      q(kBiasVx, kBiasVx) = q(kBiasVy, kBiasVy) = 2 * f.velocity_bias * f.velocity_bias * dt / f.velocity_bias_time;
      q(kDistX, kDistX) = q(kDistY, kDistY) = f.disturbance_xy * f.disturbance_xy * dt;
      q(kDistZ, kDistZ) = f.disturbance_z * f.disturbance_z * dt;
      q(kAltOffset, kAltOffset) = 2 * f.altitude_offset * f.altitude_offset * dt / f.altitude_offset_time;
      if (on[kYawOffset]) q(kYawOffset, kYawOffset) = f.yaw_bias_walk * f.yaw_bias_walk * dt;
      const FilterState pr = predict(s, s.t + dt, f);
      VecF xp = fm * s.x;
      xp(kPsi) = wrap_angle(xp(kPsi));
      EXPECT_LT((pr.x - xp).norm(), 1e-12);
      EXPECT_LT((pr.P - (fm * s.P * fm.transpose() + q)).norm(), 1e-12 * s.P.norm());
      if (!coupled) {
        for (const MatF* out : {&r.s.P, &rf.s.P, &pr.P})
          for (int i : kPlanarStates)
            for (int j : kVerticalStates) EXPECT_EQ((*out)(i, j), 0.0);
      }
    }
  }
}

TEST(Filter, WithTheExtraStatesUpdatesAndPredictionsAreTheTextbookOnes) {
  expect_the_textbook_filter(with_extra_states(), 13);
}

// The disturbances alone run blocks of their own (8 and 3 states), with the navdata rows as
// selections: the same filter.
TEST(Filter, WithTheDisturbancesAloneUpdatesAndPredictionsAreTheTextbookOnes) {
  FilterParams f = with_extra_states();
  f.velocity_bias = f.altitude_offset = f.heading_offset = 0.0;
  ASSERT_TRUE(f.disturbances_only());
  expect_the_textbook_filter(f, 17);
  f.disturbance_z = 0.0;  // and each of them alone
  expect_the_textbook_filter(f, 19);
  f.disturbance_z = 0.2;
  f.disturbance_xy = 0.0;
  expect_the_textbook_filter(f, 23);
}

// A vertical disturbance with a time constant decays in the state and the covariance alike, with
// every state on and with the disturbances alone.
TEST(Filter, ADecayingVerticalDisturbanceIsTheTextbookGaussMarkovState) {
  FilterParams f = with_extra_states();
  f.disturbance_z_time = 0.6;
  expect_the_textbook_filter(f, 29);
  f.velocity_bias = f.altitude_offset = f.heading_offset = 0.0;
  expect_the_textbook_filter(f, 31);
  // over 1.2 s without a measurement, d_z falls to e^-2 of itself (0.135, where a walk keeps it)
  FilterState s;
  s.x(kDistZ) = 1.0;
  for (int i = 1; i <= 240; ++i) s = predict(s, 0.005 * i, f);
  EXPECT_NEAR(s.x(kDistZ), std::exp(-2.0), 1e-5);
}

// A late fix replays the planar block alone (the navdata since, with the model and its commands):
// with every layout of states the same estimate as fusing the fix in order.
TEST(Filter, ALateFixEqualsFusingItInOrderWithEachLayoutOfStates) {
  FilterParams disturbances = with_extra_states();
  disturbances.velocity_bias = disturbances.altitude_offset = disturbances.heading_offset = 0.0;
  const ModelParams model = *default_params().model;
  const Vec4 u(0.2, -0.1, 0.5, 0.3);
  for (const FilterParams& f : {params(), with_extra_states(), disturbances}) {
    const VisualFix fix{0.005 * 40, 0.3, 0.1};
    KalmanFilter in_order(f, FilterOptions{}, model), late(f, FilterOptions{}, model);
    in_order.reset(0.0, Vec8::Zero(), Vec8::Constant(0.2));
    late.reset(0.0, Vec8::Zero(), Vec8::Constant(0.2));
    for (int k = 1; k <= 60; ++k) {
      NavSample n = nav_at(k);
      n.yaw = 0.002 * k;
      in_order.add_navdata(n, u);
      late.add_navdata(n, u);
      if (k == 40) in_order.add_fix(fix);
      if (k == 60) late.add_fix(fix);
    }
    EXPECT_LT((in_order.state().x - late.state().x).norm(), 1e-9) << f.disturbances_only() << f.planar_states();
    EXPECT_LT((in_order.state().P - late.state().P).norm(), 1e-9) << f.disturbances_only() << f.planar_states();
    EXPECT_GT(std::abs(late.state().x(kX)), 1e-3);  // the fix moved it
  }
}

TEST(Filter, TheVelocityBiasStateLearnsTheNavdataBiasFromTheFixes) {
  // GIVEN a drone hovering at the origin, heading 0.6 rad, whose navdata report a body velocity
  // of (0.04, -0.03) m/s (their bias) with 0.02 m/s of noise, and fixes at 30 Hz
  FilterParams with = params();
  with.velocity_bias = 0.05;
  with.position_walk = 1e-3;
  FilterParams without = with;
  without.velocity_bias = 0.0;
  KalmanFilter a(with, FilterOptions{}, std::nullopt), b(without, FilterOptions{}, std::nullopt);
  Vec8 x0 = Vec8::Zero();
  x0(kZ) = 1.0;
  x0(kPsi) = 0.6;
  a.reset(0.0, x0, start_std());
  b.reset(0.0, x0, start_std());
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 1; k <= 200 * 30; ++k) {
    NavSample nav;
    nav.t = 0.005 * k;
    nav.z = 1.0;
    nav.yaw = 0.6;
    nav.vx_b = 0.04 + 0.02 * n(rng);
    nav.vy_b = -0.03 + 0.02 * n(rng);
    a.add_navdata(nav);
    b.add_navdata(nav);
    if (k % 7 == 0) {
      const VisualFix fix{nav.t, 0.01 * n(rng), 0.01 * n(rng)};
      a.add_fix(fix);
      b.add_fix(fix);
    }
  }
  // THEN after 30 s the state holds the bias, within its own standard deviation (a fifth of the
  // prior's), and the velocity estimate is the truth's (zero)
  const double sd = std::sqrt(std::max(a.state().P(kBiasVx, kBiasVx), a.state().P(kBiasVy, kBiasVy)));
  EXPECT_LT(sd, 0.01);
  EXPECT_NEAR(a.state().x(kBiasVx), 0.04, std::max(sd, 0.005));
  EXPECT_NEAR(a.state().x(kBiasVy), -0.03, std::max(sd, 0.005));
  EXPECT_LT(a.state().x.segment<2>(kXDot).norm(), 0.01);
  // while a filter without it takes the bias for a velocity
  EXPECT_GT(b.state().x.segment<2>(kXDot).norm(), 0.03);
}

TEST(Filter, TheDisturbanceStateLearnsAWindsPushThroughTheModel) {
  // GIVEN a drone on model (3), commanded nothing, heading 0.4 rad, in a steady 0.5 m/s wind
  // along x_w (so it drifts towards the wind's speed), its navdata exact but for 0.01 m/s of noise;
  // the filter's white acceleration noise lowered to 0.1 m/s^2/sqrt(Hz) (at the default 1, the
  // white noise explains the push as well as the state does)
  const ModelParams model = *default_params().model;
  FilterParams f = params();
  f.disturbance_xy = 0.1;
  f.process_accel(0) = f.process_accel(1) = 0.1;
  KalmanFilter kf(f, FilterOptions{}, model);
  Vec8 truth = Vec8::Zero();
  truth(kZ) = 1.0;
  truth(kPsi) = 0.4;
  kf.reset(0.0, truth, start_std());
  std::mt19937_64 rng(6);
  std::normal_distribution<double> n(0.0, 1.0);
  const ModelDiscretization<double> step = model_discretization<double>(model.K, 0.005);
  for (int k = 1; k <= 200 * 20; ++k) {
    truth = model_step<double>(truth, Vec4::Zero(), step, Vec2(0.5, 0.0));
    NavSample nav;
    nav.t = 0.005 * k;
    nav.z = truth(kZ);
    nav.yaw = truth(kPsi);
    const Vec2 v_b = rotate_yaw<double>(-truth(kPsi), truth.segment<2>(kXDot));
    nav.vx_b = v_b(0) + 0.01 * n(rng);
    nav.vy_b = v_b(1) + 0.01 * n(rng);
    kf.add_navdata(nav);
    if (k % 7 == 0) kf.add_fix({nav.t, truth(kX), truth(kY)});
  }
  // THEN the disturbance is the wind's drag on a drone at rest: R(psi) diag(K2, K4) R(-psi) w
  const Vec2 w_b = rotate_yaw<double>(-0.4, Vec2(0.5, 0.0));
  const Vec2 d = rotate_yaw<double>(0.4, Vec2(model.K(1) * w_b(0), model.K(3) * w_b(1)));
  EXPECT_NEAR(kf.state().x(kDistX), d(0), 0.05 * d.norm());
  EXPECT_NEAR(kf.state().x(kDistY), d(1), 0.05 * d.norm());
}

TEST(Filter, TheHeadingOffsetStateHoldsTheNavdataYawsOffsetAndItsUncertainty) {
  // GIVEN a drone hovering at heading 0.5 rad whose navdata yaw reads 0.08 rad more, and at 30 Hz
  // a fix with the mark's heading (0.03 rad of noise): the navdata yaw then minus it
  FilterParams f = params();
  f.heading_offset = 0.3;
  KalmanFilter kf(f, FilterOptions{}, std::nullopt);
  Vec8 x0 = Vec8::Zero();
  x0(kZ) = 1.0;
  x0(kPsi) = 0.58;
  kf.reset(0.0, x0, start_std());
  // at the start the heading is as unsure as the offset, and anti-correlated with it
  EXPECT_NEAR(kf.state().P(kPsi, kYawOffset), -0.09, 1e-12);
  std::mt19937_64 rng(8);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 1; k <= 200 * 10; ++k) {
    NavSample nav;
    nav.t = 0.005 * k;
    nav.z = 1.0;
    nav.yaw = 0.58 + 0.002 * n(rng);
    kf.add_navdata(nav);
    if (k % 7 == 0) kf.add_fix({nav.t, 0.01 * n(rng), 0.01 * n(rng)}, HeadingMeasurement{nav.yaw - (0.5 + 0.03 * n(rng)), 0.03 * 0.03, 3.0});
  }
  // THEN the state holds the offset and the heading is the truth's, and the heading's variance is
  // (nearly all) the offset's: the navdata yaw, precise as it is, only tells heading plus offset
  const FilterState s = kf.state();
  const double sd_b = std::sqrt(s.P(kYawOffset, kYawOffset)), sd_psi = std::sqrt(s.P(kPsi, kPsi));
  EXPECT_LT(sd_b, 0.01);  // the offset's walk keeps it from shrinking further
  EXPECT_NEAR(s.x(kYawOffset), 0.08, 3 * sd_b);
  EXPECT_NEAR(s.x(kPsi), 0.5, 3 * sd_psi);
  EXPECT_GT(sd_psi, 0.9 * sd_b);
  EXPECT_EQ(kf.stats().headings_rejected, 0u);
  // and a pose 0.5 rad off is gated out and counted, the fix with it taken
  EXPECT_TRUE(kf.add_fix({s.t, 0.0, 0.0}, HeadingMeasurement{0.58 - 0.0, 0.03 * 0.03, 3.0}));
  EXPECT_EQ(kf.stats().headings_rejected, 1u);
  EXPECT_NEAR(kf.state().x(kYawOffset), s.x(kYawOffset), 1e-3);
}

TEST(Filter, ModelPredictionOfADecoupledCovarianceIsTheWholeMatrixOne) {
  // With the model, the Jacobian couples psi and the velocities; z stays apart. The same P with a
  // negligible coupling goes through the whole 8x8: both must agree to rounding.
  std::mt19937_64 rng(12);
  std::normal_distribution<double> n(0.0, 1.0);
  const ModelParams model = *default_params().model;
  for (int trial = 0; trial < 20; ++trial) {
    FilterState s;
    for (int i = 0; i < 8; ++i) s.x(i) = 0.5 * n(rng);
    s.P = random_covariance(rng, false);
    FilterState nudged = s;
    nudged.P(kX, kZ) = nudged.P(kZ, kX) = 1e-300;
    const Vec4 u(0.3 * n(rng), 0.3 * n(rng), 0.2 * n(rng), 0.5 * n(rng));
    const FilterState a = predict(s, 0.01, params(), PredictionModel{&model}, u);
    const FilterState b = predict(nudged, 0.01, params(), PredictionModel{&model}, u);
    EXPECT_EQ(a.x, b.x);
    EXPECT_LT((a.P - b.P).norm(), 1e-14 * a.P.norm()) << trial;
    EXPECT_GT(std::abs(a.P(kX, kPsi)), 0.0);  // the heading's coupling is carried
  }
}

TEST(Filter, NonPositiveStandardDeviationsAreRefusedByName) {
  FilterParams f = params();
  f.meas_vis_x = 0.0;
  EXPECT_THROW(KalmanFilter(f, FilterOptions{}, std::nullopt), InputError);
  FilterOptions o;
  o.gate_chi2 = -1;
  EXPECT_THROW(KalmanFilter(params(), o, std::nullopt), InputError);
}

}  // namespace
}  // namespace colibri::estimation

namespace colibri::estimation {
namespace {

TEST(ModelJacobian, IsTheDerivativeOfTheModelFunction) {
  // GIVEN model (3) with unequal drags (K2 != K4 couples the axes through the heading) at random
  // states and commands
  ModelGains<double> k;
  k << 4.7, 0.4, 6.2, 0.9, 2.0, 2.8, 3.5, 2.0;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    Vec8 x;
    Vec4 u;
    for (int i = 0; i < 8; ++i) x(i) = d(rng);
    x(kPsi) *= 3.0;
    for (int i = 0; i < 4; ++i) u(i) = d(rng);
    // WHEN each column is differentiated numerically (central differences)
    const Mat8 j = model_jacobian(x, u, k);
    for (int c = 0; c < 8; ++c) {
      const double h = 1e-6;
      Vec8 xp = x, xm = x;
      xp(c) += h;
      xm(c) -= h;
      const Vec8 num = (model_derivative<double>(xp, u, k) - model_derivative<double>(xm, u, k)) / (2 * h);
      // THEN the hand-written Jacobian agrees, entry by entry
      for (int r = 0; r < 8; ++r) EXPECT_NEAR(j(r, c), num(r), 1e-6) << "row " << r << " column " << c << " trial " << trial;
    }
  }
}

}  // namespace
}  // namespace colibri::estimation
