// The whole runtime flying the paper's experiments against the `ardrone` plant (default noise,
// gusts, latencies), with the model identification finds (datasets/ardrone_model.yaml) and the
// hand-set gains and covariances of the default parameter file; figures are means over seeds 1-5.
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <optional>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <stdexcept>
#include <string>

#include "colibri/core/params.hpp"
#include "colibri/report/flight_figures.hpp"
#include "colibri/report/paper.hpp"
#include "colibri/flight/runtime.hpp"
#include "colibri/simflight/simulate.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/sim/params.hpp"
#include "colibri/sim/random.hpp"
#include "test_helpers.hpp"

namespace colibri::flight {
namespace {

using colibri::testing::TempDir;
using report::analyse;
using report::FlightFigures;
using simflight::SimLanding;
using simflight::simulate_mission;
using simflight::SimulateOptions;

Params identified() { return read_params(std::filesystem::path(COLIBRI_SOURCE_DIR) / "datasets" / "ardrone_model.yaml"); }

// Flies through the whole runtime: rendered camera images and the marker vision, unless
// `render` is false (the simulator's geometric fixes).
FlightLog fly_log(const Params& p, const std::string& mission, std::uint64_t seed, const FlightOptions& o,
                  const TempDir& dir, bool render = true, SimLanding* landing = nullptr) {
  const auto m = missions::load(mission);
  const auto path = dir / (mission + std::to_string(seed) + ".csv");
  LogWriter w(path, flight_log_groups());
  SimulateOptions so;
  so.seed = seed;
  so.render = render;
  FlightOptions oo = o;
  if (oo.duration_s <= 0) oo.duration_s = m->duration();
  simulate_mission(p, *m, so, oo, &w, landing);
  w.close();
  return read_log(path);
}

FlightLog fly_log(const std::string& mission, std::uint64_t seed, const FlightOptions& o, const TempDir& dir,
                  bool render = true, SimLanding* landing = nullptr) {
  return fly_log(identified(), mission, seed, o, dir, render, landing);
}

// The filter holding the horizontal and vertical disturbance, with the smaller white acceleration
// noise that lets those states, not the noise, explain a steady push; the controller cancels them
// and predicts over every delay (docs/runtime.md, "Cancelling the disturbance").
Params with_disturbance_states(Params p) {
  FilterParams& f = *p.filter;
  f.disturbance_xy = 2.0;
  f.disturbance_z = 10.0;
  f.process_accel.head<2>().setConstant(0.5);
  f.process_accel(2) = 0.05;
  return p;
}
FlightOptions cancelling(FlightOptions o) {
  o.delay_compensation = parse_delay_compensation("all");
  return o;
}

// The room the circle (radius 1 m, at 1.2 m) is flown in: 0.5 m to spare.
Box circle_box() { return Box{Vec3(-1.5, -1.5, 0.2), Vec3(1.5, 1.5, 2.5)}; }

FlightOptions mission_length() {
  FlightOptions o;
  o.duration_s = -1;  // the mission's own
  return o;
}

// Mean over seeds 1-5 of the per-axis tracking RMSE against truth after 5 s.
Vec4 mean_tracking_rmse(const std::string& mission, const FlightOptions& o, const TempDir& dir) {
  Vec4 sum = Vec4::Zero();
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const FlightFigures f = analyse(fly_log(mission, seed, o, dir), 5.0);
    for (int a = 0; a < 4; ++a) sum(a) += (*f.tracking_truth)[static_cast<std::size_t>(a)].rmse;
  }
  return sum / 5.0;
}

// On the calibrated simulator x, y and z come out at or under the paper's real flights; the yaw,
// under the heading's wander the real hovers show (docs/simulator.md), 1.45-1.6 times the paper's.
void expect_against_the_paper(const Vec4& rmse, const Vec4& paper) {
  for (int a = 0; a < 3; ++a) EXPECT_LE(rmse(a), paper(a)) << "axis " << kAxisNames[a];
  EXPECT_LE(rmse(3), 2.0 * paper(3)) << "axis yaw";
  EXPECT_GE(rmse(3), 1.2 * paper(3)) << "axis yaw: the heading's wander no longer shows";
}

TEST(Flight, CircleAgainstThePapersTableOne) {
  TempDir dir;
  expect_against_the_paper(mean_tracking_rmse("circle", mission_length(), dir), report::kTableI.rmse);
}

TEST(Flight, EightAgainstThePapersTableTwo) {
  TempDir dir;
  expect_against_the_paper(mean_tracking_rmse("eight", mission_length(), dir), report::kTableII.rmse);
}

double distance_to(const LogRow& r, const Vec4& x) { return (r.gt.head<3>() - x.head<3>()).norm(); }

TEST(Flight, HoverIsBackWithinATenthOfAMetreFourSecondsAfterEachPush) {
  TempDir dir;
  const auto m = missions::builtin("hover");
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const FlightLog log = fly_log("hover", seed, mission_length(), dir);
    for (const Push& p : m->pushes()) {
      // the push moves it more than 0.1 m away; it is back within 0.1 m at most 4 s after the push
      double left = -1.0, back = -1.0, furthest = 0.0;
      for (const LogRow& r : log.rows) {
        if (r.t <= p.t || r.t > p.t + 9.0) continue;
        const double d = distance_to(r, m->at(r.t).x);
        furthest = std::max(furthest, d);
        if (left < 0 && d > 0.1) left = r.t;
        if (left >= 0 && back < 0 && d <= 0.1) back = r.t;
      }
      EXPECT_GT(furthest, 0.1) << "seed " << seed << ": the push at " << p.t << " s did not move it out of the 0.1 m ball";
      ASSERT_GE(back, 0.0) << "seed " << seed << ": never back after the push at " << p.t << " s";
      EXPECT_LE(back - p.t, 4.0) << "seed " << seed << ", push at " << p.t << " s";
    }
  }
}

// Without the disturbance states the controller has no estimate of the wind: a step of its mean
// leaves the drag's offset (y_b's drag is twice x_b's) on top of the gusts' wander, within 0.14 m.
// With them the filter learns the push and the law cancels it: within 0.1 m, and the offset left
// downwind is under half of what it was (docs/runtime.md).
TEST(Flight, AWindStepIsHeldWithinATenthOfAMetreWhenTheDisturbanceIsCancelled) {
  // GIVEN a hold at (0, 0, 1.2) m and the wind's mean stepping by 0.5 m/s along x at 10 s, then
  // along -y at 25 s (the gusts on as well)
  TempDir dir;
  colibri::testing::write_text(dir / "hold.yaml", "duration: 40\nsinusoids:\n  z: {offset: 1.2}\n");
  Params p = identified();
  sim::SimParams sp = sim::sim_params(p, "test");
  sp.wind.steps = {{10.0, Vec2(0.5, 0.0)}, {25.0, Vec2(0.0, -0.5)}};
  sim::set_sim_params(p, sp);
  const std::string hold = (dir / "hold.yaml").string();
  const auto m = missions::load(hold);
  double downwind_sum[2] = {0.0, 0.0};  // m, the mean offsets along the steps: [plain, cancelling]
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const FlightLog logs[2] = {fly_log(p, hold, seed, mission_length(), dir),
                               fly_log(with_disturbance_states(p), hold, seed, cancelling(mission_length()), dir)};
    for (int k = 0; k < 2; ++k) {
      for (const double t_step : {10.0, 25.0}) {
        // THEN from 3 s after each step to the next, the drone stays within the limit of the hold
        double furthest = 0.0, downwind = 0.0;
        int n = 0;
        for (const LogRow& r : logs[k].rows) {
          if (r.t < t_step + 3.0 || r.t >= t_step + 12.0) continue;
          furthest = std::max(furthest, distance_to(r, m->at(r.t).x));
          downwind += t_step == 10.0 ? r.gt(kX) : -r.gt(kY);
          ++n;
        }
        ASSERT_GT(n, 1000);
        EXPECT_LE(furthest, k == 0 ? 0.14 : 0.1) << "seed " << seed << ", wind step at " << t_step << " s, "
                                                 << (k == 0 ? "plain" : "cancelling");
        // and the plain controller is pushed downwind
        if (k == 0) {
          EXPECT_GT(downwind / n, 0.005) << "seed " << seed << ", wind step at " << t_step << " s";
        }
        downwind_sum[k] += k == 0 ? downwind / n : std::abs(downwind / n);
      }
    }
  }
  // AND cancelling the disturbance takes most of the push's offset away
  EXPECT_LT(downwind_sum[1], 0.5 * downwind_sum[0]) << downwind_sum[1] << " m against " << downwind_sum[0] << " m";
}

// A decaying vertical disturbance is cancelled as it will be when the command lands: e^(-h/tau)
// of itself over z's predicted delay; a walking one, and the horizontal pair, as they are.
TEST(Flight, ADecayingVerticalDisturbanceIsCancelledAsItWillBeWhenTheCommandLands) {
  estimation::FilterState s;
  s.x(estimation::kDistX) = 0.3;
  s.x(estimation::kDistY) = -0.2;
  s.x(estimation::kDistZ) = 1.0;
  FilterParams f = *default_params().filter;
  f.disturbance_xy = 2.0;
  f.disturbance_z = 40.0;
  EXPECT_EQ(cancelled_disturbance(s, f, 0.125), Vec3(0.3, -0.2, 1.0));
  f.disturbance_z_time = 0.6;
  const Vec3 d = cancelled_disturbance(s, f, 0.125);
  EXPECT_EQ(d.head<2>(), Vec2(0.3, -0.2));
  EXPECT_NEAR(d(2), 0.8119, 1e-4);  // e^(-0.125 / 0.6)
  EXPECT_EQ(cancelled_disturbance(s, f, 0.0)(2), 1.0);  // z not predicted: d_z now
}

// The disturbance the law cancels is the filter's estimate from the commands sent, saturated as
// they were, not an integral of the error: a long saturation does not wind it up.
TEST(Flight, CancellingTheDisturbanceDoesNotWindUpUnderSaturation) {
  // GIVEN steps of 2 m along y with the horizontal commands limited to a quarter, so that each
  // step saturates u_vy for most of a second
  TempDir dir;
  colibri::testing::write_text(dir / "steps.yaml", "waypoints:\n  - {x: 0, y: -1, z: 1.2, dwell: 6}\n"
                                                   "  - {x: 0, y: 1, z: 1.2, dwell: 6}\n  - {x: 0, y: -1, z: 1.2, dwell: 6}\n");
  const std::string steps = (dir / "steps.yaml").string();
  Params p = with_disturbance_states(identified());
  p.controller->u_max.head<2>().setConstant(0.25);
  FlightOptions o = cancelling(mission_length());
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    // WHEN the same flight is flown with the cancellation and without it
    double overshoot[2] = {0.0, 0.0};
    for (int k = 0; k < 2; ++k) {
      o.cancel_disturbance = k == 0;
      const FlightLog log = fly_log(p, steps, seed, o, dir);
      int saturated = 0;
      for (const LogRow& r : log.rows) {
        if (r.t >= 6.0 && r.t < 12.0) overshoot[k] = std::max(overshoot[k], r.gt(kY) - 1.0);
        if (r.t >= 12.0) overshoot[k] = std::max(overshoot[k], -1.0 - r.gt(kY));
        if (r.t >= 6.0 && r.t < 7.5 && std::abs(r.u(1)) >= 0.25 - 1e-12) ++saturated;
      }
      EXPECT_GT(saturated, 100) << "seed " << seed << ": the step did not saturate u_vy";
    }
    // THEN the cancelling flight overshoots each step by no more than the plain one, give or take
    // the gusts' 1 cm
    EXPECT_LE(overshoot[0], overshoot[1] + 0.01) << "seed " << seed;
    EXPECT_LE(overshoot[0], 0.03) << "seed " << seed;
  }
}

TEST(Flight, EachHouseCornerIsReachedBeforeTheNext) {
  TempDir dir;
  const auto m = missions::builtin("waypoints");
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const FlightLog log = fly_log("waypoints", seed, mission_length(), dir);
    for (const auto& c : m->corners()) {
      double closest = 1e9;
      for (const LogRow& r : log.rows)
        if (r.t >= c.t_start && r.t < c.t_end) closest = std::min(closest, distance_to(r, c.x));
      EXPECT_LE(closest, 0.1) << "seed " << seed << ", corner from " << c.t_start << " s";
    }
  }
}

TEST(Flight, FilterBeatsDeadReckoningAndRidesOutAHiddenMark) {
  TempDir dir;
  FlightOptions o;
  o.duration_s = 120.0;
  const FlightFigures f = analyse(fly_log("eight", 1, o, dir), 5.0);
  EXPECT_GT(*f.odometry_end_error, 3.0 * *f.position_rmse_est);  // dead reckoning drifts, the fixes hold it
  EXPECT_LE(*f.position_rmse_est, 0.05);
  // The mark hidden from 60 to 63 s: the error stays under 0.15 m and is back within 1 s.
  o.vision_off = TimeWindow{60.0, 63.0};
  const FlightLog log = fly_log("eight", 1, o, dir);
  double during = 0.0, after = 0.0, before = 0.0;
  for (const LogRow& r : log.rows) {
    const double e = (r.est.head<2>() - r.gt.head<2>()).norm();
    if (r.t >= 50.0 && r.t < 60.0) before = std::max(before, e);
    if (r.t >= 60.0 && r.t < 64.0) during = std::max(during, e);
    if (r.t >= 64.0 && r.t < 70.0) after = std::max(after, e);
  }
  EXPECT_LE(during, 0.15);
  EXPECT_LE(after, std::max(0.05, 1.2 * before)) << "not recovered 1 s after the mark's return";
}

TEST(Flight, LateFixesFusedAtCaptureTimeBeatFusingThemAsCurrent) {
  TempDir dir;
  FlightOptions late, paper;
  paper.estimator.filter.late_fusion = false;
  late.duration_s = paper.duration_s = 60.0;
  double rmse_late = 0.0, rmse_paper = 0.0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    rmse_late += *analyse(fly_log("circle", seed, late, dir), 5.0).position_rmse_est / 5.0;
    rmse_paper += *analyse(fly_log("circle", seed, paper, dir), 5.0).position_rmse_est / 5.0;
  }
  EXPECT_LT(rmse_late, 0.9 * rmse_paper) << "late " << rmse_late << " m, as current " << rmse_paper << " m";
}

TEST(Flight, HeadingFromTheMarkRemovesTheNavdataYawDrift) {
  // 120 s figure eight: the navdata yaw as reported (the paper) against corrected by its offset
  // from the mark's heading
  TempDir dir;
  FlightOptions with, paper;
  paper.estimator.heading_bias = false;
  with.duration_s = paper.duration_s = 120.0;
  const FlightFigures a = analyse(fly_log("eight", 2, with, dir), 5.0), b = analyse(fly_log("eight", 2, paper, dir), 5.0);
  EXPECT_LT((*a.estimation)[3].rmse, 0.5 * (*b.estimation)[3].rmse);
  EXPECT_LT(*a.position_rmse_est, *b.position_rmse_est);
}

TEST(Flight, AWrongFirstMarkHeadingDoesNotLockTheGate) {
  // Seed 6's first mark heading is 0.15 rad off; trusted alone it bent the first fixes 0.3 m
  // sideways, and the gate then refused every later fix.
  TempDir dir;
  const FlightFigures f = analyse(fly_log("hover", 6, mission_length(), dir), 5.0);
  EXPECT_LT((*f.tracking_truth)[0].rmse, 0.06);
  EXPECT_LT((*f.tracking_truth)[1].rmse, 0.06);
  EXPECT_LT(*f.position_rmse_est, 0.03);
}

// With the navdata's velocity bias a state, the filter's position std after the mark is lost is
// the dead reckoning's error: a hover on the std alone (the clock's trigger off) comes when the true
// error reaches the limit, and not while it stays under (docs/runtime.md, "Safety").
TEST(Flight, AHiddenMarksHoverOnThePositionStdComesWhenTheTrueErrorReachesTheLimit) {
  // GIVEN the simulator's velocity bias (0.009 m/s) as a filter state, and the position walk that
  // stood for it before at a tenth of its default; the mark hidden from 10 to 20 s on the circle
  TempDir dir;
  Params p = identified();
  p.filter->velocity_bias = 0.009;
  p.filter->position_walk = 0.003;
  FlightOptions o = mission_length();
  o.duration_s = 25.0;
  o.vision_off = TimeWindow{10.0, 20.0};
  o.safety.max_fixless_s = 0.0;
  constexpr int kSeeds = 20;
  for (const double limit : {0.04, 0.5}) {
    o.safety.max_position_std = limit;
    double sum2 = 0.0, furthest = 0.0;
    int hovers = 0;
    for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
      const FlightLog log = fly_log(p, "circle", seed, o, dir, false);
      for (const LogRow& r : log.rows) {
        if (r.t < 10.0) continue;  // before the first fix, the start's 0.3 m hovers at a small limit
        const Vec2 e = r.est.head<2>() - r.gt.head<2>();  // m, the estimate's error per axis
        if (r.event.find("hover: position std") != std::string::npos) {
          sum2 += e.squaredNorm();
          ++hovers;
          break;
        }
        furthest = std::max(furthest, e.cwiseAbs().maxCoeff());
      }
    }
    if (limit < 0.1) {
      // THEN at a limit the error reaches in the outage, every flight hovers, and when it does the
      // true error's RMS over the flights and axes is the limit, give or take 30 %
      ASSERT_EQ(hovers, kSeeds);
      const double rms = std::sqrt(sum2 / (2.0 * kSeeds));
      EXPECT_GT(rms, 0.7 * limit);
      EXPECT_LT(rms, 1.3 * limit);
    } else {
      // AND at the safety's own 0.5 m, which no error reaches in 10 s, none does
      EXPECT_EQ(hovers, 0);
      EXPECT_LT(furthest, 0.5 * limit);
    }
  }
}

TEST(Flight, AMarkLostHoversWithinFiveSecondsBeforeTheErrorReachesTheMarginAndLands) {
  // GIVEN the circle at 0.8 m/s with the mark hidden from 10 s on, whatever the covariance says
  TempDir dir;
  FlightOptions o;
  o.duration_s = 60.0;
  o.vision_off = TimeWindow{10.0, 1e9};
  o.safety.box = circle_box();
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    SimLanding landing;
    const FlightLog log = fly_log("circle", seed, o, dir, false, &landing);
    // THEN the safety hovers within 5 s, before the true horizontal error reaches 0.3 m
    std::optional<double> hover_at;
    double error_at_hover = 0.0;
    for (const LogRow& r : log.rows) {
      if (!hover_at && r.event.rfind("hover: no visual fix for 3.0 s", 0) == 0) {
        hover_at = r.t - log.rows.front().t;
        error_at_hover = (r.est.head<2>() - r.gt.head<2>()).norm();
      }
    }
    ASSERT_TRUE(hover_at) << "seed " << seed;
    EXPECT_LE(*hover_at, 15.0) << "seed " << seed;
    EXPECT_LT(error_at_hover, 0.3) << "seed " << seed;
    // and lands land_after_hover_s later, with no brake on a lost estimate
    const auto end = std::find_if(log.rows.begin(), log.rows.end(),
                                  [](const LogRow& r) { return r.event.find("on a lost estimate: land") != std::string::npos; });
    ASSERT_NE(end, log.rows.end()) << "seed " << seed;
    EXPECT_NEAR(end->t - log.rows.front().t, *hover_at + o.safety.land_after_hover_s, 0.05) << "seed " << seed;
    EXPECT_EQ(std::next(end)->event, "landing") << "seed " << seed;
    // AND the drone's own hover holds it: from the hover's start to touchdown it moves under 0.5 m,
    // and the truth never leaves the box
    const auto hover_row = std::find_if(log.rows.begin(), log.rows.end(),
                                        [](const LogRow& r) { return r.event.rfind("hover: ", 0) == 0; });
    EXPECT_TRUE(landing.landed) << "seed " << seed;
    EXPECT_EQ(log.rows.back().event, "landed") << "seed " << seed;
    EXPECT_LT((landing.touchdown_w - hover_row->gt.head<2>()).norm(), 0.5) << "seed " << seed;
    EXPECT_EQ(landing.outside_box_m, 0.0) << "seed " << seed;
  }
}

TEST(Flight, TheEndOfAMissionBrakesThenLandsInsideTheBox) {
  // GIVEN the circle flown at 0.8 m/s to its end, in a box with 0.5 m to spare, seeds 1-20
  TempDir dir;
  FlightOptions o;
  o.duration_s = 20.0;
  o.safety.box = circle_box();
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    SimLanding landing;
    const FlightLog log = fly_log("circle", seed, o, dir, false, &landing);
    // THEN the controller brakes to under 0.1 m/s within its 3 s, on rows with no reference
    const auto from = std::find_if(log.rows.begin(), log.rows.end(),
                                   [](const LogRow& r) { return r.event.rfind("brake: from ", 0) == 0; });
    const auto to = std::find_if(log.rows.begin(), log.rows.end(),
                                 [](const LogRow& r) { return r.event.rfind("brake: stopped at ", 0) == 0; });
    ASSERT_NE(from, log.rows.end()) << "seed " << seed;
    ASSERT_NE(to, log.rows.end()) << "seed " << seed;
    EXPECT_GT(from->est.segment<2>(kXDot).norm(), 0.6) << "seed " << seed;
    EXPECT_LT(to->est.segment<2>(kXDot).norm(), 0.1) << "seed " << seed;
    EXPECT_LT(to->t - from->t, 1.0) << "seed " << seed;
    EXPECT_FALSE(from->has_ref || to->has_ref) << "seed " << seed;
    EXPECT_TRUE(std::prev(from)->has_ref) << "seed " << seed;  // the mission's last row
    // AND the truth moves less in the brake and the landing than a coasting drone would
    EXPECT_LT((to->gt.head<2>() - from->gt.head<2>()).norm(), 0.4) << "seed " << seed;
    EXPECT_LT((landing.touchdown_w - landing.start_w).norm(), 0.3) << "seed " << seed;
    // AND it lands, the truth inside the box all the way
    EXPECT_TRUE(landing.landed) << "seed " << seed;
    EXPECT_EQ(landing.outside_box_m, 0.0) << "seed " << seed;
  }
}

TEST(Flight, TheReportMeasuresTheMissionNotTheTakeOffAndLanding) {
  // GIVEN a flown hover, and the same log with a real flight's take-off and landing rows around
  // it (navdata only: no estimate, no reference)
  TempDir dir;
  FlightOptions o;
  o.duration_s = 12.0;
  const FlightLog flown = fly_log("hover", 1, o, dir, false);
  FlightLog real = flown;
  real.rows.clear();
  for (int i = 0; i < 800; ++i) {  // 4 s of climb before the mission
    LogRow r;
    r.t = flown.rows.front().t - 4.0 + 0.005 * i;
    r.nav.z = 0.25 * 0.005 * i;
    real.rows.push_back(r);
  }
  real.rows.insert(real.rows.end(), flown.rows.begin(), flown.rows.end());
  for (int i = 1; i <= 400; ++i) {
    LogRow r;
    r.t = flown.rows.back().t + 0.005 * i;
    real.rows.push_back(r);
  }
  // THEN the figures, 5 s after the mission's start, are the same
  const FlightFigures a = analyse(flown, 5.0), b = analyse(real, 5.0);
  EXPECT_EQ(a.rows, b.rows);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(a.tracking_est[static_cast<std::size_t>(k)].rmse, b.tracking_est[static_cast<std::size_t>(k)].rmse) << k;
  EXPECT_EQ(*a.position_rmse_est, *b.position_rmse_est);
}

TEST(Flight, LostEstimateCommandsAHoverAndLogsIt) {
  // GIVEN a tight position-uncertainty limit and the mark hidden from 10 s on
  TempDir dir;
  FlightOptions o;
  o.duration_s = 30.0;
  o.safety.max_position_std = 0.06;
  o.vision_off = TimeWindow{10.0, 1e9};
  const FlightLog log = fly_log("circle", 1, o, dir, false);
  // THEN once the uncertainty passes the limit the commands are all zero, and the log says why
  bool event = false;
  double hover_from = -1;
  for (const LogRow& r : log.rows) {
    if (r.t > 10.0 && r.event.rfind("hover:", 0) == 0) {
      event = true;
      hover_from = r.t;
    }
  }
  ASSERT_TRUE(event);
  EXPECT_GT(hover_from, 10.0);
  for (const LogRow& r : log.rows)
    if (r.t > hover_from) {
      ASSERT_EQ(r.u, Vec4::Zero()) << r.t;
    }
}

// The bytes of a file.
std::string contents(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST(Flight, TrackingReadsTheWindowAndFliesTheFlightTheWholeImageFlies) {
  // GIVEN a rendered circle flown with the tracking window and without
  TempDir dir;
  const Params p = identified();
  const auto m = missions::builtin("circle");
  SimulateOptions so;
  so.seed = 4;
  so.render = true;
  FlightSummary sums[2];
  for (int track = 0; track < 2; ++track) {
    FlightOptions o;
    o.duration_s = 15.0;
    o.vision.track = track == 1;
    LogWriter w(dir / ("track" + std::to_string(track) + ".csv"), flight_log_groups());
    sums[track] = simulate_mission(p, *m, so, o, &w);
    w.close();
  }
  // THEN nearly every fix comes from the window, and the flight is the same to the last digit
  EXPECT_EQ(sums[0].windowed, 0u);
  EXPECT_GT(sums[1].fixes_logged, 400u);
  EXPECT_GE(static_cast<double>(sums[1].windowed), 0.95 * static_cast<double>(sums[1].fixes_logged));
  EXPECT_EQ(sums[1].fixes_logged, sums[0].fixes_logged);
  EXPECT_EQ(colibri::testing::read_text(dir / "track0.csv"), colibri::testing::read_text(dir / "track1.csv"));
}

TEST(Flight, AFlightReplayingAnotherFlightsNoiseIsTheFlightThatDrawsItsOwn) {
  // Gain tuning's candidates replay the draws of the first candidate's flight of the same seed.
  // The recording flight has other gains, so the vehicle goes elsewhere; the draws must not care.
  const TempDir dir;
  Params p = identified();
  const auto m = missions::load("eight");
  FlightOptions o;
  o.duration_s = 20.0;
  const auto fly = [&](const Params& q, const SimulateOptions& so, const std::string& name) {
    LogWriter w(dir / name, flight_log_groups());
    const FlightSummary s = simulate_mission(q, *m, so, o, &w);
    w.close();
    return s;
  };
  SimulateOptions so;
  so.seed = 4;
  so.render = false;
  so.record_noise = std::make_shared<sim::NoiseRecording>();
  const FlightSummary a = fly(p, so, "record.csv");
  so.record_noise->complete = true;
  Params q = p;
  q.controller->kp *= 1.6;
  q.controller->kd *= 0.7;
  SimulateOptions live = so;
  live.record_noise.reset();
  const FlightSummary b = fly(q, live, "live.csv");
  SimulateOptions replay = live;
  replay.replay_noise = so.record_noise;
  const FlightSummary c = fly(q, replay, "replay.csv");
  EXPECT_NE(a.tracking_rmse(0), b.tracking_rmse(0));  // the gains moved the vehicle
  EXPECT_EQ(b.tracking_rmse, c.tracking_rmse);
  EXPECT_EQ(b.cycles, c.cycles);
  EXPECT_EQ(contents(dir / "live.csv"), contents(dir / "replay.csv"));
  // A recording of another seed is refused rather than replayed.
  SimulateOptions wrong = replay;
  wrong.seed = 5;
  EXPECT_THROW(fly(q, wrong, "wrong.csv"), std::logic_error);
}

}  // namespace
}  // namespace colibri::flight
