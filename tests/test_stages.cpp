// The flight loop's stages, each alone: the estimator, the safety, the tracking score and the
// log row; and the estimator driven over a flown log as the filter tuning drives it.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "colibri/core/angles.hpp"
#include "colibri/core/error.hpp"
#include "colibri/estimation/estimator.hpp"
#include "colibri/flight/safety.hpp"
#include "colibri/flight/tracking.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/simflight/simulate.hpp"
#include "test_helpers.hpp"

namespace colibri::flight {
namespace {

using colibri::testing::TempDir;

Params identified() { return read_params(std::filesystem::path(COLIBRI_SOURCE_DIR) / "datasets" / "ardrone_model.yaml"); }

NavSample nav_at(double t, double yaw = 0.0) {
  NavSample n;
  n.t = t;
  n.yaw = yaw;
  n.z = 1.0;
  return n;
}

TEST(Safety, HoversOnALostEstimateResumesAndLandsWhenItLasts) {
  SafetyOptions o;
  o.max_position_std = 0.5;
  o.land_after_hover_s = 2.0;
  Safety s(o);
  const Vec8 x = Vec8::Zero();
  // a good estimate flies on
  SafetyVerdict v = s.check(0.0, x, 0.1);
  EXPECT_FALSE(v.hover);
  EXPECT_TRUE(v.event.empty());
  // above the limit: hover, said once
  v = s.check(1.0, x, 0.6);
  EXPECT_TRUE(v.lost);
  EXPECT_TRUE(v.hover);
  EXPECT_EQ(v.event.rfind("hover: position std 0.6", 0), 0u) << v.event;
  v = s.check(1.5, x, 0.6);
  EXPECT_TRUE(v.event.empty());
  EXPECT_TRUE(v.end.empty());
  // recovered: resume, and the hover's clock starts again
  v = s.check(2.0, x, 0.4);
  EXPECT_FALSE(v.hover);
  EXPECT_EQ(v.event, "resume: estimate recovered");
  s.check(3.0, x, 0.7);
  EXPECT_TRUE(s.check(4.9, x, 0.7).end.empty());
  v = s.check(5.0, x, 0.7);  // 2 s after this hover began
  EXPECT_EQ(v.end, "hovered 2.0 s on a lost estimate: land");
  EXPECT_EQ(s.hovers(), 5u);
}

TEST(Safety, TheLandingWatchTellsOnceWhenTheDroneDriftsOutOfTheBoxSideways) {
  // GIVEN a landing from (0.8031, 0) m heading +x (yaw 0), drifting forward at 0.2 m/s as it descends
  LandingWatch w(Box{Vec3(-1, -1, 0.2), Vec3(1, 1, 2)}, Vec2(0.8031, 0.0));
  std::vector<std::string> told;
  for (int i = 0; i <= 400; ++i) {  // 2 s at 200 Hz
    NavSample n;
    n.t = 0.005 * i;
    n.vx_b = 0.2;
    n.z = 1.0 - 0.4 * n.t;  // under the box's floor from 2 s on: a landing, not a fault
    if (std::string e = w.add(n); !e.empty()) told.push_back(std::to_string(n.t) + " " + e);
  }
  // THEN it tells once, when the dead reckoning crosses x = 1 m (0.9845 s in)
  ASSERT_EQ(told.size(), 1u);
  EXPECT_EQ(told[0], "0.985000 landing outside the box at (1.00, 0.00, 0.61) m, dead reckoned");
}

TEST(Safety, ANonFiniteEstimateHoversAndLeavingTheBoxEndsTheFlight) {
  SafetyOptions o;
  o.box = Box{Vec3(-1, -1, 0.2), Vec3(1, 1, 2)};
  Safety s(o);
  Vec8 x = Vec8::Zero();
  x(kZ) = 1.0;
  EXPECT_FALSE(s.check(0.0, x, 0.1).hover);
  Vec8 broken = x;
  broken(kXDot) = std::nan("");
  const SafetyVerdict nan = s.check(0.1, broken, 0.1);
  EXPECT_TRUE(nan.lost);
  EXPECT_EQ(nan.event, "hover: non-finite estimate");
  EXPECT_TRUE(nan.end.empty());  // a non-finite estimate is not outside the box
  x(kY) = 1.25;
  const SafetyVerdict out = s.check(0.2, x, 0.1);
  EXPECT_TRUE(out.hover);
  EXPECT_FALSE(out.lost);
  EXPECT_EQ(out.end, "outside the box at (0.00, 1.25, 1.00) m: land");
  // the box's faces are inside
  Safety edge(o);
  x(kY) = 1.0;
  EXPECT_TRUE(edge.check(0.0, x, 0.1).end.empty());
}

TEST(Safety, OptionsNameWhatIsWrong) {
  SafetyOptions o;
  o.box = Box{Vec3(0, 0, 0), Vec3(1, -1, 1)};
  EXPECT_THROW(o.validate(), InputError);
  o.box.reset();
  o.max_position_std = 0.0;
  EXPECT_THROW(o.validate(), InputError);
}

TEST(TrackingScore, RmseAndMaxPerAxisWithTheYawWrapped) {
  TrackingScore s;
  TruthState t;
  t.s(kPsi) = std::numbers::pi - 0.1;
  s.add(Vec4(0.3, 0.0, 0.0, -std::numbers::pi + 0.1), t, false);  // yaw 0.2 rad apart across +-pi
  t.s(kPsi) = 0.0;
  s.add(Vec4(-0.1, 0.0, 0.4, 0.0), t, true);
  EXPECT_NEAR(s.rmse()(0), std::sqrt((0.09 + 0.01) / 2), 1e-12);
  EXPECT_NEAR(s.rmse()(2), std::sqrt(0.16 / 2), 1e-12);
  EXPECT_NEAR(s.rmse()(3), std::sqrt(0.04 / 2), 1e-9);
  EXPECT_NEAR(s.max()(0), 0.3, 1e-12);
  EXPECT_EQ(s.cycles(), 2u);
  EXPECT_EQ(s.saturated(), 1u);
  EXPECT_EQ(TrackingScore{}.rmse(), Vec4::Zero());
}

TEST(LogRow, CarriesTheFixAndTheTruthOnlyWhenThereAreSome) {
  const NavSample nav = nav_at(2.5);
  const Vec4 u(0.1, -0.2, 0.3, -0.4), ref(1, 2, 3, 0.5);
  Vec8 est = Vec8::Constant(0.7);
  const std::optional<VisualFix> fix = VisualFix{2.45, 0.9, 1.1};
  const std::optional<TruthState> none;
  const std::string ev = "push";
  const std::optional<NavLinkInfo> link = NavLinkInfo{17, 2.503, "flying"};
  const LogRow r = log_row({nav, u, est, &ref, fix, none, ev, link});
  EXPECT_EQ(r.t, 2.5);
  EXPECT_EQ(r.u, u);
  EXPECT_TRUE(r.has_vis);
  EXPECT_EQ(r.vis.t_capture, 2.45);
  EXPECT_TRUE(r.has_est && r.has_ref);
  EXPECT_FALSE(r.has_gt);
  EXPECT_EQ(r.event, "push");
  EXPECT_TRUE(r.has_link);
  EXPECT_EQ(r.seq, 17u);
  EXPECT_EQ(r.t_rx, 2.503);
  EXPECT_EQ(r.state, "flying");
  const LogRow plain = log_row({nav, u, est, &ref, std::nullopt, none, ev, std::nullopt});
  EXPECT_FALSE(plain.has_vis);
  EXPECT_FALSE(plain.has_link);
  // A brake cycle after the mission: estimate and command, no reference.
  const LogRow brake = log_row({nav, u, est, nullptr, std::nullopt, none, ev, std::nullopt});
  EXPECT_TRUE(brake.has_est);
  EXPECT_FALSE(brake.has_ref);
}

TEST(Estimator, StartsMovingAtTheNavdataVelocityRotatedIntoTheWorld) {
  const Params p = identified();
  estimation::Estimator e(*p.filter, {}, *p.model);
  EXPECT_FALSE(e.started());
  NavSample n = nav_at(3.0, std::numbers::pi / 2);
  n.vx_b = 0.4;  // forward, heading +y
  e.start(n, Vec2(1.0, -2.0));
  EXPECT_TRUE(e.started());
  EXPECT_EQ(e.state().x(kX), 1.0);
  EXPECT_EQ(e.state().x(kY), -2.0);
  EXPECT_NEAR(e.state().x(kXDot), 0.0, 1e-12);
  EXPECT_NEAR(e.state().x(kYDot), 0.4, 1e-12);
  EXPECT_EQ(e.state().t, 3.0);
}

TEST(Estimator, TheAttitudeAtCaptureIsTheNewestSampleNotAfterIt) {
  const Params p = identified();
  estimation::Estimator e(*p.filter, {}, *p.model);
  EXPECT_EQ(e.attitude_at(1.0).t, 0.0);  // nothing yet
  e.start(nav_at(1.0), Vec2::Zero());
  for (int i = 0; i < 5; ++i) {
    NavSample n = nav_at(1.0 + 0.005 * i);
    n.roll = 0.01 * i;
    e.add_navdata(n);
  }
  EXPECT_DOUBLE_EQ(e.attitude_at(1.012).roll, 0.02);  // the sample of 1.010
  EXPECT_DOUBLE_EQ(e.attitude_at(1.015).roll, 0.03);
  EXPECT_DOUBLE_EQ(e.attitude_at(0.5).roll, 0.04);  // older than all kept: the newest
}

TEST(Estimator, WithoutMarkHeadingsTheYawGoesInAsReported) {
  const Params p = identified();
  estimation::Estimator on(*p.filter, {}, *p.model);
  EXPECT_EQ(on.corrected_yaw(0.3), 0.3);
  // twenty mark headings 0.05 rad below the navdata's: the offset corrects by about that
  for (int i = 0; i < 20; ++i) on.add_mark_heading(0.1 * i, 0.3, 0.25);
  EXPECT_NEAR(on.corrected_yaw(0.3), 0.25, 1e-6);
  estimation::EstimatorOptions off_o;
  off_o.heading_bias = false;
  estimation::Estimator off(*p.filter, off_o, *p.model);
  for (int i = 0; i < 20; ++i) off.add_mark_heading(0.1 * i, 0.3, 0.25);
  EXPECT_EQ(off.corrected_yaw(0.3), 0.3);
}

TEST(Estimator, DrivenOverAFlownLogItGivesTheFlightsOwnEstimates) {
  // GIVEN a geometric-fix circle flown through fly() (no mark headings: the offset stays zero)
  TempDir dir;
  const Params p = identified();
  const auto m = missions::builtin("circle");
  FlightOptions o;
  o.duration_s = 20.0;
  simflight::SimulateOptions so;
  so.render = false;
  so.seed = 3;
  const auto path = dir / "circle.csv";
  LogWriter w(path, flight_log_groups());
  simflight::simulate_mission(p, *m, so, o, &w);
  w.close();
  const FlightLog log = read_log(path);
  // WHEN the estimator is driven over the log's rows as the filter tuning's replay does
  estimation::Estimator e(*p.filter, o.estimator, *p.model);
  e.start(log.rows.front().nav, m->at(0.0).x.head<2>());
  double worst = 0.0;
  std::size_t fixes = 0;
  for (const LogRow& r : log.rows) {
    if (r.has_vis) {
      e.add_fix(r.vis);
      ++fixes;
    }
    e.add_navdata(r.nav);
    e.sent(r.t, r.u);
    Vec8 d = e.state().x - r.est;
    d(kPsi) = wrap_angle(d(kPsi));
    worst = std::max(worst, d.cwiseAbs().maxCoeff());
  }
  // THEN every estimate is the flight's, to the log's nine digits
  EXPECT_GT(fixes, 400u);
  EXPECT_LT(worst, 1e-5);
}

}  // namespace
}  // namespace colibri::flight
