// Identification round trips on the linear plant: every K within 2 % and every delay within one
// sample period; with altitude outliers, within 5 % thanks to the robust loss.
#include <gtest/gtest.h>

#include <cmath>

#include "colibri/core/error.hpp"
#include "colibri/ident/identify.hpp"
#include "colibri/sim/excite.hpp"
#include "test_helpers.hpp"

namespace colibri {
namespace {

using colibri::testing::TempDir;

FlightLog excitation_flight(const ModelParams& truth, std::uint64_t seed, double outlier_probability, const TempDir& dir) {
  Params p = default_params();
  p.model = truth;
  p.sim->navdata.altitude_outlier_probability = outlier_probability;
  sim::SimOptions o;
  o.plant = sim::PlantKind::kLinear;
  o.seed = seed;
  o.wind = false;
  sim::Simulator simulator(p, o);
  sim::ExciteOptions eo;
  eo.duration_s = 180.0;
  const auto path = dir / ("flight" + std::to_string(seed) + ".csv");
  LogWriter w(path, sim::excitation_log_groups());
  sim::fly_excitation(simulator, eo, seed, w);
  w.close();
  return read_log(path);
}

ModelParams default_truth() {
  ModelParams m = *default_params().model;
  m.delay_s = Vec4(0.10, 0.08, 0.05, 0.12);
  return m;
}

ModelParams other_truth() {
  ModelParams m;
  m.K << 2.0, 0.8, 1.8, 1.2, 1.5, 3.5, 4.0, 2.5;
  m.delay_s = Vec4(0.2, 0.15, 0.03, 0.07);
  return m;
}

void expect_close(const ident::IdentResult& r, const ModelParams& truth, double k_tol) {
  for (int i = 0; i < 8; ++i)
    EXPECT_NEAR(r.model.K(i) / truth.K(i), 1.0, k_tol) << "K" << i + 1 << " = " << r.model.K(i) << ", truth " << truth.K(i)
                                                       << " (sigma " << r.sigma_K[static_cast<std::size_t>(i)] << ")";
  for (int a = 0; a < 4; ++a)
    EXPECT_LE(std::abs(r.model.delay_s(a) - truth.delay_s(a)), 0.005 + 1e-9)
        << "delay of axis " << a << " = " << r.model.delay_s(a) << ", truth " << truth.delay_s(a);
}

class RoundTrip : public ::testing::TestWithParam<int> {};

TEST_P(RoundTrip, EveryKWithinTwoPercentAndEveryDelayWithinOneSample) {
  TempDir dir;
  const ModelParams truth = GetParam() == 0 ? default_truth() : other_truth();
  const FlightLog log = excitation_flight(truth, 3, 0.0, dir);
  const auto r = ident::identify({log}, ident::IdentOptions{});
  expect_close(r, truth, 0.02);
  for (const auto& f : r.train) EXPECT_GT(f.nrmse_fit_pct, 50.0);
  for (int i = 0; i < 8; ++i) EXPECT_GT(r.sigma_K[static_cast<std::size_t>(i)], 0.0);
}

TEST_P(RoundTrip, AltitudeOutliersAreHandledByTheRobustLoss) {
  TempDir dir;
  const ModelParams truth = GetParam() == 0 ? default_truth() : other_truth();
  const FlightLog log = excitation_flight(truth, 4, 0.01, dir);
  const auto r = ident::identify({log}, ident::IdentOptions{});
  expect_close(r, truth, 0.05);
}

INSTANTIATE_TEST_SUITE_P(Sets, RoundTrip, ::testing::Values(0, 1),
                         [](const auto& i) { return i.param == 0 ? std::string("paper") : std::string("other"); });

TEST(Ident, RefusesAnAxisThatIsNotExcited) {
  TempDir dir;
  FlightLog log = excitation_flight(default_truth(), 5, 0.0, dir);
  for (auto& r : log.rows) r.u(2) = 0.01;  // u_z held constant
  try {
    ident::identify({log}, ident::IdentOptions{});
    FAIL();
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("axis u_z is not excited"), std::string::npos) << m;
    EXPECT_NE(m.find("command standard deviation"), std::string::npos) << m;
    EXPECT_NE(m.find("sign changes"), std::string::npos) << m;
  }
}

TEST(Ident, SegmentsNeverSpanAGap) {
  FlightLog log;
  for (int i = 0; i < 100; ++i) {
    LogRow r;
    r.t = i < 50 ? i * 0.005 : 1.0 + i * 0.005;  // a 0.75 s hole after row 49
    r.nav.yaw = 3.1 + 0.002 * i;                  // crosses +pi: unwrapped, not wrapped
    r.nav.yaw = wrap_angle(r.nav.yaw);
    log.rows.push_back(r);
  }
  const auto segs = ident::make_segments({log}, 0.0, 1.5, 10);
  ASSERT_EQ(segs.size(), 2u);
  EXPECT_EQ(segs[0].t.size(), 50u);
  EXPECT_NEAR(segs[1].yaw.back() - segs[1].yaw.front(), 0.002 * 49, 1e-9);
}

}  // namespace
}  // namespace colibri
