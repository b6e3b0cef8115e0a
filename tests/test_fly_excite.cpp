// The runtime's identification flight: held on the estimate, it identifies the plant it flew; the
// mark hidden, it hovers, resumes, and identification leaves the hover out.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "colibri/core/flight_log.hpp"
#include "colibri/emulator/emulator.hpp"
#include "colibri/flight/ardrone_link.hpp"
#include "colibri/flight/runtime.hpp"
#include "colibri/ident/identify.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/sim/params.hpp"
#include "colibri/sim/plant.hpp"
#include "colibri/sim/random.hpp"
#include "colibri/simflight/simulate.hpp"
#include "emulator_helpers.hpp"
#include "test_helpers.hpp"

namespace colibri::flight {
namespace {

using colibri::testing::TempDir;

struct Flown {
  FlightSummary sum;
  FlightLog log;
};

// The excite mission in the simulator, the linear plant (model (3) exactly, the parameters' K and
// delays), geometric fixes.
Flown fly_excite(const TempDir& dir, double duration_s, std::optional<TimeWindow> vision_off = {}) {
  const Params p = sim::with_default_sim(default_params());
  FlightOptions o;
  o.duration_s = duration_s;
  o.vision_off = vision_off;
  ExcitationOptions e;
  e.hold_gain = 0.6;
  e.amplitude = 0.4;
  e.seed = 11;
  o.excitation = e;
  simflight::SimulateOptions so;
  so.plant = "linear";
  so.seed = 3;
  so.render = false;
  const auto m = missions::builtin("excite");
  Flown f;
  {
    LogWriter w(dir / "excite.csv", flight_log_groups());
    f.sum = simflight::simulate_mission(p, *m, so, o, &w);
    w.close();
  }
  f.log = read_log(dir / "excite.csv");
  return f;
}

std::vector<std::pair<double, std::string>> events_of(const FlightLog& log) {
  std::vector<std::pair<double, std::string>> out;
  for (const LogRow& r : log.rows)
    if (!r.event.empty()) out.emplace_back(r.t, r.event);
  return out;
}

TEST(FlyExcite, HeldOnItsEstimateItIdentifiesThePlantItFlew) {
  TempDir dir;
  const Flown f = fly_excite(dir, 120.0);
  EXPECT_EQ(f.sum.end_cause, EndCause::kCompleted) << f.sum.end_reason;
  EXPECT_NEAR(f.sum.excited_s, 112.0, 0.1);
  for (std::size_t a = 0; a < 4; ++a) EXPECT_GE(f.sum.sign_changes[a], 100u) << kAxisNames[a];
  // The log says what was flown, and where the excitation was on.
  const auto ev = events_of(f.log);
  const auto on = std::find_if(ev.begin(), ev.end(), [](const auto& e) { return e.second.rfind("excite: on, seed 11,", 0) == 0; });
  ASSERT_NE(on, ev.end());
  EXPECT_NEAR(on->first, 5.0, 0.01);
  const auto off = std::find_if(ev.begin(), ev.end(), [](const auto& e) { return e.second == "excite: off, holding before landing"; });
  ASSERT_NE(off, ev.end());
  EXPECT_NEAR(off->first, 117.0, 0.01);
  // The truth stayed inside the box `fly excite` offers: 1.2 m each way, 0.3 to 2.2 m high.
  Vec3 lo = Vec3::Constant(1e9), hi = Vec3::Constant(-1e9);
  for (const LogRow& r : f.log.rows) {
    lo = lo.cwiseMin(r.gt.head<3>());
    hi = hi.cwiseMax(r.gt.head<3>());
  }
  EXPECT_GT(lo.minCoeff(), -1.2);
  EXPECT_LT(hi.head<2>().maxCoeff(), 1.2);
  EXPECT_GT(lo(2), 0.3);
  EXPECT_LT(hi(2), 2.2);
  // Closed loop, but the hold soft against the excitation: every constant within 3 % of the plant's.
  ident::IdentOptions io;
  const ident::IdentResult r = ident::identify({f.log}, io);
  const ModelParams truth = *default_params().model;
  for (int k = 0; k < 8; ++k) EXPECT_NEAR(r.model.K(k), truth.K(k), 0.03 * truth.K(k)) << "K" << k + 1;
  for (int a = 0; a < 4; ++a) EXPECT_NEAR(r.model.delay_s(a), truth.delay_s(a), 0.0101) << kAxisNames[static_cast<std::size_t>(a)];
}

// The excite mission on the `ardrone` plant of the default simulator (its firmware loops and the
// air's wander in them), geometric fixes, flown as `simulate excite --pilot runtime --seed S`.
FlightLog fly_excite_ardrone(const TempDir& dir, std::uint64_t seed) {
  const Params p = sim::with_default_sim(default_params());
  FlightOptions o;
  o.duration_s = 120.0;
  ExcitationOptions e;
  e.seed = sim::derive_seed(seed, sim::Source::kExcitation);
  o.excitation = e;
  simflight::SimulateOptions so;
  so.plant = "ardrone";
  so.seed = seed;
  so.render = false;
  const auto m = missions::builtin("excite");
  const std::string name = "excite" + std::to_string(seed) + ".csv";
  {
    LogWriter w(dir / name, flight_log_groups());
    const FlightSummary sum = simflight::simulate_mission(p, *m, so, o, &w);
    w.close();
    EXPECT_EQ(sum.end_cause, EndCause::kCompleted) << sum.end_reason;
  }
  return read_log(dir / name);
}

TEST(FlyExcite, OnTheFirmwaresLoopsTheDisturbanceFitFindsWhatTheWanderHides) {
  // The ardrone plant's vertical-speed and yaw-rate loops are first order behind a delay: their
  // K5..K8 and delays are known exactly. The heading and height wanders inside them, which the
  // hold answers, bias output error; prediction error with a noise model does not.
  const sim::ExactVerticalYaw plant = sim::exact_vertical_yaw(sim::sim_params(sim::with_default_sim(default_params()), "test").ardrone);
  const double truth[4] = {plant.k5, plant.k6, plant.k7, plant.k8};
  TempDir dir;
  constexpr int kSeeds = 4;
  std::array<double, 4> mean_oe{}, mean_pe{};
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const FlightLog log = fly_excite_ardrone(dir, static_cast<std::uint64_t>(seed));
    ident::IdentOptions oe;
    oe.axes = std::array<bool, 4>{false, false, true, true};
    ident::IdentOptions pe = oe;
    pe.disturbance = true;
    const ident::IdentResult a = ident::identify({log}, oe), b = ident::identify({log}, pe);
    for (int k = 0; k < 4; ++k) {
      mean_oe[static_cast<std::size_t>(k)] += a.model.K(4 + k) / kSeeds;
      mean_pe[static_cast<std::size_t>(k)] += b.model.K(4 + k) / kSeeds;
      // One flight's constants spread by about 10 % over seeds: each within 15 %.
      EXPECT_NEAR(b.model.K(4 + k), truth[k], 0.15 * truth[k]) << "seed " << seed << ", K" << 5 + k;
    }
    EXPECT_NEAR(b.model.delay_s(2), plant.delay_z_s, 0.0201) << "seed " << seed;
    EXPECT_NEAR(b.model.delay_s(3), plant.delay_yaw_s, 0.0101) << "seed " << seed;
  }
  for (int k = 0; k < 4; ++k)
    EXPECT_NEAR(mean_pe[static_cast<std::size_t>(k)], truth[k], 0.10 * truth[k]) << "K" << 5 + k << " by prediction error";
  // Output error, on the same flights, lands far below the loops' damping: the bias the noise model removes.
  EXPECT_LT(mean_oe[1], 0.85 * truth[1]) << "K6 by output error";
  EXPECT_LT(mean_oe[3], 0.85 * truth[3]) << "K8 by output error";
}

TEST(FlyExcite, TheMarkHiddenItHoversResumesAndIdentificationLeavesTheHoverOut) {
  TempDir dir;
  const Flown f = fly_excite(dir, 90.0, TimeWindow{40.0, 45.0});
  EXPECT_EQ(f.sum.end_cause, EndCause::kCompleted) << f.sum.end_reason;
  std::string order;
  double hover_from = -1.0, hover_to = -1.0;
  for (const auto& [t, e] : events_of(f.log)) {
    if (t < 39.0 || t > 47.0) continue;
    order += e + "\n";
    if (e.rfind("hover:", 0) == 0) hover_from = t;
    if (e.rfind("resume:", 0) == 0) hover_to = t;
  }
  // Paused a second after the last fix, hovered at the fixless limit (3 s), resumed on the mark.
  EXPECT_EQ(order, "excite: paused, no visual fix for 1.0 s\nhover: no visual fix for 3.0 s (the mark lost)\n"
                   "resume: estimate recovered; excite: resumed\n");
  EXPECT_NEAR(hover_from, 43.0, 0.15);
  EXPECT_NEAR(hover_to, 45.0, 0.25);
  // No segment reaches into the hover.
  ident::SegmentCut cut;
  for (const ident::Segment& s : ident::make_segments({f.log}, cut))
    EXPECT_TRUE(s.t.back() < hover_from || s.t.front() >= hover_to) << s.t.front() << " .. " << s.t.back() << " s";
  ident::IdentOptions io;
  const ident::IdentResult r = ident::identify({f.log}, io);
  const ModelParams truth = *default_params().model;
  for (int k = 0; k < 8; ++k) EXPECT_NEAR(r.model.K(k), truth.K(k), 0.03 * truth.K(k)) << "K" << k + 1;
}

TEST(FlyExcite, OverTheProtocolTheFrozenVideoPausesHoversAndResumes) {
  // GIVEN the excite mission against the emulator in lockstep (the calibrated default drone), its
  // video frozen for 5 s in the middle of the excitation
  TempDir dir;
  const auto m = missions::builtin("excite");
  emulator::EmulatorOptions eo = colibri::testing::emulator_at(colibri::testing::port_base(0), *m);
  eo.duration_s = 0.0;
  eo.lockstep = true;
  eo.faults.video_freeze_from_s = 25.0;  // the emulator's clock: take-off comes first
  eo.faults.video_freeze_to_s = 30.0;
  colibri::testing::Drone drone(eo);
  ArdroneLinkOptions lo = colibri::testing::link_to(eo.port_base);
  lo.lockstep = true;
  ArdroneLink link(lo);
  ASSERT_FALSE(link.take_off().has_value());
  FlightOptions o;
  o.duration_s = 40.0;
  o.excitation = ExcitationOptions{};
  const auto path = dir / "excite.csv";
  const FlightSummary s = colibri::testing::fly_logged(link, *m, o, path);
  link.land();
  drone.finish();
  // THEN it flew to its end, excited, and said when it paused, hovered and came back
  EXPECT_EQ(s.end_cause, EndCause::kCompleted) << s.end_reason;
  EXPECT_GT(s.excited_s, 25.0);
  for (std::size_t a = 0; a < 4; ++a) EXPECT_GT(s.sign_changes[a], 25u) << kAxisNames[a];
  const FlightLog log = read_log(path);
  std::vector<std::string> order;
  double paused = -1.0, hovered = -1.0, resumed = -1.0;
  for (const LogRow& r : log.rows) {
    if (r.event.find("excite: paused, no visual fix") != std::string::npos && paused < 0) paused = r.t;
    if (r.event.rfind("hover: no visual fix", 0) == 0) hovered = r.t;
    if (r.event.find("excite: resumed") != std::string::npos && hovered > 0 && resumed < 0) resumed = r.t;
  }
  ASSERT_GT(hovered, 0.0) << "no fixless hover";
  EXPECT_NEAR(hovered - paused, 2.0, 0.2);  // paused at 1 s without a fix, hovered at 3 s
  EXPECT_GT(resumed, hovered);
  EXPECT_LT(resumed - hovered, 4.0);
  // AND identification leaves the hover out
  for (const ident::Segment& seg : ident::make_segments({log}, ident::SegmentCut{}))
    EXPECT_TRUE(seg.t.back() < hovered || seg.t.front() >= resumed - 0.01) << seg.t.front() << " .. " << seg.t.back() << " s";
}

}  // namespace
}  // namespace colibri::flight
