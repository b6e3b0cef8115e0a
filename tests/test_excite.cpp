// Identification flights: the room is kept, every channel is excited, the same seed gives the same
// bytes, another seed another log; the simulator delivers fixes late by the camera latency.
#include <gtest/gtest.h>

#include <cmath>

#include "colibri/core/flight_log.hpp"
#include "colibri/sim/excite.hpp"
#include "colibri/sim/replay.hpp"
#include "test_helpers.hpp"

namespace colibri::sim {
namespace {

using colibri::testing::read_text;
using colibri::testing::TempDir;

ExciteSummary fly(PlantKind plant, std::uint64_t seed, double duration, const std::filesystem::path& out,
                  const Params& p = with_default_sim(default_params())) {
  SimOptions o;
  o.plant = plant;
  o.seed = seed;
  Simulator sim(p, o);
  ExciteOptions eo;
  eo.duration_s = duration;
  LogWriter w(out, excitation_log_groups());
  const auto s = fly_excitation(sim, eo, seed, w);
  w.close();
  return s;
}

class ExciteBothPlants : public ::testing::TestWithParam<PlantKind> {};

TEST_P(ExciteBothPlants, StaysInTheRoomAndExcitesEveryChannel) {
  TempDir dir;
  const auto s = fly(GetParam(), 3, 180.0, dir / "f.csv");
  EXPECT_GT(s.min_w(0), -1.5);
  EXPECT_LT(s.max_w(0), 1.5);
  EXPECT_GT(s.min_w(1), -1.5);
  EXPECT_LT(s.max_w(1), 1.5);
  EXPECT_GT(s.min_w(2), 0.0);
  EXPECT_LT(s.max_w(2), 2.0);
  const FlightLog log = read_log(dir / "f.csv");
  EXPECT_NEAR(static_cast<double>(log.rows.size()), 180.0 * 200.0, 180.0 * 200.0 * 0.02);
  for (int a = 0; a < 4; ++a) {
    int sign_changes = 0;
    double var = 0;
    for (std::size_t i = 1; i < log.rows.size(); ++i) {
      if (log.rows[i].u(a) * log.rows[i - 1].u(a) < 0) ++sign_changes;
      var += log.rows[i].u(a) * log.rows[i].u(a);
    }
    var /= static_cast<double>(log.rows.size());
    EXPECT_GT(sign_changes, 100) << "axis " << a;
    EXPECT_GT(var, 0.02) << "axis " << a;
  }
  EXPECT_GT(s.fixes, 1000u);
}

INSTANTIATE_TEST_SUITE_P(Plants, ExciteBothPlants, ::testing::Values(PlantKind::kLinear, PlantKind::kArdrone),
                         [](const auto& i) { return std::string(plant_name(i.param)); });

TEST(Excite, SameSeedSameBytesOtherSeedOtherLog) {
  TempDir dir;
  fly(PlantKind::kArdrone, 5, 20.0, dir / "a.csv");
  fly(PlantKind::kArdrone, 5, 20.0, dir / "b.csv");
  fly(PlantKind::kArdrone, 6, 20.0, dir / "c.csv");
  const std::string a = read_text(dir / "a.csv");
  ASSERT_GT(a.size(), 100000u);
  EXPECT_EQ(a, read_text(dir / "b.csv"));
  EXPECT_NE(a, read_text(dir / "c.csv"));
}

// The excitation flight's commands, replayed with its seed from its first state, fly it again: the
// same physics steps under the same commands and the same draws.
TEST(Replay, AnExcitationFlightReplayedIsThatFlight) {
  TempDir dir;
  // The replay starts from the log's reported attitude: without its noise, the truth's.
  Params p = with_default_sim(default_params());
  SimParams s = sim_params(p, "the test");
  s.navdata.attitude_noise = 0.0;
  set_sim_params(p, s);
  fly(PlantKind::kArdrone, 4, 15.0, dir / "excite.csv", p);
  const FlightLog original = read_log(dir / "excite.csv");
  std::vector<RecordedCommand> cmds;
  for (const LogRow& r : original.rows) cmds.push_back({r.t, r.u, false});
  SimOptions o;
  o.seed = 4;
  Simulator sim(p, o);
  std::vector<LogRow> rows;
  const ReplaySummary sum =
      fly_replay(sim, cmds, start_state(original.rows.front()), original.rows.back().t, [&](const LogRow& r) { rows.push_back(r); });
  ASSERT_EQ(rows.size(), original.rows.size());
  EXPECT_EQ(sum.rows, rows.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    ASSERT_NEAR(rows[i].t, original.rows[i].t, 1e-9);
    worst = std::max(worst, (rows[i].gt.head<3>() - original.rows[i].gt.head<3>()).cwiseAbs().maxCoeff());
  }
  // The log's nine digits are all that differ.
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT((original.rows.back().gt.head<2>() - original.rows.front().gt.head<2>()).norm(), 0.05);
}

TEST(Simulator, VisualFixesArriveOneLatencyAfterCapture) {
  const Params p = with_default_sim(default_params());
  SimOptions o;
  o.plant = PlantKind::kLinear;
  Simulator sim(p, o);
  TruthState s0;
  s0.s(kZ) = 1.2;
  sim.reset(s0);
  int fixes = 0;
  for (int i = 0; i < 600; ++i) {
    const auto out = sim.step(Vec4::Zero());
    if (out.fix) {
      EXPECT_NEAR(out.t - out.fix->t_capture, default_sim_params().camera.latency, 0.0051);
      ++fixes;
    }
  }
  EXPECT_NEAR(fixes, 90 - 3, 2);  // 30 Hz for 3 s, less those still in flight
}

TEST(Simulator, ScheduledPushesChangeTheVelocity) {
  Params p = with_default_sim(default_params());
  SimParams s = default_sim_params();
  s.pushes = {Push{1.0, Vec3(0.5, 0.0, 0.0)}};
  set_sim_params(p, s);
  SimOptions o;
  o.plant = PlantKind::kLinear;
  o.wind = false;
  Simulator sim(p, o);
  TruthState s0;
  s0.s(kZ) = 1.2;
  sim.reset(s0);
  bool seen = false;
  for (int i = 0; i < 300; ++i) {
    const auto out = sim.step(Vec4::Zero());
    if (out.pushed) {
      seen = true;
      EXPECT_NEAR(out.t, 1.0, 1e-9);
      EXPECT_NEAR(sim.truth().s(kXDot), 0.5, 1e-9);
    }
  }
  EXPECT_TRUE(seen);
}

}  // namespace
}  // namespace colibri::sim
