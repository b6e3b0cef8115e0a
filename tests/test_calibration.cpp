// The statistics the simulator is calibrated on, on flights whose answers are known, and on the
// real fixtures.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "colibri/calibration/calibrate.hpp"
#include "colibri/calibration/statistics.hpp"
#include "colibri/core/error.hpp"
#include "colibri/importers/table.hpp"
#include "colibri/sim/params.hpp"
#include "test_helpers.hpp"

namespace colibri::calibration {
namespace {

// v' = k u(t - d) - v / tau with pulses of +-0.5 every 1.5 s, sent with the rows (about 30 Hz
// with jitter), integrated at 1 ms; the velocity sits in gt_vz (axis 2).
FlightLog first_order_run(double k, double tau, double delay) {
  FlightLog log;
  log.source = "synthetic";
  log.groups.gt = true;
  std::vector<double> times;
  for (double t = 0.0; t < 12.0; t += 0.033 * (1.0 + 0.4 * std::sin(1.7 * static_cast<double>(times.size()))))
    times.push_back(t);
  auto sent = [&](double t) {  // the command of the last row at or before t
    const auto it = std::upper_bound(times.begin(), times.end(), t + 1e-9);
    const double row_t = it == times.begin() ? 0.0 : *(it - 1);
    return static_cast<int>(std::floor(row_t / 1.5)) % 2 ? -0.5 : 0.5;
  };
  double v = 0.0;
  std::size_t next = 0;
  for (int ms = 0; next < times.size(); ++ms) {
    const double t = 0.001 * ms;
    if (t >= times[next] - 1e-9) {
      LogRow r;
      r.t = times[next++];
      r.u = Vec4(0, 0, sent(r.t), 0);
      r.has_gt = true;
      r.gt(kZDot) = v;
      log.rows.push_back(r);
    }
    v += 0.001 * (k * sent(t - delay) - v / tau);
  }
  return log;
}

TEST(Calibration, APulseFitFindsAKnownFirstOrderAxis) {
  const FlightLog log = first_order_run(2.0, 0.4, 0.2);
  EXPECT_EQ(pulsed_axis(log), 2);
  const PulseFit f = fit_pulse(log, 2);
  EXPECT_NEAR(f.accel_gain, 2.0, 0.12);
  EXPECT_NEAR(f.steady_gain, 0.8, 0.04);
  EXPECT_NEAR(f.tau_s, 0.4, 0.05);  // the grid's points are 11 % apart
  EXPECT_NEAR(f.delay_s, 0.2, 0.011);
  EXPECT_GT(f.fit_pct, 95.0);
}

TEST(Calibration, ARunOfTwoChannelsIsNotAPulseRun) {
  FlightLog log = first_order_run(2.0, 0.4, 0.2);
  log.rows[10].u(3) = 0.1;
  EXPECT_THROW(pulsed_axis(log), InputError);
}

// 40 s at 200 Hz at 0.8 m: a slow 8 s wave of 3 cm and a fast 0.5 s one of 1 cm in the height,
// sonar and velocity errors that alternate, a constant 0.01 m/s navdata bias along x_b.
TEST(Calibration, HoverStatisticsOfAKnownHover) {
  FlightLog log;
  log.source = "synthetic";
  log.groups.gt = true;
  const double psi = 0.7;
  for (int i = 0; i <= 8000; ++i) {
    LogRow r;
    r.t = 0.005 * i;
    r.has_gt = true;
    r.gt(kZ) = 0.8 + 0.03 * std::sin(2 * std::numbers::pi * r.t / 8.0) + 0.01 * std::sin(2 * std::numbers::pi * r.t / 0.5);
    r.gt(kPsi) = psi;
    const double sign = i % 2 ? 1.0 : -1.0;
    r.nav.z = r.gt(kZ) + 0.005 * sign + (i == 4000 ? 0.3 : 0.0);
    r.nav.vx_b = 0.01 + 0.04 * sign;
    r.nav.vy_b = -0.04 * sign;
    r.nav.yaw = psi;
    r.nav.t = r.t;
    log.rows.push_back(r);
  }
  const HoverStats s = hover_statistics(log);
  EXPECT_NEAR(s.t0, 2.0, 0.01);
  EXPECT_NEAR(s.t1, 40.0, 1e-9);
  EXPECT_NEAR(s.z_std, std::hypot(0.03, 0.01) / std::sqrt(2.0), 0.001);
  // A 2 s average keeps 0.90 of the 8 s wave (sin(pi / 4) / (pi / 4)) and none of the fast one.
  EXPECT_NEAR(s.z_slow_std, 0.9003 * 0.03 / std::sqrt(2.0), 0.0012);
  EXPECT_NEAR(s.z_fast_std, std::hypot(0.01, 0.0997 * 0.03) / std::sqrt(2.0), 0.0008);
  EXPECT_NEAR(s.sonar_error_std, 0.005, 1e-4);  // the 0.3 m echo left out
  EXPECT_NEAR(s.velocity_error_std, 0.04, 1e-3);
  EXPECT_NEAR(s.velocity_frame_yaw, 0.0, 1e-9);
  EXPECT_NEAR(s.dead_reckoning_per_min, 0.6, 0.01);  // the bias, 0.01 m/s for a minute
  EXPECT_NEAR(s.heading_turn_std, 0.0, 1e-12);
}

std::filesystem::path map_path(const char* name) { return std::filesystem::path(COLIBRI_SOURCE_DIR) / "datasets/maps" / name; }

FlightLog import_flight(const std::filesystem::path& fx, const std::string& flight, const char* nav_map, const char* truth_map) {
  using namespace importers;
  const FlightLog log = to_log(apply_map(read_table(fx / "flights" / (flight + "_ardrone_navdata.csv")),
                                         read_map(map_path(nav_map), TableMap::Role::kLog)));
  const Mapped truth =
      apply_map(read_table(fx / "flights" / (flight + "_optitrack.csv")), read_map(map_path(truth_map), TableMap::Role::kTruth));
  return add_truth(log, truth, align_altitude(log, truth, 10.0, 0.9).offset_s);
}

TEST(Calibration, RealHoverFlightAndPulseRuns) {
  const auto fx = colibri::testing::fixtures_dir();
  if (fx.empty()) GTEST_SKIP() << "no ../shared/fixtures/ardrone: the real flights are not here";
  const HoverStats h = hover_statistics(import_flight(fx, "expData10_29_25", "tudcor_navdata_m.yaml", "tudcor_optitrack.yaml"));
  EXPECT_NEAR(h.z_std, 0.0448, 0.001);
  EXPECT_NEAR(h.z_slow_std, 0.0294, 0.001);
  EXPECT_NEAR(h.z_fast_std, 0.0272, 0.001);
  EXPECT_NEAR(h.sonar_error_std, 0.0067, 0.0005);
  EXPECT_NEAR(h.velocity_error_std, 0.064, 0.002);
  EXPECT_NEAR(h.dead_reckoning_per_min, 0.60, 0.03);
  EXPECT_NEAR(h.velocity_frame_yaw, 0.0, 0.02);  // its rigid body heads where the drone does
  const importers::TableMap pulse_map = importers::read_map(map_path("neroufv_pulse.yaml"), importers::TableMap::Role::kLog);
  for (const auto& entry : std::filesystem::directory_iterator(fx / "pulses")) {
    const FlightLog log = importers::to_log(importers::apply_map(importers::read_table(entry.path()), pulse_map));
    const int axis = pulsed_axis(log);
    const PulseFit f = fit_pulse(log, axis);
    const std::string name = entry.path().filename().string();
    // The fixtures' README, each run alone: pitch 7.1 and roll 5.8 m/s^2, gaz 0.88 m/s and yaw
    // 2.0 rad/s per unit.
    const double expected[] = {7.1, 5.8, 0.83, 1.95}, tolerance[] = {0.4, 0.4, 0.06, 0.1};
    const std::size_t a = static_cast<std::size_t>(axis);
    EXPECT_NEAR(axis < 2 ? f.accel_gain : f.steady_gain, expected[a], tolerance[a]) << name;
    EXPECT_GT(f.fit_pct, 50.0) << name;
  }
}

// The default simulator against every real log of the fixtures: each held statistic's seed median
// inside the real band, but the one row the paper's group and this lab disagree on
// (docs/simulator.md, "Presets").
TEST(Calibration, TheDefaultSimulatorLiesInsideTheRealBands) {
  const auto fx = colibri::testing::fixtures_dir();
  if (fx.empty()) GTEST_SKIP() << "no ../shared/fixtures/ardrone: the real flights are not here";
  const std::vector<FlightLog> hovers{
      import_flight(fx, "expData7_24_8", "tudcor_navdata_mm.yaml", "tudcor_optitrack_7_24_8.yaml"),
      import_flight(fx, "expData10_29_25", "tudcor_navdata_m.yaml", "tudcor_optitrack.yaml")};
  const importers::TableMap pulse_map = importers::read_map(map_path("neroufv_pulse.yaml"), importers::TableMap::Role::kLog);
  std::vector<FlightLog> pulses;
  for (const auto& entry : std::filesystem::directory_iterator(fx / "pulses"))
    pulses.push_back(importers::to_log(importers::apply_map(importers::read_table(entry.path()), pulse_map)));
  const Calibration c = calibrate(sim::with_default_sim(default_params()), hovers, pulses, CalibrationOptions{});
  std::size_t held = 0;
  for (const Statistic& s : c.rows) {
    if (!s.checked) continue;
    ++held;
    if (s.name == "u_vx to vx: acceleration per unit") {
      EXPECT_FALSE(s.inside()) << "the paper's K1 and the pitch pulse run agree now: hold this row again";
      continue;
    }
    EXPECT_TRUE(s.inside()) << s.name << ": simulated median " << s.simulated_median() << " outside " << s.lo() << " - "
                            << s.hi();
  }
  EXPECT_EQ(held, 13u);
}

}  // namespace
}  // namespace colibri::calibration
