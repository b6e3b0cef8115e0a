// Model error: a drone off the model, at the corners gain tuning and `tune robustness` fly.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "colibri/sim/model_error.hpp"
#include "colibri/sim/plant.hpp"

namespace colibri::sim {
namespace {

// K1 up, K2 down, K3 down, K4 up, K5 up, K6 down, K7 down, K8 up: bits 0, 3, 4, 7; delays late.
constexpr unsigned kMixed = (1u << 0) | (1u << 3) | (1u << 4) | (1u << 7) | (1u << 8);

TEST(ModelError, TheArdronePlantOffTheModelShowsEachConstantMovedByItsFactor) {
  // GIVEN the default drone and a corner of +-20 %, 50 ms late
  const ArdronePlantParams a = default_sim_params().ardrone;
  const ModelError e = model_error_corner(Vec8::Constant(0.2), 0.05, kMixed);
  EXPECT_EQ(e.k_factor, (Vec8() << 1.2, 0.8, 0.8, 1.2, 1.2, 0.8, 0.8, 1.2).finished());
  // WHEN the plant is put off the model
  const ArdronePlantParams b = with_model_error(a, e);
  // THEN its vertical and yaw loops, which are model (2) exactly, show K5..K8 moved by their
  // factors and both delays 50 ms later
  const ExactVerticalYaw k0 = exact_vertical_yaw(a), k1 = exact_vertical_yaw(b);
  EXPECT_NEAR(k1.k5, 1.2 * k0.k5, 1e-12);
  EXPECT_NEAR(k1.k6, 0.8 * k0.k6, 1e-12);
  EXPECT_NEAR(k1.k7, 0.8 * k0.k7, 1e-12);
  EXPECT_NEAR(k1.k8, 1.2 * k0.k8, 1e-12);
  EXPECT_NEAR(k1.delay_z_s, k0.delay_z_s + 0.05, 1e-12);
  EXPECT_NEAR(k1.delay_yaw_s, k0.delay_yaw_s + 0.05, 1e-12);
  // the horizontal authority (g tan of the tilt limit) and drag by theirs
  const double roll0 = a.euler_angle_max * a.lateral_tilt_ratio, roll1 = b.euler_angle_max * b.lateral_tilt_ratio;
  EXPECT_NEAR(std::tan(b.euler_angle_max), 1.2 * std::tan(a.euler_angle_max), 1e-12);
  EXPECT_NEAR(std::tan(roll1), 0.8 * std::tan(roll0), 1e-12);
  EXPECT_NEAR(b.drag_linear, 0.8 * a.drag_linear, 1e-12);
  EXPECT_NEAR(b.drag_linear * b.lateral_drag_ratio, 1.2 * a.drag_linear * a.lateral_drag_ratio, 1e-12);
  // and the plant flies it: full climb is K5 / K6 = 1.5 times the model's
  auto plant = make_ardrone_plant(b, 0.005);
  TruthState s0;
  s0.s(kZ) = 0.2;
  plant->reset(s0);
  for (int i = 0; i < 400; ++i) plant->step(Vec4(0, 0, 1, 0), Hover{}, Vec2::Zero());  // 2 s, under the ceiling
  EXPECT_NEAR(plant->truth().s(kZDot), 1.5 * a.control_vz_max, 0.01 * a.control_vz_max);
}

TEST(ModelError, TheLinearPlantsModelIsScaledAndItsDelaysNeverNegative) {
  ModelParams m = *default_params().model;
  m.delay_s = Vec4(0.28, 0.03, 0.12, 0.0);
  const ModelParams early = with_model_error(m, model_error_corner(Vec8::Constant(0.1), 0.05, 0u));
  EXPECT_NEAR(early.K(0), 0.9 * m.K(0), 1e-12);
  EXPECT_NEAR(early.K(7), 0.9 * m.K(7), 1e-12);
  EXPECT_NEAR(early.delay_s(0), 0.23, 1e-12);
  EXPECT_EQ(early.delay_s(1), 0.0);  // 30 ms, 50 ms earlier: no delay, not a negative one
  EXPECT_EQ(early.delay_s(3), 0.0);
  const ModelParams late = with_model_error(m, model_error_corner(Vec8::Constant(0.1), 0.05, 511u));
  EXPECT_NEAR(late.K(3), 1.1 * m.K(3), 1e-12);
  EXPECT_NEAR(late.delay_s(3), 0.05, 1e-12);
  EXPECT_EQ(ModelError{}.describe(), "nominal");
  EXPECT_EQ(model_error_corner(Vec8::Constant(0.2), 0.05, kMixed).describe(),
            "K x1.20 0.80 0.80 1.20 1.20 0.80 0.80 1.20, delays +0.050 s");
}

TEST(ModelError, DrawsAreCornersFixedByTheSeedAndSpreadOverThem) {
  const Vec8 span = Vec8::Constant(0.2);
  EXPECT_EQ(model_error_draw(span, 0.05, 7).k_factor, model_error_draw(span, 0.05, 7).k_factor);
  std::set<std::vector<double>> seen;
  Vec8 highs = Vec8::Zero();
  int late = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    const ModelError e = model_error_draw(span, 0.05, seed);
    seen.insert(std::vector<double>(e.k_factor.data(), e.k_factor.data() + 8));
    for (int i = 0; i < 8; ++i) {
      EXPECT_TRUE(e.k_factor(i) == 1.2 || e.k_factor(i) == 0.8) << e.describe();
      highs(i) += e.k_factor(i) > 1.0;
    }
    late += e.delay_s > 0.0;
  }
  EXPECT_GE(seen.size(), 35u);
  // every K high in some draws and low in others, and the delay both ways
  EXPECT_GT(highs.minCoeff(), 5);
  EXPECT_LT(highs.maxCoeff(), 35);
  EXPECT_GT(late, 5);
  EXPECT_LT(late, 35);
}

TEST(ModelError, TheSpanIsThreeSigmaWhereTheFitIsThatUncertain) {
  ModelParams m = *default_params().model;
  m.sigma_K = ModelGains<double>::Constant(1e-6);
  m.sigma_K->operator()(1) = 0.2 * m.K(1);  // K2 known to 20 %: three sigma is 60 %
  m.sigma_K->operator()(5) = 0.5 * m.K(5);  // 150 %: capped, a K stays positive
  const Vec8 span = model_error_span(m, 0.2);
  EXPECT_NEAR(span(0), 0.2, 1e-12);
  EXPECT_NEAR(span(1), 0.6, 1e-12);
  EXPECT_NEAR(span(5), kModelErrorSpanMax, 1e-12);
  m.sigma_K.reset();
  EXPECT_EQ(model_error_span(m, 0.1), Vec8::Constant(0.1));
}

}  // namespace
}  // namespace colibri::sim
