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
#include "colibri/flight/excitation.hpp"
#include "colibri/flight/latency.hpp"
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

TEST(LatencyHistogram, QuantilesAreASortedRecordsToTheMicrosecondInFixedMemory) {
  flight::LatencyHistogram h;
  EXPECT_EQ(h.quantile(0.5), 0.0);  // empty
  // 1000 cycles of 0.3, 1.3, ..., 999.3 us, in a scrambled order
  for (int i = 0; i < 1000; ++i) h.add(1e-6 * ((i * 7919) % 1000 + 0.3));
  EXPECT_EQ(h.count(), 1000u);
  EXPECT_NEAR(h.quantile(0.5), 499.3e-6, 0.5e-6);   // rank 499 of 0..999, as a sorted record's
  EXPECT_NEAR(h.quantile(0.99), 989.3e-6, 0.5e-6);
  EXPECT_DOUBLE_EQ(h.quantile(1.0), 999.3e-6);      // the largest, exactly
  // One cycle past the last bin: the largest stays exact, and the quantiles below it do not move
  h.add(0.2);
  EXPECT_DOUBLE_EQ(h.max(), 0.2);
  EXPECT_DOUBLE_EQ(h.quantile(1.0), 0.2);
  EXPECT_NEAR(h.quantile(0.5), 499.3e-6, 1.5e-6);
  h.add(-1.0);  // a clock's step back counts as 0, not as an index below the first bin
  EXPECT_EQ(h.count(), 1002u);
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

TEST(EstimateScore, SamplesOnceASecondInUnitsOfTheFiltersOwnCovariance) {
  // GIVEN an estimate 0.1 m off in x and 0.02 rad in yaw (across pi) with variances 0.01 and
  // 0.0001, scored every 5 ms for 3 s
  estimation::FilterState s;
  s.P = estimation::MatF::Identity();
  s.P(kX, kX) = 0.01;
  s.P(kPsi, kPsi) = 1e-4;
  s.x(kX) = 1.1;
  s.x(kPsi) = 3.13;
  TruthState truth;
  truth.s(kX) = 1.0;
  truth.s(kPsi) = 3.15 - 2 * std::numbers::pi;  // 0.02 rad past 3.13, across pi
  EstimateScore score;
  for (int k = 0; k <= 600; ++k) score.add(0.005 * k, s, truth);
  // THEN it took the samples at 0, 1, 2 and 3 s, each 0.1^2 / 0.01 + 0.02^2 / 1e-4 = 5
  const Consistency c = score.nees();
  EXPECT_EQ(c.n, 4u);
  EXPECT_NEAR(c.mean, 5.0, 1e-4);
  EXPECT_NEAR(score.per_state()(kX), 1.0, 1e-9);
  EXPECT_NEAR(score.per_state()(kPsi), 4.0, 1e-4);
  EXPECT_EQ(score.per_state()(kY), 0.0);
  EXPECT_NEAR(c.mean_hi, 8 + 1.96 * std::sqrt(16.0 / 4.0), 1e-12);
}

TEST(LogRow, CarriesTheFixAndTheTruthOnlyWhenThereAreSome) {
  const NavSample nav = nav_at(2.5);
  const Vec4 u(0.1, -0.2, 0.3, -0.4), ref(1, 2, 3, 0.5);
  Vec8 est = Vec8::Constant(0.7);
  const std::optional<VisualFix> fix = VisualFix{2.45, 0.9, 1.1};
  const std::optional<TruthState> none;
  const std::string ev = "push";
  const std::optional<NavLinkInfo> link = NavLinkInfo{17, 2.503, "flying"};
  const std::optional<double> heading = 0.31, no_heading;
  const LogRow r = log_row({nav, u, est, &ref, fix, heading, none, ev, link});
  EXPECT_EQ(r.t, 2.5);
  EXPECT_EQ(r.u, u);
  EXPECT_TRUE(r.has_vis);
  EXPECT_EQ(r.vis.t_capture, 2.45);
  EXPECT_EQ(r.vis_yaw, heading);
  EXPECT_TRUE(r.has_est && r.has_ref);
  EXPECT_FALSE(r.has_gt);
  EXPECT_EQ(r.event, "push");
  EXPECT_TRUE(r.has_link);
  EXPECT_EQ(r.seq, 17u);
  EXPECT_EQ(r.t_rx, 2.503);
  EXPECT_EQ(r.state, "flying");
  const LogRow plain = log_row({nav, u, est, &ref, std::nullopt, no_heading, none, ev, std::nullopt});
  EXPECT_FALSE(plain.has_vis);
  EXPECT_FALSE(plain.has_link);
  // A brake cycle after the mission: estimate and command, no reference.
  const LogRow brake = log_row({nav, u, est, nullptr, std::nullopt, no_heading, none, ev, std::nullopt});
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
    Vec8 d = e.state().eq5() - r.est;
    d(kPsi) = wrap_angle(d(kPsi));
    worst = std::max(worst, d.cwiseAbs().maxCoeff());
  }
  // THEN every estimate is the flight's, to the log's nine digits
  EXPECT_GT(fixes, 400u);
  EXPECT_LT(worst, 1e-5);
}

}  // namespace
}  // namespace colibri::flight

namespace colibri::flight {
namespace {

ExcitationOptions excite_options() {
  ExcitationOptions o;
  o.amplitude = 0.4;
  o.yaw_field_rad = 0.3;
  o.seed = 7;
  return o;
}

TEST(Excitation, SettlesRunsPausesResumesAndEndsBeforeTheTail) {
  ExcitationOptions o = excite_options();
  o.hold_gain = 0.6;
  Excitation e(o, 30.0);
  std::vector<std::pair<double, std::string>> events;
  double largest = 0.0;
  for (double t = 0.0; t < 30.0; t += 0.005) {
    const bool hover = t >= 12.0 && t < 14.0;     // the safety hovers
    const double since_fix = t >= 20.0 && t < 22.0 ? t - 20.0 : 0.0;  // the mark lost for 2 s
    const Excitation::Step s = e.at(t, Vec8::Zero(), Vec4::Zero(), hover, since_fix);
    if (!s.event.empty()) events.emplace_back(t, s.event);
    if (t < 5.0 || hover || (t >= 21.0 && t < 22.0) || t >= 27.0) {
      EXPECT_EQ(s.u, Vec4::Zero()) << "t " << t;
    }
    largest = std::max(largest, s.u.cwiseAbs().maxCoeff());
  }
  EXPECT_DOUBLE_EQ(largest, 0.4);
  ASSERT_EQ(events.size(), 6u);
  EXPECT_NEAR(events[0].first, 5.0, 0.006);
  EXPECT_EQ(events[0].second, "excite: on, seed 7, amplitude 0.400, hold gain 0.60, within 0.80 m, 0.40 m in z and 0.300 rad in yaw");
  EXPECT_EQ(events[1].second, "excite: paused, the safety hovers");
  EXPECT_NEAR(events[1].first, 12.0, 0.006);
  EXPECT_EQ(events[2].second, "excite: resumed");
  EXPECT_EQ(events[3].second, "excite: paused, no visual fix for 1.0 s");
  EXPECT_NEAR(events[3].first, 21.0, 0.006);
  EXPECT_EQ(events[4].second, "excite: resumed");
  EXPECT_NEAR(events[4].first, 22.0, 0.006);
  EXPECT_EQ(events[5].second, "excite: off, holding before landing");
  EXPECT_NEAR(events[5].first, 27.0, 0.006);
  EXPECT_NEAR(e.excited_s(), 30.0 - 5.0 - 3.0 - 2.0 - 1.0, 0.03);
}

TEST(Excitation, HoldGainScalesEveryAxisAtTheSameDamping) {
  const ControllerParams c = default_params().controller.value();
  const ControllerParams h = hold_gains(c, 0.5);
  for (int a = 0; a < 4; ++a) {
    EXPECT_NEAR(h.kp(a), 0.25 * c.kp(a), 1e-12);
    EXPECT_NEAR(h.kd(a), 0.5 * c.kd(a), 1e-12);
    EXPECT_NEAR(h.kd(a) / std::sqrt(h.kp(a)), c.kd(a) / std::sqrt(c.kp(a)), 1e-12);
  }
}

TEST(Excitation, PastALimitEveryLevelPushesBack) {
  // Each case: the estimate (world frame) whose projection 0.3 s ahead is past one channel's
  // limit, the channel, and the sign its levels must take.
  struct Case {
    Vec8 x;
    int channel;
    double sign;
  };
  Vec8 ahead_x = Vec8::Zero(), moving_y = Vec8::Zero(), turned = Vec8::Zero(), high = Vec8::Zero(), rotated = Vec8::Zero();
  ahead_x(kX) = 0.9;                         // 0.1 m past the 0.8 m wander
  moving_y(kY) = 0.5, moving_y(kYDot) = 1.2;  // 0.5 m now, 0.86 m projected
  turned(kPsi) = -0.25, turned(kPsiDot) = -0.3;  // -0.34 rad projected, past the 0.3 rad field
  high(kZ) = 0.45;                            // above the hold, past 0.4 m
  rotated(kY) = 0.9, rotated(kPsi) = std::numbers::pi / 2;  // facing +y: the offset is along x_b
  const std::vector<Case> cases = {{ahead_x, 0, -1.0}, {moving_y, 1, -1.0}, {turned, 3, 1.0}, {high, 2, -1.0}, {rotated, 0, -1.0}};
  for (std::size_t c = 0; c < cases.size(); ++c) {
    Excitation e(excite_options(), 200.0);
    int back = 0, away = 0;
    for (double t = 5.0; t < 190.0; t += 0.005) {
      const Excitation::Step s = e.at(t, cases[c].x, Vec4(0.0, 0.0, 0.0, 0.0), false, 0.0);
      if (t < 5.01) continue;  // the first level, drawn before the guard saw the estimate, is dropped
      (s.u(cases[c].channel) * cases[c].sign > 0.0 ? back : away)++;
    }
    EXPECT_EQ(away, 0) << "case " << c;
    EXPECT_GT(back, 30000) << "case " << c;
  }
}

TEST(Excitation, TheMarksFieldIsWhereEveryBlobStaysInTheImage) {
  const Params p = default_params();
  const Vec4 hold(0.0, 0.0, 1.2, 0.0);
  const double f = mark_yaw_field(p, hold);
  // 2.4 m from the mark, the camera's half-fields to the middle 80 % are 0.41 and 0.44 rad; the
  // mark's half-width takes about 0.075 of them.
  EXPECT_GT(f, 0.28);
  EXPECT_LT(f, 0.34);
  const CameraParams& cam = *p.camera;
  const MarkerParams& mark = *p.marker;
  // Turned 0.1 rad towards the nearer edge, 0.1 rad less is left (the mark sits right of the
  // image's centre, cx = 331 of 640: turning left brings it to the right edge first).
  EXPECT_NEAR(mark_yaw_field(cam, mark, hold.head<3>(), 0.1), f - 0.1, 0.0051);
  EXPECT_GT(mark_yaw_field(cam, mark, hold.head<3>(), -0.1), f - 0.1 + 0.01);
  EXPECT_EQ(mark_yaw_field(cam, mark, hold.head<3>(), f + 0.02), 0.0);
  // Facing away from the mark: no field, and an identification flight is refused.
  EXPECT_EQ(mark_yaw_field(cam, mark, hold.head<3>(), 3.0), 0.0);
  EXPECT_THROW(mark_yaw_field(p, Vec4(0.0, 0.0, 1.2, 3.0)), InputError);
  Params bare = p;
  bare.camera.reset();
  EXPECT_THROW(mark_yaw_field(bare, hold), InputError);
}

}  // namespace
}  // namespace colibri::flight
