// Identification round trips on the linear plant: every K within 2 % and every delay within one
// sample period; with altitude outliers, within 5 % thanks to the robust loss.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "colibri/core/error.hpp"
#include "colibri/ident/identify.hpp"
#include "colibri/sim/excite.hpp"
#include "colibri/sim/params.hpp"
#include "colibri/sim/replay.hpp"
#include "test_helpers.hpp"

namespace colibri {
namespace {

using colibri::testing::TempDir;

FlightLog fly(const Params& p, sim::PlantKind plant, std::uint64_t seed, const sim::ExciteOptions& eo, const TempDir& dir) {
  sim::SimOptions o;
  o.plant = plant;
  o.seed = seed;
  o.wind = false;
  sim::Simulator simulator(p, o);
  const auto path = dir / ("flight" + std::to_string(seed) + ".csv");
  LogWriter w(path, sim::excitation_log_groups());
  sim::fly_excitation(simulator, eo, seed, w);
  w.close();
  return read_log(path);
}

FlightLog excitation_flight(const ModelParams& truth, std::uint64_t seed, double outlier_probability, const TempDir& dir) {
  Params p = sim::with_default_sim(default_params());
  p.model = truth;
  sim::SimParams s = sim::default_sim_params();
  s.navdata.altitude_outlier_probability = outlier_probability;
  sim::set_sim_params(p, s);
  return fly(p, sim::PlantKind::kLinear, seed, sim::ExciteOptions{}, dir);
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

TEST_P(RoundTrip, ConvergesFromAllConstantsOne) {
  TempDir dir;
  const ModelParams truth = GetParam() == 0 ? default_truth() : other_truth();
  const FlightLog log = excitation_flight(truth, 3, 0.0, dir);
  ident::IdentOptions o;
  o.k_start = Vec8::Ones();
  const auto r = ident::identify({log}, o);
  expect_close(r, truth, 0.02);
}

INSTANTIATE_TEST_SUITE_P(Sets, RoundTrip, ::testing::Values(0, 1),
                         [](const auto& i) { return i.param == 0 ? std::string("paper") : std::string("other"); });

TEST(Ident, ArdronePlantPredictsAHeldOutFlight) {
  // GIVEN identification flights of the firmware-loop plant in still air (as indoors), with
  // commands of up to 0.8: at the default 0.05 m/s velocity noise, fit % of even a perfect model
  // is capped at 100 (1 - 0.05 / std(v)), about 80 % at the default 0.4
  TempDir dir;
  sim::ExciteOptions eo;
  eo.amplitude = 0.8;
  const FlightLog train = fly(sim::with_default_sim(default_params()), sim::PlantKind::kArdrone, 5, eo, dir);
  eo.duration_s = 120.0;
  const FlightLog held_out = fly(sim::with_default_sim(default_params()), sim::PlantKind::kArdrone, 6, eo, dir);
  // WHEN the model is identified on one and run freely on the other
  const auto r = ident::identify({train}, ident::IdentOptions{});
  const auto f = ident::evaluate(ident::make_segments({held_out}, ident::figures_cut(ident::IdentOptions{})), r.model);
  // THEN vx and vy fit >= 85 % over the whole flight, z and yaw over 10 s restarted windows
  EXPECT_GE(f[0].nrmse_fit_pct, 85.0);
  EXPECT_GE(f[1].nrmse_fit_pct, 85.0);
  ASSERT_TRUE(f[2].has_10s && f[3].has_10s);
  EXPECT_GE(f[2].fit_10s_pct, 85.0);
  EXPECT_GE(f[3].fit_10s_pct, 85.0);
  // and the tilt limits show in the gains, g tan(pitch max) = 5.4 and g tan(roll max) = 7.6 m/s^2
  // per unit, a little under them at these commands (tan is steeper than the line through it)
  const sim::ArdronePlantParams a = sim::default_sim_params().ardrone;
  EXPECT_NEAR(r.model.K(0), 9.81 * std::tan(a.euler_angle_max), 0.4);
  EXPECT_NEAR(r.model.K(2), 9.81 * std::tan(a.euler_angle_max * a.lateral_tilt_ratio), 0.4);
}

TEST(Ident, AnAxisNotExcitedIsSkippedWithAWarningAndRefusedWhenAskedFor) {
  // GIVEN a flight whose u_z was held constant (the others excited)
  TempDir dir;
  FlightLog log = excitation_flight(default_truth(), 5, 0.0, dir);
  for (auto& r : log.rows) r.u(2) = 0.01;
  ident::IdentOptions o;
  o.keep.K(4) = 7.0;
  o.keep.K(5) = 8.0;
  o.keep.delay_s(2) = 0.25;
  // WHEN no axes are named, THEN z is skipped, keeps its constants, and says why
  const ident::IdentResult r = ident::identify({log}, o);
  EXPECT_EQ(r.identified, (std::array<bool, 4>{true, true, false, true}));
  EXPECT_EQ(r.model.K(4), 7.0);
  EXPECT_EQ(r.model.K(5), 8.0);
  EXPECT_EQ(r.model.delay_s(2), 0.25);
  for (int k : {0, 1, 2, 3, 6, 7}) EXPECT_NEAR(r.model.K(k) / default_truth().K(k), 1.0, 0.05) << "K" << k + 1;
  const auto skipped = std::find_if(r.warnings.begin(), r.warnings.end(), [](const std::string& w) { return w.rfind("not identified: z,", 0) == 0; });
  ASSERT_NE(skipped, r.warnings.end());
  EXPECT_NE(skipped->find("axis u_z is not excited"), std::string::npos) << *skipped;
  EXPECT_TRUE(ident::refusal_reasons(r, std::nullopt).empty());  // the kept axis's figures are not the fit's
  // WHEN z is asked for, THEN the fit is refused, naming what is missing
  o.axes = ident::parse_axes("z,yaw");
  try {
    ident::identify({log}, o);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("axis u_z is not excited"), std::string::npos) << m;
    EXPECT_NE(m.find("command standard deviation"), std::string::npos) << m;
    EXPECT_NE(m.find("changes of level by 0.05 or more (needs >= 4)"), std::string::npos) << m;
  }
  // AND an axis left out by --axes is kept even when excited
  o.axes = ident::parse_axes("yaw");
  const ident::IdentResult y = ident::identify({log}, o);
  EXPECT_EQ(y.identified, (std::array<bool, 4>{false, false, false, true}));
  EXPECT_EQ(y.model.K(0), o.keep.K(0));
  // AND with no axis excited there is nothing to fit
  for (auto& row : log.rows) row.u = Vec4::Constant(0.01);
  o.axes.reset();
  EXPECT_THROW(ident::identify({log}, o), InputError);
  EXPECT_THROW(ident::parse_axes("vx,vz"), InputError);
}

// A lab's pulse run of one axis on the linear plant, as the neroUFV runs are: from a hover at
// 1 m, 12 s of the command stepping every 2 s between levels of alternating sign that grow, the
// log starting with the first pulse, its rows at about 30 Hz on a jittered host clock (steps of
// 0.6 to 1.6 periods of 33 ms, on the simulator's 5 ms step so that a row's command is the one
// sent at its time).
FlightLog pulse_run(const ModelParams& truth, int axis, std::uint64_t seed) {
  Params p = sim::with_default_sim(default_params());
  p.model = truth;
  sim::SimOptions o;
  o.plant = sim::PlantKind::kLinear;
  o.seed = seed;
  o.wind = false;
  sim::Simulator simulator(p, o);
  std::mt19937 rng(static_cast<std::uint32_t>(seed));
  std::uniform_real_distribution<double> step(0.6, 1.6);
  std::vector<double> times;
  for (double t = 1.0; t < 13.0; t += step(rng) / 30.0) times.push_back(0.005 * std::round(t / 0.005));
  std::vector<sim::RecordedCommand> cmds{{0.0, Vec4::Zero(), false}};
  for (int k = 0; k < 6; ++k) {
    Vec4 u = Vec4::Zero();
    u(axis) = (k % 2 == 0 ? 1.0 : -1.0) * (0.4 + 0.04 * k);
    cmds.push_back({*std::lower_bound(times.begin(), times.end(), 1.0 + 2.0 * k), u, false});
  }
  TruthState start;
  start.s(2) = 1.0;  // m
  std::vector<LogRow> rows;
  sim::fly_replay(simulator, cmds, start, 13.0, [&](const LogRow& r) { rows.push_back(r); });
  FlightLog log;
  log.source = "pulse_axis" + std::to_string(axis) + ".csv";
  auto next = times.begin();
  for (const LogRow& r : rows)
    if (next != times.end() && r.t >= *next - 1e-9) {
      if (log.rows.empty() && r.u(axis) == 0.0) continue;  // the log begins with the first pulse
      log.rows.push_back(r);
      while (next != times.end() && *next <= r.t + 1e-9) ++next;
    }
  return log;
}

TEST(Ident, ShortJitteredPulseRunsOfOneAxisEachAreFittedJointly) {
  // GIVEN four 12 s pulse runs at about 30 Hz, one axis each, of a known model
  ModelParams truth = other_truth();
  truth.delay_s = Vec4(0.2, 0.3, 0.1, 0.067);
  std::vector<FlightLog> runs;
  for (int a = 0; a < 4; ++a) runs.push_back(pulse_run(truth, a, 20 + static_cast<std::uint64_t>(a)));
  // WHEN they are identified together, from the hover they start from
  ident::IdentOptions o;
  o.delay_max_s = 0.5;
  o.from_hover = true;
  const ident::IdentResult r = ident::identify(runs, o);
  // THEN every axis is, each run its own segment; per axis the steady gain comes within 5 %, the
  // gain within 8 %, and the delay within two periods of the clock (a single run trades the
  // time constant against the delay, as the real runs do)
  EXPECT_EQ(r.identified, (std::array<bool, 4>{true, true, true, true}));
  EXPECT_EQ(r.segments.size(), 4u);
  for (int a = 0; a < 4; ++a) {
    const double k = r.model.K(2 * a), damping = r.model.K(2 * a + 1);
    EXPECT_NEAR((k / damping) / (truth.K(2 * a) / truth.K(2 * a + 1)), 1.0, 0.05) << "axis " << a;
    EXPECT_NEAR(k / truth.K(2 * a), 1.0, 0.08) << "axis " << a << ": K" << 2 * a + 1 << " = " << k;
    EXPECT_NEAR(r.model.delay_s(a), truth.delay_s(a), 0.067) << "axis " << a;
  }
  EXPECT_TRUE(ident::refusal_reasons(r, std::nullopt).empty());
  // AND taking the first pulse as in force before the log began fits worse
  ident::IdentOptions first = o;
  first.from_hover = false;
  const ident::IdentResult f = ident::identify(runs, first);
  for (std::size_t a = 0; a < 2; ++a) EXPECT_LT(f.train[a].nrmse_fit_pct, r.train[a].nrmse_fit_pct) << "axis " << a;
  // AND the pitch run alone identifies vx only: vy, z and yaw are skipped with a warning each,
  // and vy's constants and delay stay the kept ones
  o.keep = *default_params().model;
  const ident::IdentResult x = ident::identify({runs[0]}, o);
  EXPECT_EQ(x.identified, (std::array<bool, 4>{true, false, false, false}));
  EXPECT_NEAR(x.model.K(0) / truth.K(0), 1.0, 0.08);
  EXPECT_EQ(x.model.K(2), o.keep.K(2));
  EXPECT_EQ(x.model.K(3), o.keep.K(3));
  EXPECT_EQ(x.model.delay_s(1), o.keep.delay_s(1));
  ASSERT_TRUE(o.keep.sigma_K.has_value());
  EXPECT_EQ(x.sigma_K[2], (*o.keep.sigma_K)(2));  // kept with the uncertainty it came with
  EXPECT_NE(x.sigma_K[0], (*o.keep.sigma_K)(0));
  for (const char* axis : {"not identified: vy,", "not identified: z,", "not identified: yaw,"})
    EXPECT_EQ(std::count_if(x.warnings.begin(), x.warnings.end(), [&](const std::string& w) { return w.rfind(axis, 0) == 0; }), 1)
        << axis;
  // AND asking for vy on it names the axis and what is missing
  o.axes = ident::parse_axes("vx,vy");
  try {
    ident::identify({runs[0]}, o);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("axis u_vy is not excited"), std::string::npos) << e.what();
  }
}

TEST(Ident, ADelayAtTheSearchsBoundIsADoubt) {
  // GIVEN a run whose delay (0.3 s) lies beyond the search's 0.2 s
  ModelParams truth = other_truth();
  truth.delay_s = Vec4(0.3, 0.3, 0.3, 0.3);
  ident::IdentOptions o;
  o.delay_max_s = 0.2;
  o.from_hover = true;
  const ident::IdentResult r = ident::identify({pulse_run(truth, 2, 7)}, o);
  // THEN the fit says so, and is not written
  const auto reasons = ident::refusal_reasons(r, std::nullopt);
  ASSERT_FALSE(reasons.empty());
  EXPECT_NE(reasons.front().find("the delay of z stopped at --delay-max"), std::string::npos) << reasons.front();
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
  const auto segs = ident::make_segments({log}, ident::SegmentCut{});
  ASSERT_EQ(segs.size(), 2u);
  EXPECT_EQ(segs[0].t.size(), 50u);
  EXPECT_NEAR(segs[1].yaw.back() - segs[1].yaw.front(), 0.002 * 49, 1e-9);
}

TEST(Ident, SegmentsLeaveOutTheFirmwaresTakeOffAndLandingAndCutAtLostPackets) {
  FlightLog log;
  log.groups.link = true;
  for (int i = 0; i < 100; ++i) {
    LogRow r;
    r.t = i * 0.005;
    r.has_link = true;
    r.seq = static_cast<std::uint32_t>(i < 60 ? i : i + 1);  // one packet lost after row 59, its time step regular
    r.state = i < 10 ? "taking-off" : i < 40 ? "flying" : i < 80 ? "hovering" : "landing";
    log.rows.push_back(r);
  }
  const auto segs = ident::make_segments({log}, ident::SegmentCut{});
  ASSERT_EQ(segs.size(), 2u);
  EXPECT_EQ(segs[0].t.front(), 10 * 0.005);
  EXPECT_EQ(segs[0].t.size(), 50u);  // rows 10-59
  EXPECT_EQ(segs[1].t.size(), 20u);  // rows 60-79
}

TEST(Ident, PredictionErrorsSegmentsStepOverOneLostPacketNotTwo) {
  FlightLog log;
  log.groups.link = true;
  std::uint32_t seq = 0;
  double t = 0.0;
  for (int i = 0; i < 120; ++i) {
    LogRow r;
    const int lost = i == 40 ? 1 : i == 80 ? 2 : 0;  // one packet lost before row 40, two before row 80
    seq += 1 + static_cast<std::uint32_t>(lost);
    t += 0.005 * (1 + lost);
    r.t = t;
    r.has_link = true;
    r.has_u = true;
    r.seq = seq;
    r.state = "flying";
    log.rows.push_back(r);
  }
  ident::IdentOptions o;
  EXPECT_EQ(ident::make_segments({log}, ident::fit_cut(o)).size(), 3u);
  const auto segs = ident::make_segments({log}, ident::noise_cut(o));
  ASSERT_EQ(segs.size(), 2u);
  EXPECT_EQ(segs[0].t.size(), 80u);  // rows 0-79, across the one lost
  EXPECT_EQ(segs[1].t.size(), 40u);
}

TEST(Ident, RowsWithoutACommandAroundTheFlightAreLeftOutOfTheFit) {
  // GIVEN an identification flight, and the same with 2 s of rows without a command before and
  // after it (a simulated flight's landing, fly's take-off: the firmware's own climb and descent)
  FlightLog flown = read_log(std::string(COLIBRI_SOURCE_DIR) + "/datasets/excite_ardrone_seed2_60s.csv");
  FlightLog padded = flown;
  padded.rows.clear();
  for (int i = 400; i > 0; --i) {
    LogRow r = flown.rows.front();
    r.t -= 0.005 * i;
    r.has_u = false;
    r.u = Vec4::Constant(0.9);  // what a row without a command holds must not matter
    r.nav.z = 0.002 * (400 - i);
    padded.rows.push_back(r);
  }
  padded.rows.insert(padded.rows.end(), flown.rows.begin(), flown.rows.end());
  for (int i = 1; i <= 400; ++i) {
    LogRow r = flown.rows.back();
    r.t += 0.005 * i;
    r.has_u = false;
    r.nav.z -= 0.002 * i;
    padded.rows.push_back(r);
  }
  // THEN both fit the same constants and delays
  const ident::IdentResult a = ident::identify({flown}, {});
  const ident::IdentResult b = ident::identify({padded}, {});
  for (int k = 0; k < 8; ++k) EXPECT_NEAR(b.model.K(k), a.model.K(k), 1e-9 * std::abs(a.model.K(k))) << "K" << k + 1;
  EXPECT_EQ(b.model.delay_s, a.model.delay_s);
  EXPECT_EQ(b.samples, a.samples);
}

TEST(Ident, RefusesArrivalTimesUnlessForced) {
  // GIVEN an identification flight whose times are those of a capture's arrivals: 5 % of the
  // packets 13 ms late and the next ones bunched behind them, as Wi-Fi and a loaded machine give
  TempDir dir;
  FlightLog log = excitation_flight(default_truth(), 5, 0.0, dir);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  double last = -1.0;
  for (LogRow& r : log.rows) {
    const double x = u01(rng);
    r.t = std::max(last + (x < 0.05 ? 5e-5 : 1e-6), r.t + (x > 0.95 ? 0.013 : 0.001));
    last = r.t;
  }
  // WHEN identified, THEN refused, naming the log and what its times do
  try {
    ident::identify({log}, ident::IdentOptions{});
    FAIL();
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("t is not a sampling clock: "), std::string::npos) << m;
    EXPECT_NE(m.find("are under half the median period"), std::string::npos) << m;
  }
  ident::IdentOptions forced;
  forced.force = true;
  EXPECT_NO_THROW(ident::identify({log}, forced));
}

TEST(Ident, AFitThatExplainsNothingIsRefusedAndNotWritten) {
  // GIVEN a flight whose commands are played backwards: as exciting as before, and unrelated to
  // what the drone did
  TempDir dir;
  FlightLog log = read_log(std::string(COLIBRI_SOURCE_DIR) + "/datasets/excite_ardrone_seed2_60s.csv");
  std::vector<Vec4> u;
  for (const LogRow& r : log.rows) u.push_back(r.u);
  for (std::size_t i = 0; i < log.rows.size(); ++i) log.rows[i].u = u[u.size() - 1 - i];
  write_log(dir / "backwards.csv", log);
  // WHEN identified, THEN exit 3 with the first reason on the last line, and no file
  const auto r = colibri::testing::run_colibri("ident " + (dir / "backwards.csv").string() + " --out " + (dir / "m.yaml").string(), dir.path());
  EXPECT_EQ(r.status, 3) << r.out << r.err;
  EXPECT_NE(r.out.find("\nident: refused to write " + (dir / "m.yaml").string() + ": "), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("colibri: ident: the z fit (restarted every 10 s) on the training logs is -"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "m.yaml"));
  // and with --force it is written, and says why it should not have been
  const auto f = colibri::testing::run_colibri("ident " + (dir / "backwards.csv").string() + " --force --out " + (dir / "m.yaml").string(), dir.path());
  EXPECT_EQ(f.status, 0) << f.err;
  const Params p = read_params(dir / "m.yaml");
  ASSERT_FALSE(p.meta.warnings.empty());
  EXPECT_EQ(p.meta.warnings.front().rfind("written with --force: ", 0), 0u) << p.meta.warnings.front();
}

TEST(Ident, TheFitAndTheRuntimeReadTheSameCommandAtSampleBoundaries) {
  // GIVEN a log at 200 Hz whose times carry the rounding of a running sum, with a new command on
  // every row, and delays of whole periods (what the delay search tries)
  FlightLog log;
  double t = 0.0;
  for (int i = 0; i < 400; ++i) {
    LogRow r;
    r.t = t;
    r.u = Vec4::Constant(0.001 * i);
    log.rows.push_back(r);
    t += 0.005;
  }
  const auto segs = ident::make_segments({log}, ident::SegmentCut{});
  ASSERT_EQ(segs.size(), 1u);
  // the runtime's history, as fly() fills it: each command pushed at its row's time
  CommandHistory flown;
  for (const LogRow& r : log.rows) flown.push(r.t, r.u);
  for (int k = 1; k <= 100; ++k) {
    const double delay = k * 0.005;
    int off = 0;
    for (std::size_t i = static_cast<std::size_t>(k); i < log.rows.size(); ++i) {
      // WHEN both look up the command acting at each sample, `delay` after it was sent
      const Vec4 fit = segs[0].commands->delayed(log.rows[i].t, Vec4::Constant(delay));
      const Vec4 run = flown.delayed(log.rows[i].t, Vec4::Constant(delay));
      // THEN both read the same command: the one of the row k periods back, not its neighbour
      EXPECT_EQ(fit, run) << "row " << i << " delay " << delay;
      off += fit != log.rows[i - static_cast<std::size_t>(k)].u ? 1 : 0;
    }
    EXPECT_EQ(off, 0) << "delay " << delay;
  }
}

}  // namespace
}  // namespace colibri
