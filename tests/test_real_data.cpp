// Real AR.Drone 2.0 data in every stage, imported with the shipped maps: identification on the
// pulse runs of ../shared/fixtures/ardrone/pulses (the neroUFV lab's, one PCMD channel each, 12 s
// at about 30 Hz, OptiTrack), the filter on the tud-cor hover flights of .../flights (navdata at
// 200 Hz, OptiTrack on a clock of its own). Skipped, saying so, where the fixtures are not.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>

#include "colibri/ident/identify.hpp"
#include "colibri/importers/table.hpp"
#include "colibri/tuning/filter_tuning.hpp"
#include "test_helpers.hpp"

namespace colibri {
namespace {

using colibri::testing::TempDir;

std::filesystem::path map_path(const char* name) { return std::filesystem::path(COLIBRI_SOURCE_DIR) / "datasets/maps" / name; }

// The runs by the channel they pulse.
std::map<std::string, FlightLog> pulse_runs(const std::filesystem::path& fx) {
  const importers::TableMap map = importers::read_map(map_path("neroufv_pulse.yaml"), importers::TableMap::Role::kLog);
  std::map<std::string, FlightLog> out;
  for (const auto& entry : std::filesystem::directory_iterator(fx / "pulses"))
    for (const char* channel : {"gaz", "pitch", "roll", "yaw"})
      if (entry.path().filename().string().find(std::string("_") + channel + "_") != std::string::npos)
        out[channel] = importers::to_log(importers::apply_map(importers::read_table(entry.path()), map));
  return out;
}

ident::IdentResult identify_axis(const FlightLog& run, const char* axis) {
  ident::IdentOptions o;
  o.axes = ident::parse_axes(axis);
  o.delay_max_s = 0.8;  // the lab's delays include its Wi-Fi and capture path
  o.from_hover = true;  // each run begins with its first pulse, from a hover
  return ident::identify({run}, o);
}

TEST(IdentReal, EachPulseRunIdentifiesItsAxis) {
  const auto fx = colibri::testing::fixtures_dir();
  if (fx.empty()) GTEST_SKIP() << "no ../shared/fixtures/ardrone: the real pulse runs are not here";
  auto runs = pulse_runs(fx);
  ASSERT_EQ(runs.size(), 4u);
  // Tilt to horizontal speed: about 6 m/s^2 per unit, the speed decaying over seconds (a near
  // integrator), and 0.4 s (pitch) to 0.63 s (roll) from command to motion, beyond the lab's
  // 0.40-0.47 s on roll as this run's plain fit is too (0.69 s). Free-run fit over 50 %.
  for (const auto& [channel, axis, lane] : {std::tuple{"pitch", "vx", 0}, std::tuple{"roll", "vy", 1}}) {
    const ident::IdentResult r = identify_axis(runs[channel], axis);
    EXPECT_NEAR(r.model.K(2 * lane), 5.8, 0.5) << channel;
    EXPECT_GT(1.0 / r.model.K(2 * lane + 1), 2.0) << channel << ": decay time, s";
    EXPECT_GE(r.model.delay_s(lane), 0.39) << channel;
    EXPECT_LE(r.model.delay_s(lane), 0.67) << channel;
    EXPECT_GT(r.train[static_cast<std::size_t>(lane)].nrmse_fit_pct, 50.0) << channel;
    EXPECT_TRUE(ident::refusal_reasons(r, std::nullopt).empty()) << channel;
  }
  // Gaz to vertical speed: 0.83-0.95 m/s per unit at steady state, as the lab's fits; this run
  // puts 0.03 s in the delay and 0.46 s in the time constant (their sum inside the lab's
  // 0.37-0.53 s). Its free-run fit stays low: the first pulse takes 0.8 s to leave the hover
  // and the descent 0.55 s, the others 0.05-0.1 s, which no one delay follows.
  const ident::IdentResult z = identify_axis(runs["gaz"], "z");
  const double vz_gain = z.model.K(4) / z.model.K(5), lag = z.model.delay_s(2) + 1.0 / z.model.K(5);
  EXPECT_GE(vz_gain, 0.83);
  EXPECT_LE(vz_gain, 0.95);
  EXPECT_GE(lag, 0.37);
  EXPECT_LE(lag, 0.53);
  EXPECT_GT(z.train[2].nrmse_fit_pct, 20.0);
  // Yaw to yaw rate: 2.3 rad/s per unit at steady state (the run's plain fit: 2.0).
  const ident::IdentResult y = identify_axis(runs["yaw"], "yaw");
  EXPECT_NEAR(y.model.K(6) / y.model.K(7), 2.3, 0.2);
}

TEST(IdentReal, ThePulseRunsFigureTwoIsDrawn) {
  const auto fx = colibri::testing::fixtures_dir();
  if (fx.empty()) GTEST_SKIP() << "no ../shared/fixtures/ardrone: the real pulse runs are not here";
  TempDir dir;
  const std::string src = COLIBRI_SOURCE_DIR;
  std::filesystem::path pitch;
  for (const auto& entry : std::filesystem::directory_iterator(fx / "pulses"))
    if (entry.path().filename().string().find("_pitch_") != std::string::npos) pitch = entry.path();
  auto r = colibri::testing::run_colibri("import " + pitch.string() + " --map " + src + "/datasets/maps/neroufv_pulse.yaml --out " +
                                             (dir / "pitch.csv").string(),
                                         dir.path());
  ASSERT_EQ(r.status, 0) << r.err;
  r = colibri::testing::run_colibri("ident " + (dir / "pitch.csv").string() + " --axes vx --from-hover --delay-max 0.8 --out " +
                                        (dir / "pitch.yaml").string() + " --report " + (dir / "report").string(),
                                    dir.path());
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* f : {"report.md", "fig2_vx.png", "fig2_vx.svg"}) EXPECT_TRUE(std::filesystem::exists(dir / "report" / f)) << f;
  EXPECT_NE(colibri::testing::read_text(dir / "report" / "report.md").find("vx"), std::string::npos);
}

TEST(IdentReal, TheFourRunsTogetherIdentifyEveryAxis) {
  const auto fx = colibri::testing::fixtures_dir();
  if (fx.empty()) GTEST_SKIP() << "no ../shared/fixtures/ardrone: the real pulse runs are not here";
  std::vector<FlightLog> runs;
  for (auto& [channel, log] : pulse_runs(fx)) runs.push_back(std::move(log));
  ident::IdentOptions o;
  o.delay_max_s = 0.8;
  o.from_hover = true;
  const ident::IdentResult r = ident::identify(runs, o);
  EXPECT_EQ(r.identified, (std::array<bool, 4>{true, true, true, true}));
  EXPECT_EQ(r.segments.size(), 4u);
  // The same figures as each run alone, within their uncertainties.
  EXPECT_NEAR(r.model.K(0), 5.8, 0.5);
  EXPECT_NEAR(r.model.K(2), 5.8, 0.5);
  EXPECT_NEAR(r.model.K(4) / r.model.K(5), 0.87, 0.04);
  EXPECT_TRUE(ident::refusal_reasons(r, std::nullopt).empty());
}

TEST(IdentReal, PredictionErrorDoesNotAnswerFromAPulseRun) {
  const auto fx = colibri::testing::fixtures_dir();
  if (fx.empty()) GTEST_SKIP() << "no ../shared/fixtures/ardrone: the real pulse runs are not here";
  auto runs = pulse_runs(fx);
  // Two pulses in 12 s: the noise model can take the response for noise. The fit says so and
  // is refused, rather than giving gaz a 0.5 s delay.
  for (const auto& [channel, axis] : {std::pair{"gaz", "z"}, std::pair{"yaw", "yaw"}}) {
    ident::IdentOptions o;
    o.axes = ident::parse_axes(axis);
    o.delay_max_s = 0.8;
    o.from_hover = true;
    o.disturbance = true;
    const std::vector<std::string> why = ident::refusal_reasons(ident::identify({runs[channel]}, o), std::nullopt);
    ASSERT_FALSE(why.empty()) << channel;
    EXPECT_NE(why.front().find("by prediction error (--disturbance)"), std::string::npos) << channel << ": " << why.front();
  }
  // Its horizontal fit is output error's, whatever --disturbance says.
  ident::IdentOptions o;
  o.axes = ident::parse_axes("vx");
  o.delay_max_s = 0.8;
  o.from_hover = true;
  const ident::IdentResult plain = ident::identify({runs["pitch"]}, o);
  o.disturbance = true;
  const ident::IdentResult pe = ident::identify({runs["pitch"]}, o);
  EXPECT_EQ(pe.model.K(0), plain.model.K(0));
  EXPECT_EQ(pe.model.delay_s(0), plain.model.delay_s(0));
}

// A tud-cor hover flight with its OptiTrack as gt_*, the clocks lined up by altitude.
FlightLog hover_flight(const std::filesystem::path& fx, const std::string& name, const char* nav_map, const char* truth_map) {
  using namespace importers;
  const Mapped nav = apply_map(read_table(fx / "flights" / (name + "_ardrone_navdata.csv")), read_map(map_path(nav_map), TableMap::Role::kLog));
  const Mapped truth =
      apply_map(read_table(fx / "flights" / (name + "_optitrack.csv")), read_map(map_path(truth_map), TableMap::Role::kTruth));
  const FlightLog log = to_log(nav);
  return add_truth(log, truth, align_altitude(log, truth, 10.0, 0.9).offset_s);
}

TEST(FilterReal, TunedOnOneHoverFlightItBeatsTheNavdataOnTheOther) {
  const auto fx = colibri::testing::fixtures_dir();
  if (fx.empty()) GTEST_SKIP() << "no ../shared/fixtures/ardrone: the real flights are not here";
  // GIVEN the 63 s flight to tune on, and the 18.5 s one, which turns twice, held out
  const FlightLog train = hover_flight(fx, "expData10_29_25", "tudcor_navdata_m.yaml", "tudcor_optitrack.yaml");
  const FlightLog held_out = hover_flight(fx, "expData7_24_8", "tudcor_navdata_mm.yaml", "tudcor_optitrack_7_24_8.yaml");
  // WHEN the filter (navdata only: no fixes, no commands) is tuned against the truth
  const Params p = read_params(std::filesystem::path(COLIBRI_SOURCE_DIR) / "datasets/ardrone_model.yaml");
  const tuning::FilterTuningResult r = tuning::tune_filter({train}, p, tuning::FilterTuningOptions{});
  const tuning::Validation v = tuning::validate_filter({held_out}, p, r);
  // THEN on the held-out flight its velocity beats the untuned filter's and the navdata's own
  EXPECT_LT(v.after.velocity_rmse, v.before.velocity_rmse);
  EXPECT_LT(v.after.velocity_rmse, v.after.navdata_velocity_rmse);
  EXPECT_LT(r.after.velocity_rmse, 0.85 * r.after.navdata_velocity_rmse);  // on its own flight by much more
  // and its height (less motion capture's offset) beats the untuned filter's and is the sonar's:
  // the sonar's error is slow, and nothing else measures the height
  EXPECT_LT(v.after.z_rmse_unbiased, v.before.z_rmse_unbiased);
  EXPECT_NEAR(v.after.z_rmse_unbiased / v.after.navdata_z_rmse_unbiased, 1.0, 0.01);
  // and the figures say they come from a flight with truth but no fixes
  EXPECT_TRUE(v.after.has_truth);
  EXPECT_FALSE(v.after.has_fixes);
}

}  // namespace
}  // namespace colibri
