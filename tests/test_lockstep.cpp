// The runtime over the AR.Drone protocol against the emulator in lockstep: the same flight on every
// run (with packets lost, swapped and slowed too), the mission's pushes on the mission's clock, the
// emulator's truth joined to the log, and the refusals (the link faults lockstep cannot wait
// through, lockstep to a drone that is not on this machine). Lockstep
// needs no wall clock, so these run under the sanitizers too.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>
#include <string>
#include <span>
#include <optional>
#include <chrono>
#include <algorithm>
#include <atomic>
#include <vector>
#include <functional>
#include <string_view>

#include "colibri/ardrone/navdata.hpp"
#include "colibri/ardrone/socket.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/flight_log.hpp"
#include "colibri/emulator/emulator.hpp"
#include "colibri/flight/ardrone_link.hpp"
#include "colibri/flight/gauges.hpp"
#include "colibri/flight/runtime.hpp"
#include "colibri/missions/mission.hpp"
#include "emulator_helpers.hpp"
#include "test_helpers.hpp"

namespace colibri::flight {
namespace {

using colibri::testing::Drone;
using colibri::testing::emulator_at;
using colibri::testing::link_to;
using colibri::testing::port_base;
using colibri::testing::lockstep_drone;
using colibri::testing::LockstepLink;

struct LockstepFlight {
  FlightSummary summary;
  emulator::EmulatorStats emulator;
  ArdroneLinkStats link;
  double wall_s = 0.0;  // s the mission took on the wall clock
  std::filesystem::path log, truth;
};

// Another process on the ground station, for the life of the object: every 2 ms, valid checksummed
// navdata at 3 m to the link's navdata port, AT*REF land and a full-forward AT*PCMD to the drone's
// AT port, and a wake-up to its navdata port, each from a socket of its own.
class Forger {
 public:
  Forger(int link_navdata_port, int drone_port_base)
      : link_(ardrone::Endpoint::of("127.0.0.1", link_navdata_port)),
        drone_nav_(ardrone::Endpoint::of("127.0.0.1", drone_port_base)),
        drone_at_(ardrone::Endpoint::of("127.0.0.1", drone_port_base + 2)),
        thread_([this] { run(); }) {}
  ~Forger() {
    quit_ = true;
    thread_.join();
  }

 private:
  void run() {
    ardrone::UdpSocket nav("127.0.0.1", 0), at("127.0.0.1", 0), wake("127.0.0.1", 0);
    const std::uint8_t hello[4] = {1, 0, 0, 0};
    for (std::uint32_t i = 1; !quit_; ++i) {
      ardrone::NavdataContent c;
      c.state = ardrone::kStateFlying;
      c.sequence = 1000 + i;  // plausible: near the real run's numbers
      c.demo.control_state = 3u << 16;
      c.demo.battery_percent = 90;
      c.demo.altitude_mm = 3000;
      c.demo.vx_mm_s = 900.0f;
      c.drone_time_s = 0.002 * i;
      nav.send_to(link_, ardrone::encode_navdata(c));
      at.send_to(drone_at_, "AT*REF=" + std::to_string(1000000 + 2 * i) + ",290717696\rAT*PCMD=" +
                                std::to_string(1000001 + 2 * i) + ",1,0,-1082130432,0,0\r");
      wake.send_to(drone_nav_, std::span<const std::uint8_t>(hello));
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  ardrone::Endpoint link_, drone_nav_, drone_at_;
  std::atomic<bool> quit_{false};
  std::thread thread_;
};

// `colibri emulate --lockstep --truth` and `colibri fly --lockstep`, on this process's ports k.
LockstepFlight fly_lockstep(int k, const missions::Mission& m, double duration_s, const colibri::testing::TempDir& dir,
                            bool forged = false, const emulator::Faults& faults = {}) {
  LockstepFlight f;
  const std::string tag = "flight" + std::to_string(k);
  f.log = dir / (tag + ".csv");
  f.truth = dir / (tag + "_truth.csv");
  emulator::EmulatorOptions eo = lockstep_drone(k, m);
  eo.truth_log = f.truth.string();
  eo.faults = faults;
  Drone drone(eo);
  LockstepLink up(eo);
  ArdroneLink& link = up.link;
  FlightOptions o;
  o.duration_s = duration_s;
  {
    std::optional<Forger> forger;
    if (forged) forger.emplace(link.navdata_port(), eo.port_base);
    const auto t0 = std::chrono::steady_clock::now();
    f.summary = colibri::testing::fly_logged(link, m, o, f.log);
    f.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  link.land();
  f.link = link.stats();
  f.emulator = drone.finish();
  return f;
}

// The log written again without its event column.
std::string without_events(const std::filesystem::path& path, const colibri::testing::TempDir& dir) {
  FlightLog log = read_log(path);
  for (LogRow& r : log.rows) r.event.clear();
  const auto out = dir / (path.stem().string() + "_no_events.csv");
  LogWriter w(out, log.groups);
  for (const LogRow& r : log.rows) w.write(r);
  w.close();
  return colibri::testing::read_text(out);
}

TEST(Lockstep, ForgedNavdataAndCommandsFromAnotherSourceChangeNothing) {
  // GIVEN a hover flown twice, once with another process forging navdata to the link and AT
  // commands (land, full forward) and wake-ups to the drone all through the flight
  colibri::testing::TempDir dir;
  const auto m = missions::builtin("hover");
  const LockstepFlight plain = fly_lockstep(0, *m, 4.0, dir);
  const LockstepFlight forged = fly_lockstep(1, *m, 4.0, dir, true);
  // THEN none is taken: the flight and the drone's truth are the same byte for byte
  EXPECT_EQ(without_events(plain.log, dir), without_events(forged.log, dir));
  EXPECT_EQ(colibri::testing::read_text(plain.truth), colibri::testing::read_text(forged.truth));
  EXPECT_EQ(forged.emulator.landings, 1u);
  EXPECT_EQ(forged.emulator.at_out_of_sequence, plain.emulator.at_out_of_sequence);
  // AND every one is counted, and the log says so at most once a second
  EXPECT_GT(forged.link.foreign_navdata, 100u);
  EXPECT_GT(forged.emulator.at_foreign, 100u);
  EXPECT_GT(forged.emulator.wakeups_foreign, 100u);
  EXPECT_EQ(plain.link.foreign_navdata + plain.emulator.at_foreign + plain.emulator.wakeups_foreign, 0u);
  int told = 0;
  for (const LogRow& r : read_log(forged.log).rows)
    if (r.event.find("ignored: not the drone") != std::string::npos) ++told;
  EXPECT_GE(told, 1);
  EXPECT_LE(told, 1.0 + forged.wall_s);  // one at once, then one a second
}

TEST(Lockstep, TheSameFlightOnEveryRunWithPushesOnTheMissionsClock) {
  colibri::testing::TempDir dir;
  const auto m = missions::builtin("hover");  // its first push: 0.5 m/s along x at 10 s
  const LockstepFlight a = fly_lockstep(0, *m, 10.5, dir);
  const LockstepFlight b = fly_lockstep(1, *m, 10.5, dir);
  EXPECT_EQ(a.summary.end_reason, "");
  EXPECT_GE(a.summary.cycles, 2090u);       // every navdata packet at 200 Hz for 10.5 s
  EXPECT_GT(a.summary.filter.fixes, 150u);  // images handed on before the packets announcing them
  EXPECT_EQ(a.emulator.at_errors, 0u);
  EXPECT_EQ(a.emulator.at_out_of_sequence, 0u);
  EXPECT_EQ(a.emulator.watchdog_hovers, 0u);
  EXPECT_EQ(a.emulator.take_offs, 1u);
  EXPECT_EQ(a.emulator.landings, 1u);
  // Byte for byte: no wall time in either log.
  EXPECT_EQ(colibri::testing::read_text(a.log), colibri::testing::read_text(b.log));
  EXPECT_EQ(colibri::testing::read_text(a.truth), colibri::testing::read_text(b.truth));

  // The truth joins row for row, on one clock: the estimate is within centimetres of it.
  const FlightLog joined = with_truth(read_log(a.log), read_log(a.truth), 5e-4);
  ASSERT_EQ(joined.rows.size(), a.summary.cycles);
  double sq = 0.0;
  for (const LogRow& r : joined.rows) sq += (r.est.head<2>() - r.gt.head<2>()).squaredNorm();
  EXPECT_LT(std::sqrt(sq / static_cast<double>(joined.rows.size())), 0.03);

  // The push: a step of 0.5 m/s in the true vx, 10 s after the mission's first row.
  const FlightLog truth = read_log(a.truth);
  double t_push = -1.0;
  for (std::size_t i = 1; i < truth.rows.size() && t_push < 0.0; ++i)
    if (truth.rows[i].gt(kXDot) - truth.rows[i - 1].gt(kXDot) > 0.3) t_push = truth.rows[i].t;
  ASSERT_GT(t_push, 0.0) << "no push in the truth";
  EXPECT_NEAR(t_push - joined.rows.front().t, 10.0, 0.011);
}

TEST(Lockstep, LostReorderedAndSlowedNavdataGiveTheSameFlightOnEveryRun) {
  // GIVEN a lossy link: 2 % of the packets lost, 5 % swapped with the next, a 1 s slow-down to
  // 20 Hz every 3 s, the video frozen for half a second every 2.5 s
  colibri::testing::TempDir dir;
  emulator::Faults f;
  f.navdata_loss = 0.02;
  f.navdata_reorder = 0.05;
  f.burst_every_s = 3.0;
  f.burst_s = 1.0;
  f.burst_rate_hz = 20.0;
  f.video_freeze_every_s = 2.5;
  f.video_freeze_s = 0.5;
  const auto m = missions::builtin("circle");
  const LockstepFlight a = fly_lockstep(0, *m, 6.0, dir, false, f);
  const LockstepFlight b = fly_lockstep(1, *m, 6.0, dir, false, f);
  // THEN the faults happen (the link counts what the emulator dropped and swapped) ...
  EXPECT_EQ(a.summary.end_reason, "");
  EXPECT_GT(a.emulator.navdata_dropped, 10u);
  EXPECT_EQ(a.link.lost, a.emulator.navdata_dropped);  // a swapped packet is counted late, not lost
  EXPECT_GT(a.link.late, 10u);
  EXPECT_LT(a.summary.cycles, 0.8 * 6.0 * 200.0);  // the slow-downs
  int freezes = 0;  // gaps of 0.4 s or more between fixes, where the camera runs at 15 Hz
  std::optional<double> last_fix;
  for (const LogRow& r : read_log(a.log).rows)
    if (r.has_vis) {
      if (last_fix && r.vis.t_capture - *last_fix > 0.4) ++freezes;
      last_fix = r.vis.t_capture;
    }
  EXPECT_GE(freezes, 2);
  // AND the flight and the truth are the same byte for byte, as without them
  EXPECT_EQ(colibri::testing::read_text(a.log), colibri::testing::read_text(b.log));
  EXPECT_EQ(colibri::testing::read_text(a.truth), colibri::testing::read_text(b.truth));
  EXPECT_EQ(a.link.lost, b.link.lost);
  EXPECT_EQ(a.link.late, b.link.late);
}

TEST(Lockstep, TheGaugesReadTheQueuesEverySecondOfFlightIntoTheirFile) {
  // GIVEN a 5.5 s circle with a gauge reading every second of flight, written as `fly --gauges` does
  colibri::testing::TempDir dir;
  const auto m = missions::builtin("circle");
  emulator::EmulatorOptions eo = lockstep_drone(0, *m);
  Drone drone(eo);
  LockstepLink up(eo);
  FlightOptions o;
  o.duration_s = 5.5;
  o.gauge_every_s = 1.0;
  o.brake_max_s = 0.0;  // no brake: the loop ends with the mission
  std::vector<LoopGauges> seen;
  GaugeLog file(dir / "g.csv");
  o.gauge = [&](const LoopGauges& g) {
    seen.push_back(g);
    file.write(g, up.link.take_queue_peaks(), 100);
  };
  const FlightSummary sum = colibri::testing::fly_logged(up.link, *m, o, dir / "f.csv");
  up.link.land();
  file.close();
  // THEN one reading a second, on the mission's clock
  ASSERT_EQ(seen.size(), 5u);
  for (std::size_t i = 0; i < seen.size(); ++i) EXPECT_NEAR(seen[i].mission_s, 1.0 + static_cast<double>(i), 0.006);
  // AND each window holds its time's worth of 200 Hz navdata, at its largest
  const estimation::FilterOptions fo;
  for (const LoopGauges& g : seen) {
    EXPECT_NEAR(static_cast<double>(g.estimator.filter_history), fo.history_s * 200.0, 2.0);
    EXPECT_NEAR(static_cast<double>(g.estimator.attitudes), 200.0, 2.0);
    EXPECT_GT(g.estimator.commands, 10u);
  }
  EXPECT_GT(sum.cycles, 1000u);
  // AND the file has a header and a row per reading, with this process's memory and descriptors
  const std::string text = colibri::testing::read_text(dir / "g.csv");
  EXPECT_FALSE(std::filesystem::exists(dir / "g.csv.partial"));
  EXPECT_EQ(text.rfind(std::string(GaugeLog::kHeader) + "\n", 0), 0u);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 6);
  const ProcessGauges p = read_process_gauges();
  EXPECT_GT(p.rss_kb, 10000u);
  EXPECT_GE(p.fds, 3u);
  const std::string last = text.substr(text.rfind('\n', text.size() - 2) + 1);
  EXPECT_NE(last.find(",400,0,"), std::string::npos) << last;  // the navdata queue's bound, no overflow
}

TEST(Lockstep, ADroneWithoutVideoFliesOnNavdataAlone) {
  // The link asks for video, the drone's state says it streams none: nothing to wait for.
  emulator::EmulatorOptions eo = lockstep_drone(2, *missions::builtin("hover"));
  eo.video = false;
  Drone drone(eo);
  LockstepLink up(eo);
  ArdroneLink& link = up.link;
  FlightOptions o;
  o.duration_s = 2.0;
  o.safety.land_after_hover_s = 60.0;  // no fixes: the position std grows past its limit and hovers
  const FlightSummary s = fly(link, *missions::builtin("hover"), colibri::testing::drone_params(), o, nullptr);
  link.land();
  EXPECT_EQ(s.end_reason, "");
  EXPECT_GE(s.cycles, 390u);  // 200 Hz for 2 s, less the simulated navdata loss (about 0.5 %)
  EXPECT_EQ(s.filter.fixes, 0u);
  EXPECT_EQ(link.stats().images, 0u);
  EXPECT_EQ(drone.finish().landings, 1u);
}

TEST(Lockstep, AFlightEndedByTheDronesStateStillLands) {
  // The packet that ends the flight (a battery below the link's limit) must be answered too, or
  // the emulator would wait for it and never see the landing.
  emulator::EmulatorOptions eo = lockstep_drone(3, *missions::builtin("hover"));
  eo.video = false;
  eo.battery_percent = 50.1;  // 50 % at the take-off's check, which passes; below it as the drone climbs
  Drone drone(eo);
  LockstepLink up(eo, 50.0);
  ASSERT_TRUE(up.take_off_end);
  EXPECT_EQ(up.take_off_end->cause, EndCause::kBattery);
  EXPECT_EQ(up.take_off_end->reason, "low battery during take-off: 49 %, under the 50 % a flight lands at");  // 50.1 % less the drain
  EXPECT_TRUE(up.link.land(5.0));
  EXPECT_EQ(drone.finish().landings, 1u);
}

// What the live view's buttons call, from a watcher of the flight at 2 s of mission time.
class AtTwoSeconds final : public FlightWatcher {
 public:
  explicit AtTwoSeconds(std::function<void()> act) : act_(std::move(act)) {}
  void row(const LogRow&) override {}
  void event(double, std::string_view) override {}
  void status(const CycleStatus& s) override {
    if (s.mission_s >= 2.0 && calls_++ < 2) act_();  // twice: the second must change nothing
  }

 private:
  std::function<void()> act_;
  int calls_ = 0;
};

TEST(Lockstep, TheLiveViewsEmergencyCutsTheMotorsOnceAndItsLandLands) {
  const auto m = missions::builtin("hover");
  for (const bool emergency : {true, false}) {
    // GIVEN a lockstep hover whose Emergency (or Land) button is pressed twice at 2 s
    emulator::EmulatorOptions eo = lockstep_drone(emergency ? 4 : 5, *m);
    eo.video = false;
    Drone drone(eo);
    LockstepLink up(eo);
    ASSERT_FALSE(up.take_off_end);
    colibri::testing::TempDir dir;
    FlightOptions o;
    o.duration_s = 10.0;
    AtTwoSeconds press([&] { emergency ? up.link.emergency() : up.link.request_land(); });
    o.watch = &press;
    const FlightSummary s = colibri::testing::fly_logged(up.link, *m, o, dir / "f.csv", true);
    // THEN the flight ends there, for that reason
    EXPECT_NEAR(s.flown_s, 2.0, 0.05);
    EXPECT_EQ(s.end_cause, emergency ? EndCause::kEmergency : EndCause::kStopped);
    EXPECT_EQ(s.end_reason, emergency ? "emergency from the live view: motors cut" : "land asked from the live view");
    // AND the drone is down: fallen with its motors cut (and still so: the bit went once, a second
    // would have toggled the emergency off), or landed by its firmware
    EXPECT_TRUE(up.link.land(5.0));
    const std::string state = up.link.check(0.2).state;
    EXPECT_EQ(state, emergency ? "emergency" : "landed");
    EXPECT_EQ(drone.finish().landings, emergency ? 0u : 1u);
  }
}

TEST(Lockstep, AMalformedSyncIsCountedAndTheEmulatorWaitsForAGoodOne) {
  // A client speaking the protocol by hand: wake-up, then syncs for the first packet.
  emulator::EmulatorOptions eo = lockstep_drone(4, *missions::builtin("hover"));
  eo.video = false;
  emulator::EmulatorStats st;
  {
    Drone drone(eo);
    ardrone::UdpSocket client("127.0.0.1", 0);
    const auto nav = ardrone::Endpoint::of("127.0.0.1", eo.port_base), at = ardrone::Endpoint::of("127.0.0.1", eo.port_base + 2);
    std::optional<std::vector<std::uint8_t>> first;
    for (int i = 0; i < 50 && !first; ++i) {  // until the emulator listens
      const std::uint8_t wake[4] = {1, 0, 0, 0};
      client.send_to(nav, wake);
      first = client.receive(0.1);
    }
    ASSERT_TRUE(first) << "no navdata for the wake-up";
    const std::uint32_t seq = ardrone::decode_navdata(*first).sequence;
    client.send_to(at, "AT*COLIBRI_SYNC=1,first\r");  // not a number: an error, and no step
    EXPECT_FALSE(client.receive(0.3)) << "the emulator stepped on a malformed sync";
    client.send_to(at, "AT*COLIBRI_SYNC=2," + std::to_string(seq) + "\r");
    const auto next = client.receive(2.0);  // demo mode: the next packet 1/15 s of emulator time on
    ASSERT_TRUE(next) << "no step after the good sync";
    EXPECT_GT(ardrone::decode_navdata(*next).sequence, seq);
    st = drone.finish();
  }
  EXPECT_EQ(st.at_errors, 1u);
  EXPECT_EQ(st.at_commands, 2u);
}

TEST(Lockstep, RefusesLinkFaultsAndADroneElsewhere) {
  emulator::EmulatorOptions eo;
  eo.lockstep = true;
  eo.faults.navdata_latency_s = 0.01;  // a packet delivered steps later is not waited for
  try {
    eo.validate();
    ADD_FAILURE() << "lockstep took a delaying link";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--lockstep waits for the answer to every navdata packet"), std::string::npos) << e.what();
  }
  eo.faults.navdata_latency_s = 0.0;
  eo.faults.navdata_corrupt = 0.01;  // the client drops it unanswered
  EXPECT_THROW(eo.validate(), InputError);
  eo.faults.navdata_corrupt = 0.0;
  eo.faults.navdata_loss = 0.01;  // loss, reordering, silence and freezes: fine
  eo.faults.navdata_reorder = 0.01;
  eo.faults.navdata_silent_from_s = 5.0;
  eo.faults.navdata_silent_to_s = 6.0;
  EXPECT_NO_THROW(eo.validate());

  ArdroneLinkOptions lo;  // 192.168.1.1: a real drone
  lo.lockstep = true;
  try {
    ArdroneLink link(lo);
    ADD_FAILURE() << "lockstep to a real drone";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--lockstep is for the emulator on this machine (a 127.x.x.x address), not 192.168.1.1"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace colibri::flight
