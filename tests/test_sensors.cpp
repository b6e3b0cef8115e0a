// Simulated navdata: noise levels, bias-driven drift, outliers, loss and bursts; wind gusts.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "colibri/core/odometry.hpp"
#include "colibri/sim/sensors.hpp"

namespace colibri::sim {
namespace {

double sample_std(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

TruthState hover() {
  TruthState t;
  t.s << 0.5, -0.3, 1.2, 0.4, 0.0, 0.0, 0.0, 0.0;
  t.roll = 0.02;
  t.pitch = -0.01;
  return t;
}

TEST(Navdata, WhiteNoiseHasTheConfiguredStandardDeviation) {
  NavdataSimParams p = default_sim_params().navdata;
  // Isolate the white noise: no outliers, no bias, no drift, no sonar offset, no loss.
  p.altitude_outlier_probability = 0.0;
  p.altitude_offset = 0.0;
  p.velocity_bias = 0.0;
  p.yaw_drift = 0.0;
  p.loss_probability = 0.0;
  NavdataSensor s(p, Rng(101), Rng(202));
  const TruthState t = hover();
  std::vector<double> z, vx, vy, roll, pitch, yaw;
  for (int i = 0; i < 10000; ++i) {
    auto n = s.sample(i * 0.005, t);
    ASSERT_TRUE(n.has_value());
    z.push_back(n->z - 1.2);
    vx.push_back(n->vx_b);
    vy.push_back(n->vy_b);
    roll.push_back(n->roll - 0.02);
    pitch.push_back(n->pitch + 0.01);
    yaw.push_back(n->yaw - 0.4);
  }
  // The sonar's noise grows with the tilt: hover() leans by hypot(0.02, 0.01) rad.
  const double sonar = p.altitude_noise + p.altitude_noise_tilt * std::hypot(0.02, 0.01);
  EXPECT_NEAR(sample_std(z), sonar, 0.1 * p.altitude_noise);
  EXPECT_NEAR(sample_std(vx), p.velocity_noise, 0.1 * p.velocity_noise);
  EXPECT_NEAR(sample_std(vy), p.velocity_noise, 0.1 * p.velocity_noise);
  EXPECT_NEAR(sample_std(roll), p.attitude_noise, 0.1 * p.attitude_noise);
  EXPECT_NEAR(sample_std(pitch), p.attitude_noise, 0.1 * p.attitude_noise);
  EXPECT_NEAR(sample_std(yaw), p.yaw_noise, 0.1 * p.yaw_noise);
}

// The sonar's offset wanders slowly (Gauss-Markov, started stationary) and its noise grows with
// the tilt: at 0.3 rad, by 0.03 m/rad x 0.3 rad.
TEST(Navdata, TheSonarsOffsetWandersAndItsNoiseGrowsWithTheTilt) {
  NavdataSimParams p = default_sim_params().navdata;
  p.altitude_outlier_probability = 0.0;
  p.loss_probability = 0.0;
  std::vector<double> offsets;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    NavdataSensor s(p, Rng(seed), Rng(seed + 1000));
    offsets.push_back(s.sample(0.0, hover())->z - 1.2);
  }
  // Across seeds, the first sample's error: the offset's spread and the noise's, together.
  const double level = p.altitude_noise + p.altitude_noise_tilt * std::hypot(0.02, 0.01);
  EXPECT_NEAR(sample_std(offsets), std::hypot(p.altitude_offset, level), 0.0015);
  p.altitude_offset = 0.0;
  TruthState tilted = hover();
  tilted.roll = 0.3;
  tilted.pitch = 0.0;
  NavdataSensor s(p, Rng(7), Rng(8));
  std::vector<double> z;
  for (int i = 0; i < 10000; ++i) z.push_back(s.sample(i * 0.005, tilted)->z - 1.2);
  EXPECT_NEAR(sample_std(z), p.altitude_noise + 0.3 * p.altitude_noise_tilt, 0.0008);
}

double mean_drift_after(double seconds, const NavdataSimParams& p, int seeds) {
  double sum = 0;
  const TruthState t = hover();
  for (int seed = 0; seed < seeds; ++seed) {
    NavdataSensor s(p, Rng(1000 + static_cast<std::uint64_t>(seed)), Rng(7));
    DeadReckoner dr(t.s.head<2>());
    const int n = static_cast<int>(seconds / 0.005);
    for (int i = 0; i <= n; ++i)
      if (auto m = s.sample(i * 0.005, t)) dr.add(*m);
    sum += (dr.position() - t.s.head<2>()).norm();
  }
  return sum / seeds;
}

TEST(Navdata, VelocityBiasMakesDeadReckoningDriftTensOfCentimetresAMinute) {
  NavdataSimParams p = default_sim_params().navdata;
  const double with_bias = mean_drift_after(60.0, p, 20);
  p.velocity_bias = 0.0;
  const double white_only = mean_drift_after(60.0, p, 20);
  // Real AR.Drone 2.0 flights drift 0.35-0.6 m a minute; white noise alone integrates to ~3 cm.
  EXPECT_GT(with_bias, 0.2);
  EXPECT_LT(with_bias, 1.0);
  EXPECT_LT(white_only, 0.06);
}

TEST(Navdata, AltitudeOutliersComeAtTheConfiguredRate) {
  NavdataSimParams p = default_sim_params().navdata;
  p.altitude_outlier_probability = 0.01;
  p.loss_probability = 0.0;
  NavdataSensor s(p, Rng(5), Rng(6));
  int outliers = 0;
  for (int i = 0; i < 20000; ++i)
    if (auto n = s.sample(i * 0.005, hover()); n && std::abs(n->z - 1.2) > 0.05) ++outliers;
  // 1 % of 20,000 samples, less the sixth of them that land within 5 cm of the truth: 167 +- 13.
  EXPECT_GT(outliers, 125);
  EXPECT_LT(outliers, 210);
}

TEST(Navdata, IndependentLossDropsTheConfiguredShare) {
  NavdataSimParams p = default_sim_params().navdata;
  p.loss_probability = 0.1;
  NavdataSensor s(p, Rng(1), Rng(2));
  for (int i = 0; i < 20000; ++i) s.sample(i * 0.005, hover());
  EXPECT_EQ(s.stats().scheduled, 20000u);
  EXPECT_NEAR(static_cast<double>(s.stats().delivered) / 20000.0, 0.9, 0.01);
}

TEST(Navdata, BurstsDropTheRateToAFewHertz) {
  NavdataSimParams p = default_sim_params().navdata;
  p.loss_probability = 0.0;
  p.burst_rate = 0.05;  // one burst every 20 s on average
  NavdataSensor s(p, Rng(1), Rng(3));
  std::vector<double> times;
  for (int i = 0; i < 200 * 120; ++i)
    if (s.sample(i * 0.005, hover())) times.push_back(i * 0.005);
  ASSERT_GT(s.stats().in_burst, 1000u);
  // Inside bursts packets come 1 / burst_packet_rate apart; count those gaps.
  int burst_gaps = 0;
  for (std::size_t i = 1; i < times.size(); ++i)
    if (std::abs(times[i] - times[i - 1] - 1.0 / p.burst_packet_rate) < 0.006) ++burst_gaps;
  EXPECT_NEAR(burst_gaps, static_cast<double>(s.stats().in_burst) / 40.0, 5.0);
}

TEST(Navdata, DemoModeRateIsRespected) {
  NavdataSimParams p = default_sim_params().navdata;
  p.rate = 15.0;
  p.loss_probability = 0.0;
  NavdataSensor s(p, Rng(1), Rng(2));
  int n = 0;
  for (int i = 0; i < 200 * 60; ++i)
    if (s.sample(i * 0.005, hover())) ++n;
  EXPECT_NEAR(n, 900, 1);
}

TEST(Wind, GustsHaveTheConfiguredSpreadAndCanBeTurnedOff) {
  WindParams p = default_sim_params().wind;
  Wind w(p, Rng(9), true);
  std::vector<double> x;
  for (int i = 0; i < 200 * 2000; ++i) x.push_back(w.advance(0.005)(0));
  EXPECT_NEAR(sample_std(x), p.gust_std, 0.1 * p.gust_std);
  Wind off(p, Rng(9), false);
  EXPECT_EQ(off.advance(0.005).norm(), 0.0);
}

// A mixed sequence of draws: an odd count of normals before the tape's end, so that the normal
// distribution's spare value (it makes them in pairs) is what decides the draw after it.
std::vector<double> draws(Rng& r, int n) {
  std::vector<double> v;
  for (int i = 0; i < n; ++i) {
    if (i % 4 == 3)
      v.push_back(r.uniform(-2.0, 3.0));
    else if (i % 7 == 5)
      v.push_back(static_cast<double>(r.bits() >> 11));
    else
      v.push_back(r.normal());
  }
  return v;
}

TEST(Rng, AReplayReturnsTheRecordedDrawsAndGoesOnAsTheRecordingGeneratorWould) {
  Rng live(77);
  const std::vector<double> expected = draws(live, 60);
  DrawTape tape;
  Rng rec = Rng::recording(77, &tape);
  const std::vector<double> recorded = draws(rec, 25);
  ASSERT_EQ(tape.values.size(), 25u);
  EXPECT_EQ(recorded, std::vector<double>(expected.begin(), expected.begin() + 25));
  // The replay: 25 from the tape, then 35 regenerated past its end.
  Rng replay = Rng::replaying(77, &tape);
  EXPECT_EQ(draws(replay, 60), expected);
  // A generator of another seed would have drawn otherwise: the comparison can fail.
  Rng other(78);
  EXPECT_NE(draws(other, 60), expected);
}

TEST(Rng, AReplayAskedForAnotherKindOfDrawThrows) {
  DrawTape tape;
  Rng rec = Rng::recording(5, &tape);
  rec.normal();
  rec.uniform();
  Rng replay = Rng::replaying(5, &tape);
  replay.normal();
  EXPECT_THROW(replay.normal(), std::logic_error);
}

}  // namespace
}  // namespace colibri::sim
