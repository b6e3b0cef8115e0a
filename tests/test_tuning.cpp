// Filter tuning: the runtime's filter replayed over a simulated flight, its standard deviations
// found again from deliberately poor starts.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>

#include <cmath>

#include <filesystem>

#include "colibri/core/angles.hpp"
#include "colibri/core/error.hpp"
#include "colibri/flight/runtime.hpp"
#include "colibri/sim/params.hpp"
#include "colibri/simflight/simulate.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/tuning/filter_tuning.hpp"
#include "colibri/tuning/gain_tuning.hpp"
#include "test_helpers.hpp"

namespace colibri::tuning {
namespace {

using colibri::testing::TempDir;

Params identified() { return read_params(std::filesystem::path(COLIBRI_SOURCE_DIR) / "datasets" / "ardrone_model.yaml"); }

FlightLog circle_log(const TempDir& dir) {
  const auto m = missions::builtin("circle");
  LogWriter w(dir / "circle.csv", flight::flight_log_groups());
  simflight::SimulateOptions so;
  so.render = false;
  flight::FlightOptions o;
  o.duration_s = 60.0;
  simflight::simulate_mission(identified(), *m, so, o, &w);
  w.close();
  return read_log(dir / "circle.csv");
}

TEST(FilterTuning, TruthObjectiveRecoversFromStandardDeviationsTenTimesOff) {
  // GIVEN a flown circle and, as reference, the filter with the simulator's true sensor noise
  TempDir dir;
  const std::vector<FlightLog> logs{circle_log(dir)};
  Params truth_noise = identified();
  const sim::SimParams s = sim::sim_params(truth_noise, "the test");
  truth_noise.filter->meas_z = s.navdata.altitude_noise;
  truth_noise.filter->meas_yaw = s.navdata.yaw_noise;
  truth_noise.filter->meas_vx = truth_noise.filter->meas_vy = s.navdata.velocity_noise;
  truth_noise.filter->meas_vis_x = truth_noise.filter->meas_vis_y = s.camera.fix_noise;
  const double reference = replay(logs, truth_noise, estimation::EstimatorOptions{}).position_rmse;
  for (double k : {10.0, 0.1}) {
    // WHEN tuning starts from every standard deviation scaled by k
    Params p = identified();
    p.filter = scaled(*p.filter, BlockScales{k * k, k * k});  // both blocks: all eleven values
    FilterTuningOptions o;
    o.max_evaluations = 150;
    const FilterTuningResult r = tune_filter(logs, p, o);
    // THEN the position RMSE comes within 10 % of the reference's (or better)
    EXPECT_LE(r.after.position_rmse, 1.1 * reference) << "start x" << k << ": before " << r.before.position_rmse;
    EXPECT_LT(r.cost_after, r.cost_before);
    EXPECT_LE(r.evaluations, 151);
    // and the mean NIS of the navdata and of the fixes lie inside their 95 % bands: the scales
    // put the z row at 1 and the planar rows at 3, the ratio's penalty the fixes at about 2
    EXPECT_TRUE(r.after.nav_nis.mean_inside()) << "start x" << k << ": navdata NIS " << r.after.nav_nis.mean;
    EXPECT_TRUE(r.after.fix_nis.mean_inside()) << "start x" << k << ": fix NIS " << r.after.fix_nis.mean;
    EXPECT_NEAR(r.after.nav_z_nis.mean, 1.0, 0.01);
    EXPECT_NEAR(r.after.nav_planar_nis.mean, 3.0, 0.03);
    EXPECT_EQ(r.replays, 2 * r.evaluations + 1 + kCalibrationPasses);
  }
}

TEST(FilterTuning, ScalingABlockScalesItsInnovationsAndLeavesTheEstimates) {
  // GIVEN a flown circle replayed without the fixes' gate (the one part of the filter that a
  // scale moves), by the defaults and by the defaults with the vertical block's variances x4 and
  // the planar block's x0.25
  TempDir dir;
  const std::vector<FlightLog> logs{circle_log(dir)};
  estimation::EstimatorOptions fo;
  fo.filter.gate = false;
  Params p = identified();
  const ReplayFigures a = replay(logs, p, fo);
  p.filter = scaled(*p.filter, BlockScales{4.0, 0.25});
  const ReplayFigures b = replay(logs, p, fo);
  // THEN the estimates are those of the defaults but for the start's covariance, which is the same
  // in both; each block's innovations scale by the inverse of its factor
  EXPECT_NEAR(b.position_rmse, a.position_rmse, 1e-3 * a.position_rmse);
  EXPECT_NEAR(b.z_rmse, a.z_rmse, 1e-3 * a.z_rmse);
  EXPECT_NEAR(b.yaw_rmse, a.yaw_rmse, 1e-3 * a.yaw_rmse);
  EXPECT_NEAR(b.nav_z_nis.mean, a.nav_z_nis.mean / 4.0, 0.01 * a.nav_z_nis.mean / 4.0);
  EXPECT_NEAR(b.nav_planar_nis.mean, a.nav_planar_nis.mean * 4.0, 0.01 * a.nav_planar_nis.mean * 4.0);
  EXPECT_NEAR(b.fix_nis.mean, a.fix_nis.mean * 4.0, 0.01 * a.fix_nis.mean * 4.0);
  // and the scales that calibration derives put each block's navdata rows at their dof
  const BlockScales s = consistency_scales(a);
  EXPECT_DOUBLE_EQ(s.vertical, a.nav_z_nis.mean);
  EXPECT_DOUBLE_EQ(s.planar, a.nav_planar_nis.mean / 3.0);
}

TEST(FilterTuning, ScalingABlockWithTheExtraStatesOnLeavesTheEstimates) {
  // GIVEN the same circle replayed with every state beyond eq. (5) on, and again with the
  // vertical block's variances x4 and the planar block's x0.25 (the extra states' among them)
  TempDir dir;
  const std::vector<FlightLog> logs{circle_log(dir)};
  estimation::EstimatorOptions fo;
  fo.filter.gate = false;
  Params p = identified();
  p.filter->velocity_bias = 0.01;
  p.filter->disturbance_xy = 0.1;
  p.filter->disturbance_z = 0.1;
  p.filter->altitude_offset = 0.005;
  const ReplayFigures a = replay(logs, p, fo);
  p.filter = scaled(*p.filter, BlockScales{4.0, 0.25});
  EXPECT_DOUBLE_EQ(p.filter->velocity_bias, 0.005);
  EXPECT_DOUBLE_EQ(p.filter->altitude_offset, 0.01);
  const ReplayFigures b = replay(logs, p, fo);
  // THEN the estimates stay, as without them: a state left unscaled would move them
  EXPECT_NEAR(b.position_rmse, a.position_rmse, 1e-3 * a.position_rmse);
  EXPECT_NEAR(b.z_rmse, a.z_rmse, 1e-3 * a.z_rmse);
  EXPECT_NEAR(b.velocity_rmse, a.velocity_rmse, 1e-3 * a.velocity_rmse);
}

TEST(FilterTuning, AnExtraStateOnIsSearchedAndOneOffStaysOff) {
  // GIVEN a circle and a filter with the velocity bias on and the disturbances off
  TempDir dir;
  const std::vector<FlightLog> logs{circle_log(dir)};
  Params p = identified();
  p.filter->velocity_bias = 0.05;
  FilterTuningOptions o;
  o.max_evaluations = 40;
  // WHEN tuned
  const FilterTuningResult r = tune_filter(logs, p, o);
  // THEN the bias's standard deviation moved, the disturbances' stayed at 0, and meta bounds the
  // one searched alone
  EXPECT_NE(r.tuned.velocity_bias, 0.05);
  EXPECT_GT(r.tuned.velocity_bias, 0.0);
  EXPECT_EQ(r.tuned.disturbance_xy, 0.0);
  EXPECT_EQ(r.tuned.altitude_offset, 0.0);
  const auto figures = meta_figures(r, o, std::nullopt);
  const auto has = [&](const std::string& key) {
    return std::any_of(figures.begin(), figures.end(), [&](const auto& f) { return f.first == key; });
  };
  EXPECT_TRUE(has("bound_lo_states.velocity_bias"));
  EXPECT_FALSE(has("bound_lo_states.disturbance_xy"));
  EXPECT_TRUE(has("bound_hi_measurement.vis_y"));
}

TEST(FilterTuning, TheReplayCorrectsTheNavdataYawByTheLoggedMarkHeadings) {
  // GIVEN a circle flown with rendered images and the marker vision: its log holds each fix's
  // mark heading, which the flight's heading-offset estimator took
  TempDir dir;
  const auto m = missions::builtin("circle");
  LogWriter w(dir / "rendered.csv", flight::flight_log_groups());
  flight::FlightOptions fo;
  fo.duration_s = 40.0;
  simflight::simulate_mission(identified(), *m, simflight::SimulateOptions{}, fo, &w);
  w.close();
  FlightLog log = read_log(dir / "rendered.csv");
  const auto with_heading = std::count_if(log.rows.begin(), log.rows.end(), [](const LogRow& r) { return r.vis_yaw.has_value(); });
  ASSERT_GT(with_heading, 900);
  // WHEN it is replayed as logged, and with the headings taken out
  const ReplayFigures as_flown = replay({log}, identified(), estimation::EstimatorOptions{});
  for (LogRow& r : log.rows) r.vis_yaw.reset();
  const ReplayFigures without = replay({log}, identified(), estimation::EstimatorOptions{});
  // THEN the replay's yaw error is the flight's own (its logged estimate against the truth), and
  // without the headings the navdata's drift is back, four times as large or more
  double se = 0.0;
  std::size_t n = 0;
  for (const LogRow& r : read_log(dir / "rendered.csv").rows)
    if (r.has_est && r.has_gt) {
      const double e = wrap_angle(r.est(kPsi) - r.gt(kPsi));
      se += e * e;
      ++n;
    }
  const double flown = std::sqrt(se / static_cast<double>(n));
  EXPECT_NEAR(as_flown.yaw_rmse, flown, 0.05 * flown);
  EXPECT_LT(as_flown.yaw_rmse, 0.25 * without.yaw_rmse) << as_flown.yaw_rmse << " against " << without.yaw_rmse;
}

TEST(FilterTuning, LikelihoodFindsTheNavdataNoiseWithoutTruth) {
  // GIVEN a flown circle, tuned by the innovations' likelihood alone (no gt_* needed)
  TempDir dir;
  const std::vector<FlightLog> logs{circle_log(dir)};
  FilterTuningOptions o;
  o.objective = Objective::kNll;
  o.max_evaluations = 150;
  const FilterTuningResult r = tune_filter(logs, identified(), o);
  // THEN the navdata standard deviations come out within a factor of 1.5 of the simulator's; the
  // sonar's is its white noise (at the circle's tilt of about 0.05 rad) and its slow offset together
  const Params p = identified();
  const sim::NavdataSimParams n = sim::sim_params(p, "the test").navdata;
  const double sonar = std::hypot(n.altitude_noise + 0.05 * n.altitude_noise_tilt, n.altitude_offset);
  const std::pair<double, double> pairs[] = {{r.tuned.meas_z, sonar},
                                             {r.tuned.meas_yaw, n.yaw_noise},
                                             {r.tuned.meas_vx, n.velocity_noise},
                                             {r.tuned.meas_vy, n.velocity_noise}};
  for (const auto& [got, sim] : pairs) {
    EXPECT_LT(got, 1.5 * sim) << got << " against " << sim;
    EXPECT_GT(got, sim / 1.5) << got << " against " << sim;
  }
  EXPECT_LT(r.cost_after, r.cost_before);
}

TEST(FilterTuning, WithoutFixesTheFixesDeviationsAndThePositionWalkAreKept) {
  // GIVEN a flown circle with its fixes taken out: nothing measures position
  TempDir dir;
  FlightLog log = circle_log(dir);
  for (LogRow& r : log.rows) r.has_vis = false;
  FilterTuningOptions o;
  o.max_evaluations = 40;
  const Params p = identified();
  const FilterTuningResult r = tune_filter({log}, p, o);
  // THEN the three values no innovation sees are left as they were, and said to be
  EXPECT_EQ(r.held, (std::vector<std::string>{"position_walk", "measurement.vis_x", "measurement.vis_y"}));
  EXPECT_EQ(r.tuned.position_walk, p.filter->position_walk);
  EXPECT_EQ(r.tuned.meas_vis_x, p.filter->meas_vis_x);
  EXPECT_EQ(r.tuned.meas_vis_y, p.filter->meas_vis_y);
  EXPECT_EQ(r.after.fix_nis.n, 0u);
  EXPECT_NE(r.tuned.meas_vx, p.filter->meas_vx);  // the rest is tuned
}

TEST(FilterTuning, BadOptionsAreRefusedByName) {
  FilterTuningOptions o;
  o.algorithm = "LN_NOSUCH";
  EXPECT_THROW(o.validate(), InputError);
  o.algorithm = "LD_LBFGS";  // needs gradients
  EXPECT_THROW(o.validate(), InputError);
  o.algorithm = "GN_CRS2_LM";
  EXPECT_NO_THROW(o.validate());
  o.consistency_weight = -0.1;
  EXPECT_THROW(o.validate(), InputError);
  o.consistency_weight = 0.0;  // the RMSE alone
  EXPECT_NO_THROW(o.validate());
  EXPECT_THROW(parse_objective("rmse"), InputError);
  // the truth objective needs truth
  FlightLog no_truth;
  no_truth.source = "x.csv";
  no_truth.rows.resize(3);
  EXPECT_THROW(tune_filter({no_truth}, identified(), FilterTuningOptions{}), InputError);
}

GainTuningOptions short_gain_run() {
  GainTuningOptions o;
  o.missions = {"circle"};
  o.seeds = {1, 2};
  o.duration_s = 15.0;
  o.max_evaluations = 30;
  return o;
}

TEST(GainTuning, LowersTheTrackingCostWithCommonRandomNumbers) {
  // GIVEN the identified model's linear plant and a short circle on two seeds
  const Params p = identified();
  const GainTuningOptions o = short_gain_run();
  // WHEN the gains are tuned
  const GainTuningResult r = tune_gains(p, o);
  // THEN the cost drops, the objective is deterministic (the same seeds for every candidate), and
  // the tuned gains fly the same cost again
  // relative to the starting gains, flight by flight and axis by axis (+ the saturated share)
  EXPECT_GE(r.cost_before, 1.0);
  EXPECT_LT(r.cost_before, 1.0 + o.w_saturation);
  // (the circle tunes x and y only: z's and yaw's terms stay near their 1 of the start)
  EXPECT_LT(r.cost_after, 0.96 * r.cost_before);
  EXPECT_LT(r.absolute_after, 0.95 * r.absolute_before);
  EXPECT_NEAR(tracking_cost(p, o), r.absolute_before, 1e-9 * r.absolute_before);
  Params tuned = p;
  tuned.controller = r.tuned;
  EXPECT_NEAR(tracking_cost(tuned, o), r.absolute_after, 1e-9 * r.absolute_after);
  // the flights' absolute costs average to the absolute figure; the relative objective weighs
  // them otherwise (the ratio of the means would equal it only by chance)
  const std::vector<double> before = tracking_costs(p, o), after = tracking_costs(tuned, o);
  ASSERT_EQ(before.size(), 2u);
  EXPECT_NEAR(0.5 * (after[0] + after[1]), r.absolute_after, 1e-9);
  EXPECT_GT(std::abs(r.cost_after / r.cost_before - r.absolute_after / r.absolute_before), 1e-4);
  EXPECT_LE(r.evaluations, 30);
  for (int i = 0; i < 4; ++i) {
    EXPECT_GE(r.tuned.kp(i), kKpMin);
    EXPECT_LE(r.tuned.kd(i), kKdMax);
  }
}

TEST(GainTuning, EachSeedAfterTheFirstFliesADroneOffTheModel) {
  const Params p = identified();
  GainTuningOptions o = short_gain_run();
  o.missions = {"circle", "eight"};
  o.seeds = {1, 2, 3};
  // GIVEN the default model error: every K +-20 %, delays +-50 ms
  const std::vector<std::string> d = tuning_drones(p, o);
  ASSERT_EQ(d.size(), 6u);
  // THEN the first seed of each mission flies the model, the others a corner off it, another
  // corner for each mission
  EXPECT_EQ(d[0], "circle, seed 1: nominal");
  EXPECT_EQ(d[3], "eight, seed 1: nominal");
  for (std::size_t i : {1u, 2u, 4u, 5u}) EXPECT_NE(d[i].find(": K x"), std::string::npos) << d[i];
  auto drone = [](const std::string& s) { return s.substr(s.find(':')); };
  EXPECT_NE(drone(d[1]), drone(d[4]));
  EXPECT_NE(drone(d[1]), drone(d[2]));
  // and the flights off the model cost otherwise; the model's flight is the same to the bit
  o.missions = {"circle"};
  o.seeds = {1, 2};
  GainTuningOptions exact = o;
  exact.model_error_k = exact.model_error_delay_s = 0.0;
  for (const std::string& s : tuning_drones(p, exact)) EXPECT_NE(s.find(": nominal"), std::string::npos) << s;
  const std::vector<double> off = tracking_costs(p, o), on = tracking_costs(p, exact);
  EXPECT_EQ(off[0], on[0]);
  EXPECT_GT(std::abs(off[1] - on[1]), 0.01 * on[1]);
  // meta says how far off and how many flights were
  const auto f = meta_figures(GainTuningResult{}, o);
  for (const auto& [key, value] : std::vector<std::pair<std::string, double>>{
           {"model_error_k", 0.2}, {"model_error_delay_s", 0.05}, {"model_error_flights", 1.0}})
    EXPECT_NE(std::find(f.begin(), f.end(), std::pair<std::string, double>{key, value}), f.end()) << key;
  // an error that would make a K negative, or a delay error past half a second, is refused
  o.model_error_k = 0.95;
  EXPECT_THROW(o.validate(), InputError);
  o.model_error_k = 0.2;
  o.model_error_delay_s = 0.6;
  EXPECT_THROW(o.validate(), InputError);
}

TEST(GainTuning, RobustnessFliesEveryCornerAndFindsTheGainsThatDoNotHold) {
  // GIVEN the default gains on the identified model's linear plant, a short circle
  Params p = identified();
  RobustnessOptions o;
  o.plant = "linear";
  o.duration_s = 12.0;
  o.k_error = 0.1;
  o.delay_s = 0.02;
  // WHEN flown on the model and at every corner of K +-10 %, delays +-20 ms
  const RobustnessResult r = robustness(p, o);
  // THEN every flight holds, each corner is the one it names, and the worst is the worst
  ASSERT_EQ(r.corners.size(), 512u);
  EXPECT_TRUE(r.nominal.stable()) << r.nominal.why;
  EXPECT_TRUE(r.nominal.error.nominal());
  EXPECT_EQ(r.unstable, 0u);
  const Vec8 span = sim::model_error_span(*p.model, 0.1);
  double largest = 0.0;
  for (unsigned c = 0; c < 512; ++c) {
    EXPECT_EQ(r.corners[c].error.k_factor, sim::model_error_corner(span, 0.02, c).k_factor);
    EXPECT_EQ(r.corners[c].error.delay_s, c >= 256 ? 0.02 : -0.02);
    largest = std::max(largest, r.corners[c].rmse_xyz());
  }
  EXPECT_EQ(r.corners[r.worst].rmse_xyz(), largest);
  EXPECT_GT(r.worst_ratio(0), 1.05);  // the model's own drone is not the worst one
  // GIVEN a stiff x loop (kp 7, kd 4) that still tracks on the model itself
  p.controller->kp(0) = 7.0;
  p.controller->kd(0) = 4.0;
  const RobustnessResult s = robustness(p, o);
  // THEN some corners of the same error lose it, and are named with the error that grew
  EXPECT_TRUE(s.nominal.stable()) << s.nominal.why;
  EXPECT_GT(s.unstable, 0u);
  EXPECT_LT(s.unstable, 512u);
  EXPECT_FALSE(s.corners[s.worst].stable());
  EXPECT_EQ(s.corners[s.worst].why.rfind("an RMSE of ", 0), 0u) << s.corners[s.worst].why;
  o.k_error = 1.0;
  EXPECT_THROW(robustness(p, o), InputError);
}

TEST(GainTuning, AnAxisNoMissionMovesOrPushesKeepsItsGains) {
  // The circle moves x and y; the house z too; the hover pushes x and y; only the eight turns.
  EXPECT_EQ(tuned_axes({"circle"}, 60.0), (std::array<bool, 4>{true, true, false, false}));
  EXPECT_EQ(tuned_axes({"circle", "waypoints"}, 60.0), (std::array<bool, 4>{true, true, true, false}));
  EXPECT_EQ(tuned_axes({"hover"}, 40.0), (std::array<bool, 4>{true, true, false, false}));
  EXPECT_EQ(tuned_axes({"eight"}, 60.0), (std::array<bool, 4>{true, true, true, true}));
  // GIVEN a tuning on the circle alone
  const Params p = identified();
  const GainTuningResult r = tune_gains(p, short_gain_run());
  // THEN z and yaw keep their gains to the bit, and x and y are tuned
  EXPECT_EQ(r.tuned_axis, (std::array<bool, 4>{true, true, false, false}));
  for (int a : {2, 3}) {
    EXPECT_EQ(r.tuned.kp(a), p.controller->kp(a));
    EXPECT_EQ(r.tuned.kd(a), p.controller->kd(a));
  }
  EXPECT_NE(r.tuned.kp(0), p.controller->kp(0));
  const auto f = meta_figures(r, short_gain_run());
  EXPECT_NE(std::find(f.begin(), f.end(), std::pair<std::string, double>{"tuned_axis_yaw", 0.0}), f.end());
  EXPECT_NE(std::find(f.begin(), f.end(), std::pair<std::string, double>{"tuned_axis_x", 1.0}), f.end());
}

TEST(GainTuning, AGainLeftOnABoundIsNamedWithWhy) {
  // GIVEN x's kd started on its upper bound, and a search that cannot move it (one candidate)
  Params p = identified();
  p.controller->kd(0) = kKdMax;
  GainTuningOptions o = short_gain_run();
  o.max_evaluations = 1;
  const GainTuningResult r = tune_gains(p, o);
  // THEN it is named, with the cost 10 % inside the bound; a kd of 20 on x overdamps the circle,
  // so inside is better, and kept
  ASSERT_EQ(r.on_bounds.size(), 1u);
  EXPECT_EQ(r.on_bounds[0].rfind("kd x = 20 (its upper bound): 10 % inside it is ", 0), 0u) << r.on_bounds[0];
  EXPECT_NE(r.on_bounds[0].find("% better, and is kept: the search had stopped short"), std::string::npos) << r.on_bounds[0];
  EXPECT_NEAR(r.tuned.kd(0), kKdMax / 1.1, 1e-9);
  EXPECT_LT(r.cost_after, r.cost_before);
}

TEST(GainTuning, StopsWithTheBestSoFarAndRefusesAMissionThatSaturates) {
  const Params p = identified();
  GainTuningOptions o = short_gain_run();
  std::atomic<bool> stop{true};
  o.stop = &stop;
  const GainTuningResult r = tune_gains(p, o);
  EXPECT_TRUE(r.stopped);
  EXPECT_LT((r.tuned.kp - p.controller->kp).norm(), 1e-12);
  // a reference racing off at 15 m/s pins the horizontal commands from the start
  TempDir dir;
  colibri::testing::write_text(dir / "far.yaml", "duration: 20\nsinusoids:\n  x: {terms: [{amplitude: 5, omega: 3}]}\n  z: {offset: 1.2}\n");
  o = short_gain_run();
  o.missions = {(dir / "far.yaml").string()};
  try {
    tune_gains(p, o);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("saturates the drone from its first second"), std::string::npos) << e.what();
  }
  o = short_gain_run();
  o.algorithm = "GD_STOGO";
  EXPECT_THROW(o.validate(), InputError);
  o.algorithm = "LN_COBYLA";
  o.plant = "helicopter";
  EXPECT_THROW(o.validate(), InputError);
}

}  // namespace
}  // namespace colibri::tuning
