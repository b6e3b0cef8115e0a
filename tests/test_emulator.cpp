// The runtime over the AR.Drone protocol against the emulator on loopback, in real time: a flight
// from take-off to landing, and the failsafes (navdata silence, low battery, the drone's watchdog,
// the box, a lost estimate, a stop request, an emergency).
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>
#include <thread>

#include "colibri/ardrone/at_commands.hpp"
#include "colibri/ardrone/socket.hpp"
#include "colibri/emulator/emulator.hpp"
#include "colibri/flight/ardrone_link.hpp"
#include "colibri/missions/mission.hpp"
#include "emulator_helpers.hpp"
#include "test_helpers.hpp"

namespace colibri::flight {
namespace {

using colibri::testing::Airborne;
using colibri::testing::Drone;
using colibri::testing::emulator_at;
using colibri::testing::fly_logged;
using colibri::testing::link_to;
using colibri::testing::logged_event;
using colibri::testing::port_base;

Params params() { return colibri::testing::drone_params(); }


TEST(Emulator, HoverFromTakeOffToLandingOverTheProtocol) {
  const auto m = missions::builtin("hover");
  const int base = port_base(0);
  colibri::testing::TempDir dir;
  emulator::EmulatorOptions eo = emulator_at(base, *m);
  eo.truth_log = (dir / "truth.csv").string();
  Airborne up(eo);
  auto& [drone, link] = up;
  FlightOptions o;
  o.duration_s = 8.0;
  o.vision_thread = true;  // as colibri fly runs it
  const FlightSummary s = fly(link, *m, params(), o, nullptr);
  link.land();
  const ArdroneLinkStats ls = link.stats();
  const auto& es = drone.finish();
  EXPECT_EQ(s.end_reason, "");
  EXPECT_GT(s.cycles, 1400u);  // 200 Hz navdata for 8 s
  EXPECT_GT(s.filter.fixes, 100u);  // the mark seen through H.264, PaVE and TCP
  EXPECT_EQ(s.safety_hovers, 0u);
  EXPECT_EQ(ls.navdata_rejected, 0u);
  EXPECT_GT(ls.images, 150u);
  EXPECT_EQ(es.take_offs, 1u);
  EXPECT_EQ(es.landings, 1u);
  EXPECT_EQ(es.at_errors, 0u);
  EXPECT_EQ(es.watchdog_hovers, 0u);
  // The emulator's own log reads back (its times increase through take-off and landing), a row
  // a sample the drone made: the packets sent, and those demo mode or a silence did not send.
  const FlightLog truth = read_log(dir / "truth.csv");
  EXPECT_TRUE(truth.groups.gt);
  EXPECT_GE(truth.rows.size(), es.navdata_sent);
  EXPECT_LT(truth.rows.size(), es.navdata_sent + 200u);  // the 15 Hz demo mode lasts under 1 s
}

TEST(Emulator, NavdataSilenceHoversAndResumesThenLands) {
  const auto m = missions::builtin("hover");
  const int base = port_base(1);
  emulator::EmulatorOptions eo = emulator_at(base, *m);
  // take-off takes about 3 s of emulator time: silent 0.6 s in the flight, then for good
  eo.faults.navdata_silent_from_s = 7.0;
  eo.faults.navdata_silent_to_s = 7.6;
  Airborne up(eo);
  auto& [drone, link] = up;
  colibri::testing::TempDir dir;
  FlightOptions o;
  o.duration_s = 8.0;
  EXPECT_EQ(fly_logged(link, *m, o, dir / "f.csv").end_reason, "");
  EXPECT_TRUE(logged_event(dir / "f.csv", "navdata silent: hover"));
  EXPECT_TRUE(logged_event(dir / "f.csv", "navdata back: resume"));
  link.land();
}

TEST(Emulator, AHoverOnNavdataSilenceStopsTheDroneWithinHalfAMetre) {
  // GIVEN the circle at 0.8 m/s, its navdata silent from 15 s to 18 s of emulator time
  const auto m = missions::builtin("circle");
  colibri::testing::TempDir dir;
  emulator::EmulatorOptions eo = emulator_at(port_base(4), *m);
  eo.faults.navdata_silent_from_s = 15.0;
  eo.faults.navdata_silent_to_s = 18.0;
  eo.truth_log = (dir / "truth.csv").string();
  {
    Airborne up(eo);
    auto& [drone, link] = up;
    FlightOptions o;
    o.duration_s = 30.0;
    // WHEN the link hovers the drone after 0.25 s of silence and lands it after 2 s
    EXPECT_EQ(fly_logged(link, *m, o, dir / "f.csv").end_cause, EndCause::kLinkLost);
    EXPECT_TRUE(link.land(10.0));
    drone.finish();
  }
  // THEN the drone's own hover stops it within 0.5 m of where the hover began, landing included
  const FlightLog truth = read_log(dir / "truth.csv");
  const auto at = [&](double t) {
    return *std::find_if(truth.rows.begin(), truth.rows.end(), [&](const LogRow& r) { return r.t >= t; });
  };
  const LogRow& before = at(15.0);
  EXPECT_GT(before.gt.segment<2>(kXDot).norm(), 0.6);
  const Vec2 hover_from = at(15.25).gt.head<2>();
  double farthest = 0.0;
  for (const LogRow& r : truth.rows)
    if (r.t >= 15.25) farthest = std::max(farthest, (r.gt.head<2>() - hover_from).norm());
  EXPECT_LT(farthest, 0.5);  // 0.44 m when this was written, from 0.82 m/s
}

TEST(Emulator, AMarkLostInRealTimeHoversWithinFiveSecondsAndLandsInsideTheBox) {
  // GIVEN the circle in a box with 0.5 m to spare, its video frozen from 13 s of emulator time
  // on (about 10 s into the mission)
  const auto m = missions::builtin("circle");
  colibri::testing::TempDir dir;
  emulator::EmulatorOptions eo = emulator_at(port_base(2), *m);
  eo.faults.video_freeze_from_s = 13.0;
  eo.faults.video_freeze_to_s = 1000.0;
  eo.truth_log = (dir / "truth.csv").string();
  const Box box{Vec3(-1.5, -1.5, 0.2), Vec3(1.5, 1.5, 2.5)};
  {
    Airborne up(eo);
    auto& [drone, link] = up;
    FlightOptions o;
    o.duration_s = 40.0;
    o.vision_thread = true;  // as colibri fly runs it
    o.safety.box = box;
    EXPECT_EQ(fly_logged(link, *m, o, dir / "f.csv", true).end_cause, EndCause::kEstimateLost);
    EXPECT_TRUE(link.land(10.0));
    drone.finish();
  }
  const FlightLog f = read_log(dir / "f.csv");
  const FlightLog truth = read_log(dir / "truth.csv");
  double last_fix = 0.0;
  for (const LogRow& r : f.rows)
    if (r.has_vis) last_fix = std::max(last_fix, r.vis.t_capture);
  const auto with = [&](const std::string& what) {
    return std::find_if(f.rows.begin(), f.rows.end(), [&](const LogRow& r) { return r.event.find(what) != std::string::npos; });
  };
  // THEN the hover comes within 5 s of the last image with the mark in it
  const auto hover = with("hover: no visual fix");
  ASSERT_NE(hover, f.rows.end());
  EXPECT_LT(hover->t - last_fix, 5.0);
  EXPECT_GT(hover->t - last_fix, 2.9);
  // AND the true horizontal error is then under 0.3 m (the emulator's sample of the same packet)
  const auto same = std::find_if(truth.rows.begin(), truth.rows.end(),
                                 [&](const LogRow& r) { return r.has_link && r.seq == hover->seq; });
  ASSERT_NE(same, truth.rows.end());
  EXPECT_LT((hover->est.head<2>() - same->gt.head<2>()).norm(), 0.3);
  // AND it lands 10 s later, the truth inside the box to touchdown (below its floor only landing)
  const auto land = with("on a lost estimate: land");
  ASSERT_NE(land, f.rows.end());
  EXPECT_NEAR(land->t - hover->t, 10.0, 0.1);
  for (const LogRow& r : truth.rows)
    EXPECT_TRUE(box.contains(Vec3(r.gt(kX), r.gt(kY), std::max(r.gt(kZ), box.min(2))))) << "at " << r.t << " s";
}

// The stretches of one state in the truth log's packets: [first, last] drone time of each.
std::vector<std::pair<double, double>> stretches(const FlightLog& truth, const std::string& state) {
  std::vector<std::pair<double, double>> out;
  bool in = false;
  for (const LogRow& r : truth.rows) {
    if (!r.has_link) continue;
    if (r.state == state) {
      if (!in) out.emplace_back(r.t, r.t);
      out.back().second = r.t;
    }
    in = r.state == state;
  }
  return out;
}

TEST(Emulator, AStalledControlLoopHoversAtOnceAndResumesAndALongStallLands) {
  // GIVEN a flight whose control loop stops for 0.5 s, runs 2 s more, then stops for 3 s
  const auto m = missions::builtin("hover");
  colibri::testing::TempDir dir;
  emulator::EmulatorOptions eo = emulator_at(port_base(3), *m);
  eo.truth_log = (dir / "truth.csv").string();
  {
    Airborne up(eo);
    auto& [drone, link] = up;
    const auto cycles = [&](double seconds) {  // a loop that sends zeros, flag 1, each packet
      LinkInput in;
      for (const double until = link.now() + seconds; link.now() < until;) {
        if (!link.receive(in)) return false;
        if (in.nav) link.send(in.t, Vec4::Zero(), false);
      }
      return true;
    };
    ASSERT_TRUE(cycles(2.0));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    ASSERT_TRUE(cycles(2.0));
    std::this_thread::sleep_for(std::chrono::milliseconds(3000));
    // THEN after the long one the flight ends: the keep-alive has landed the drone
    EXPECT_FALSE(cycles(1.0));
    EXPECT_EQ(link.end().cause, EndCause::kStalled);
    EXPECT_EQ(link.end().reason, "control loop stalled for 2 s: land");
    EXPECT_EQ(link.stats().stall_hovers, 2u);
    EXPECT_TRUE(link.land(10.0));
    EXPECT_EQ(drone.finish().landings, 1u);
  }
  // AND the drone hovered from within 150 ms of each stall's start (its state in the packets),
  // with no other command in between, and flew the loop's commands again after the short one
  const FlightLog truth = read_log(dir / "truth.csv");
  std::vector<std::pair<double, double>> hovered = stretches(truth, "hovering");
  ASSERT_EQ(hovered.size(), 3u);  // the first: after take-off, before the loop's first command
  hovered.erase(hovered.begin());
  EXPECT_GT(hovered[0].second - hovered[0].first, 0.5 - 0.15);
  EXPECT_LT(hovered[0].second - hovered[0].first, 0.5);
  EXPECT_GT(hovered[1].second - hovered[1].first, 2.0 - 0.15);  // then the landing
  const auto flew = stretches(truth, "flying");
  ASSERT_EQ(flew.size(), 2u);
  EXPECT_NEAR(flew[1].first, hovered[0].second + 0.005, 0.02);
  EXPECT_NEAR(flew[1].second - flew[1].first, 2.0 + 0.1, 0.06);  // the loop's 2 s, and the next stall's first 0.1 s
  EXPECT_GT(stretches(truth, "landing").front().first, hovered[1].second);
}

TEST(Emulator, LongNavdataSilenceAndLowBatteryEndTheFlight) {
  const auto m = missions::builtin("hover");
  {
    const int base = port_base(2);
    emulator::EmulatorOptions eo = emulator_at(base, *m);
    eo.faults.navdata_silent_from_s = 7.0;
    eo.faults.navdata_silent_to_s = 60.0;
    Airborne up(eo);
    auto& [drone, link] = up;
    FlightOptions o;
    o.duration_s = 30.0;
    const FlightSummary s = fly(link, *m, params(), o, nullptr);
    EXPECT_EQ(s.end_reason, "navdata silent for 2 s");
    EXPECT_EQ(s.end_cause, EndCause::kLinkLost);
  }
  {
    const int base = port_base(3);
    emulator::EmulatorOptions eo = emulator_at(base, *m);
    eo.battery_percent = 20.8;     // above the drone's own low-battery bit (20 %): it takes off
    eo.battery_drain_per_s = 0.1;  // and drops below 20 % about 4 s into the flight
    Airborne up(eo);
    auto& [drone, link] = up;
    FlightOptions o;
    o.duration_s = 30.0;
    const FlightSummary s = fly(link, *m, params(), o, nullptr);
    EXPECT_LT(s.cycles, 200u * 6u);
    EXPECT_EQ(s.end_cause, EndCause::kBattery);
    EXPECT_NE(s.end_reason.find("low battery"), std::string::npos) << s.end_reason;
    link.land();
    EXPECT_EQ(drone.finish().landings, 1u);
  }
}

TEST(Emulator, ADroneWithALowBatteryIsNotTakenOff) {
  const auto m = missions::builtin("hover");
  // the drone's own low-battery bit (the emulator sets it below 20 %, as the firmware does)
  {
    emulator::EmulatorOptions eo = emulator_at(port_base(0), *m);
    eo.battery_percent = 14.0;
    Drone drone(eo);
    ArdroneLink link(link_to(eo.port_base));
    try {
      link.take_off();
      ADD_FAILURE() << "took off at 14 %";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("not taking off: the drone reports a low battery (14 %)"), std::string::npos) << e.what();
    }
    EXPECT_EQ(drone.finish().take_offs, 0u);
  }
  // the link's own threshold, above the drone's bit
  {
    emulator::EmulatorOptions eo = emulator_at(port_base(1), *m);
    eo.battery_percent = 40.0;
    Drone drone(eo);
    ArdroneLinkOptions lo = link_to(eo.port_base);
    lo.low_battery_percent = 50.0;
    ArdroneLink link(lo);
    try {
      link.take_off();
      ADD_FAILURE() << "took off at 40 % with a 50 % landing threshold";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("not taking off: battery 40 %, below the 50 % at which a flight lands"), std::string::npos)
          << e.what();
    }
    EXPECT_EQ(drone.finish().take_offs, 0u);
  }
}

TEST(Emulator, TheDronesWatchdogHoversThenLandsWhenCommandsStop) {
  const int base = port_base(4);
  emulator::EmulatorOptions eo;
  eo.port_base = base;
  eo.video = false;
  eo.watchdog_hover_s = 0.5;
  eo.watchdog_land_s = 1.0;
  eo.duration_s = 15.0;
  Drone drone(eo);
  // a client that takes off and then goes quiet
  ardrone::UdpSocket s("0.0.0.0", 0);
  const auto at = ardrone::Endpoint::of("127.0.0.1", base + 2);
  ardrone::AtEncoder enc;
  for (int i = 0; i < 150; ++i) {  // 4.5 s of take-off commands
    s.send_to(at, enc.ref(true));
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
  }
  // a late datagram from before: a land command numbered below the last take-off, ignored
  ardrone::AtEncoder stale(2);
  s.send_to(at, stale.ref(false));
  std::this_thread::sleep_for(std::chrono::seconds(7));  // 1.5 s of watchdog, then about 3 s down
  const auto& st = drone.finish();
  EXPECT_EQ(st.at_out_of_sequence, 1u);
  EXPECT_EQ(st.take_offs, 1u);
  EXPECT_EQ(st.watchdog_hovers, 1u);
  EXPECT_EQ(st.watchdog_landings, 1u);
  EXPECT_EQ(st.landings, 1u);
}

TEST(Emulator, LeavingTheBoxHoversEndsTheFlightAndLands) {
  const auto m = missions::builtin("circle");  // starts at (0, 1), then x = sin 0.8t
  const int base = port_base(0);
  Airborne up(emulator_at(base, *m));
  auto& [drone, link] = up;
  colibri::testing::TempDir dir;
  FlightOptions o;
  o.duration_s = 20.0;
  o.vision_thread = true;
  o.safety.box = Box{Vec3(-0.5, -0.5, 0.2), Vec3(0.5, 2.0, 3.0)};  // the circle leaves it near x = 0.5, about 0.7 s in
  const FlightSummary s = fly_logged(link, *m, o, dir / "f.csv");
  link.land();
  EXPECT_EQ(s.end_reason.rfind("outside the box at (0.5", 0), 0u) << s.end_reason;
  EXPECT_NE(s.end_reason.find(") m: land"), std::string::npos) << s.end_reason;
  EXPECT_LT(s.cycles, 200u * 3u);  // ended within a few seconds, not after 20
  EXPECT_TRUE(logged_event(dir / "f.csv", "outside the box"));
  EXPECT_EQ(drone.finish().landings, 1u);
}

TEST(Emulator, AFrozenVideoLosesTheEstimateHoversThenLands) {
  const auto m = missions::builtin("hover");
  const int base = port_base(1);
  emulator::EmulatorOptions eo = emulator_at(base, *m);
  eo.faults.video_freeze_from_s = 6.0;  // take-off takes about 3 s: some fixes, then none
  eo.faults.video_freeze_to_s = 60.0;
  Airborne up(eo);
  auto& [drone, link] = up;
  colibri::testing::TempDir dir;
  FlightOptions o;
  o.duration_s = 40.0;
  o.vision_thread = true;
  // A tight limit so that dead reckoning on navdata passes it in seconds, not minutes.
  o.safety.max_position_std = 0.03;
  o.safety.land_after_hover_s = 2.0;
  const FlightSummary s = fly_logged(link, *m, o, dir / "f.csv");
  link.land();
  EXPECT_EQ(s.end_reason, "hovered 2.0 s on a lost estimate: land");
  EXPECT_GT(s.safety_hovers, 390u);  // 2 s of 200 Hz cycles commanded to hover
  EXPECT_GT(s.filter.fixes, 20u);     // the mark was seen before the freeze
  EXPECT_TRUE(logged_event(dir / "f.csv", "m above limit"));
  EXPECT_EQ(drone.finish().landings, 1u);
}

// A 30 s hover over the link, with `meanwhile` run on another thread 2 s into it (what a signal
// handler or another client does): the flight until it ended.
FlightSummary hover_with_interruption(ArdroneLink& link, const std::function<void()>& meanwhile) {
  std::thread other([&] {
    std::this_thread::sleep_for(std::chrono::seconds(2));
    meanwhile();
  });
  FlightOptions o;
  o.duration_s = 30.0;
  const FlightSummary s = fly(link, *missions::builtin("hover"), params(), o, nullptr);
  other.join();
  return s;
}

TEST(Emulator, StoppingTheLinkLandsTheDrone) {
  // What SIGINT and SIGTERM do in colibri fly: the handler calls stop().
  Airborne up(emulator_at(port_base(2), *missions::builtin("hover")));
  auto& [drone, link] = up;
  const FlightSummary s = hover_with_interruption(link, [&] { link.stop(); });
  link.land();
  EXPECT_EQ(s.end_reason, "stopped (interrupt or terminate signal)");
  EXPECT_EQ(s.end_cause, EndCause::kStopped);
  EXPECT_LT(s.cycles, 200u * 4u);
  EXPECT_EQ(drone.finish().landings, 1u);
}

TEST(Emulator, AnEmergencyReportedByTheDroneEndsTheFlight) {
  // The motors cut about 2 s into the flight (the take-off takes about 3 s of emulator time).
  emulator::EmulatorOptions eo = emulator_at(port_base(3), *missions::builtin("hover"));
  eo.faults.emergency_at_s = 5.0;
  Airborne up(eo);
  auto& link = up.link;
  const FlightSummary s = hover_with_interruption(link, [] {});
  EXPECT_EQ(s.end_reason, "the drone reports an emergency");
  EXPECT_EQ(s.end_cause, EndCause::kEmergency);
  EXPECT_LT(s.cycles, 200u * 4u);
}

TEST(Emulator, ItsPortsCanBeBoundAgainRightAfterAFlight) {
  const int base = port_base(4);
  {
    Airborne up(emulator_at(base, *missions::builtin("hover")));
    auto& [drone, link] = up;
    EXPECT_GT(drone.finish().frames_sent, 0u);  // the emulator closes the video connection first:
  }                                              // its side of it waits in TIME_WAIT
  emulator::EmulatorOptions o;
  o.port_base = base;
  o.duration_s = 0.2;
  std::atomic<bool> stop{false};
  EXPECT_NO_THROW(emulator::run_emulator(params(), o, stop));
}

TEST(Emulator, CtrlCOnColibriFlyLandsTheDrone) {
  // The two commands as a user runs them, and the signal a terminal sends.
  colibri::testing::TempDir dir;
  const int base = port_base(0);
  const std::string bin = COLIBRI_BINARY, params_file = std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml";
  const std::string d = dir.path().string();
  const std::string script = bin + " emulate --params " + params_file + " --no-video --duration 40 --port-base " + std::to_string(base) +
                             " >" + d + "/emu.txt 2>&1 & e=$!; sleep 0.5; " + bin + " fly hover --params " + params_file +
                             " --drone 127.0.0.1 --port-base " + std::to_string(base) + " --out " + d + "/f.csv >" + d + "/fly.txt 2>&1 & f=$!; sleep 8; kill -INT $f; wait $f; echo $? >" +
                             d + "/fly_status.txt; sleep 4; kill -INT $e; wait $e";
  ASSERT_EQ(std::system(("bash -c '" + script + "'").c_str()), 0) << colibri::testing::read_text(dir / "emu.txt");
  const std::string fly_out = colibri::testing::read_text(dir / "fly.txt");
  EXPECT_EQ(colibri::testing::read_text(dir / "fly_status.txt"), "10\n") << fly_out;  // stopped, landed
  EXPECT_NE(fly_out.find("\nended early: stopped (interrupt or terminate signal); landed\n"), std::string::npos) << fly_out;
  const FlightLog log = read_log(dir / "f.csv");
  EXPECT_GT(log.rows.size(), 200u);  // the log of the flight so far is written
  EXPECT_FALSE(std::filesystem::exists(dir / "f.csv.partial"));
  // from take-off to landing, each marked, and the end's reason
  EXPECT_EQ(log.rows.front().event, "take-off");
  EXPECT_EQ(log.rows.back().event, "landed");
  EXPECT_EQ(log.rows.back().state, "landed");
  ASSERT_GE(log.events.size(), 2u);
  EXPECT_EQ(log.events[log.events.size() - 2].text, "end: stopped (interrupt or terminate signal)");
  EXPECT_NE(fly_out.find(log.events.back().text), std::string::npos) << fly_out;  // the summary's counts are the log's
  // times on the drone's microseconds, without float noise (14.704857363999999)
  std::istringstream text(colibri::testing::read_text(dir / "f.csv"));
  std::string line;
  std::getline(text, line);
  while (std::getline(text, line)) {
    const std::string t = line.substr(0, line.find(','));
    const auto dot = t.find('.');
    ASSERT_TRUE(dot == std::string::npos || t.size() - dot - 1 <= 6) << t;
  }
  const std::string emu_out = colibri::testing::read_text(dir / "emu.txt");
  EXPECT_NE(emu_out.find("1 take-offs, 1 landings"), std::string::npos) << emu_out;
}

TEST(Emulator, StoppingDuringTakeOffEndsItAtOnceAndLands) {
  // What Ctrl-C 0.5 s into take-off does: take_off returns within a command period, and land()
  // sends land as it begins.
  const auto m = missions::builtin("hover");
  emulator::EmulatorOptions eo = emulator_at(port_base(1), *m);
  eo.video = false;
  Drone drone(eo);
  flight::ArdroneLink link(link_to(eo.port_base));
  std::vector<flight::LinkSample> rows;
  std::atomic<double> stopped_at{-1.0};
  std::thread ctrl_c([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    stopped_at = link.now();
    link.stop();
  });
  const std::optional<FlightEnd> end = link.take_off(15.0, [&](const flight::LinkSample& s) { rows.push_back(s); });
  const double returned_at = link.now();
  ctrl_c.join();
  ASSERT_TRUE(end);
  EXPECT_EQ(end->cause, EndCause::kStopped);
  EXPECT_EQ(end->reason, "stopped (interrupt or terminate signal) during take-off");
  EXPECT_LT(returned_at - stopped_at, 0.1);
  EXPECT_TRUE(link.land(10.0));
  const emulator::EmulatorStats& st = drone.finish();
  EXPECT_EQ(st.take_offs, 1u);
  EXPECT_EQ(st.landings, 1u);
  // the take-off's packets, for the log: the first marked, every one with its state
  ASSERT_GT(rows.size(), 50u);
  EXPECT_EQ(rows.front().event, "take-off");
  EXPECT_EQ(rows.back().link.state, "taking-off");
}

TEST(Emulator, ATakeOffThatIsNotSteadyInTimeLands) {
  // A drone that takes longer than allowed (3 s of climb against 1 s): it is landed, not left up.
  emulator::EmulatorOptions eo = emulator_at(port_base(3), *missions::builtin("hover"));
  eo.video = false;
  Drone drone(eo);
  flight::ArdroneLink link(link_to(eo.port_base));
  const std::optional<FlightEnd> end = link.take_off(1.0);
  ASSERT_TRUE(end);
  EXPECT_EQ(end->cause, EndCause::kTakeOff);
  EXPECT_EQ(end->reason, "not flying steadily within 1 s of take-off");
  EXPECT_TRUE(link.land(10.0));
  const emulator::EmulatorStats& st = drone.finish();
  EXPECT_EQ(st.take_offs, 1u);
  EXPECT_EQ(st.landings, 1u);
}

TEST(Emulator, ATakeOffThatLosesTheLinkLandsAndSaysSoInItsStatus) {
  // The drone goes silent 2 s into the take-off and for good: fly lands after 2 s of silence,
  // exits 13, and leaves a readable log with the take-off's rows and the reason, no partial file.
  colibri::testing::TempDir dir;
  const int base = port_base(2);
  const std::string bin = COLIBRI_BINARY, params_file = std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml";
  const std::string d = dir.path().string();
  const std::string script = bin + " emulate --params " + params_file + " --no-video --duration 14 --navdata-silent 2,40 --port-base " +
                             std::to_string(base) + " >" + d + "/emu.txt 2>&1 & e=$!; sleep 0.3; " + bin + " fly hover --params " +
                             params_file + " --drone 127.0.0.1 --port-base " + std::to_string(base) + " --out " + d +
                             "/f.csv >" + d + "/fly.txt 2>&1; echo $? >" + d + "/fly_status.txt; wait $e";
  ASSERT_EQ(std::system(("bash -c '" + script + "'").c_str()), 0) << colibri::testing::read_text(dir / "emu.txt");
  const std::string fly_out = colibri::testing::read_text(dir / "fly.txt");
  EXPECT_EQ(colibri::testing::read_text(dir / "fly_status.txt"), "13\n") << fly_out;
  EXPECT_NE(fly_out.find("\nended early: navdata silent for 2 s during take-off; landing not confirmed (no navdata)\n"), std::string::npos)
      << fly_out;
  EXPECT_FALSE(std::filesystem::exists(dir / "f.csv.partial"));
  const FlightLog log = read_log(dir / "f.csv");
  EXPECT_EQ(log.rows.front().event, "take-off");
  EXPECT_EQ(log.rows.back().state, "taking-off");
  ASSERT_EQ(log.events.size(), 3u);
  EXPECT_EQ(log.events[0].text, "end: navdata silent for 2 s during take-off");
  EXPECT_EQ(log.events[1].text, "landing not confirmed: the drone did not report landed");
  EXPECT_EQ(log.events[2].text.rfind("navdata: ", 0), 0u) << log.events[2].text;
  EXPECT_NE(fly_out.find(log.events[2].text), std::string::npos) << fly_out;  // the summary's counts are the log's
  const std::string emu_out = colibri::testing::read_text(dir / "emu.txt");
  EXPECT_NE(emu_out.find("1 take-offs, 1 landings"), std::string::npos) << emu_out;
}

TEST(Emulator, LinkCheckReportsTheDroneAndSendsNoMotionCommand) {
  colibri::testing::TempDir dir;
  const std::string bin = COLIBRI_BINARY, params_file = std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml";
  const std::string d = dir.path().string();
  for (const bool low : {false, true}) {
    const int base = port_base(low ? 1 : 0);
    const std::string script = bin + " emulate --params " + params_file + " --duration 6 --port-base " + std::to_string(base) +
                               (low ? " --battery 12" : "") + " >" + d + "/emu.txt 2>&1 & e=$!; sleep 0.3; " + bin +
                               " link check --drone 127.0.0.1 --port-base " + std::to_string(base) + " --seconds 1 >" + d +
                               "/check.txt 2>&1; echo $? >" + d + "/status.txt; kill -INT $e; wait $e";
    ASSERT_EQ(std::system(("bash -c '" + script + "'").c_str()), 0);
    const std::string out = colibri::testing::read_text(dir / "check.txt"), emu = colibri::testing::read_text(dir / "emu.txt");
    EXPECT_NE(out.find("  navdata: "), std::string::npos) << out;
    EXPECT_NE(out.find(" Hz), full mode (demo mode off), lost 0"), std::string::npos) << out;
    EXPECT_NE(out.find("  drone: landed, battery "), std::string::npos) << out;
    EXPECT_NE(out.find("  video: connected, "), std::string::npos) << out;
    EXPECT_NE(out.find("  round trip: configuration acknowledged "), std::string::npos) << out;
    // what the drone saw: no take-off, and not one AT*PCMD among its commands
    EXPECT_NE(emu.find(" AT commands (0 AT*PCMD, 0 malformed"), std::string::npos) << emu;
    EXPECT_NE(emu.find("0 take-offs, 0 landings"), std::string::npos) << emu;
    if (!low) {
      EXPECT_EQ(colibri::testing::read_text(dir / "status.txt"), "0\n") << out;
      EXPECT_NE(out.find("\nready to fly\n"), std::string::npos) << out;
    } else {
      EXPECT_EQ(colibri::testing::read_text(dir / "status.txt"), "1\n") << out;
      EXPECT_NE(out.find("\nnot ready to fly: battery 12 %, below what a flight needs\n"), std::string::npos) << out;
    }
  }
}

TEST(Emulator, LinkCheckSavesTheCamerasImagesForTheCalibrations) {
  colibri::testing::TempDir dir;
  std::filesystem::create_directory(dir / "frames");
  const std::string bin = COLIBRI_BINARY, params_file = std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml";
  const std::string d = dir.path().string(), base = std::to_string(port_base(6));
  const std::string script = bin + " emulate --params " + params_file + " --duration 6 --port-base " + base + " >" + d +
                             "/emu.txt 2>&1 & e=$!; sleep 0.3; " + bin + " link check --drone 127.0.0.1 --port-base " + base +
                             " --seconds 2 --save-frames " + d + "/frames --frame-every 0.5 >" + d + "/check.txt 2>&1; echo $? >" + d +
                             "/status.txt; kill -INT $e; wait $e";
  ASSERT_EQ(std::system(("bash -c '" + script + "'").c_str()), 0);
  const std::string out = colibri::testing::read_text(dir / "check.txt");
  EXPECT_EQ(colibri::testing::read_text(dir / "status.txt"), "0\n") << out;
  // 2 s of video at 30 Hz, one image each 0.5 s of capture time: 3 or 4 (the first comes late)
  int saved = 0;
  for (; std::filesystem::exists(dir / "frames" / (std::string("frame_00") + std::to_string(saved) + ".png")); ++saved) {
    const cv::Mat img = cv::imread((dir / "frames" / (std::string("frame_00") + std::to_string(saved) + ".png")).string());
    EXPECT_EQ(img.cols, 640);
    EXPECT_EQ(img.rows, 360);
  }
  EXPECT_GE(saved, 3);
  EXPECT_LE(saved, 5);
  EXPECT_NE(out.find("  saved " + std::to_string(saved) + " images into "), std::string::npos) << out;
  // No directory, or no video: exit 2 before anything is sent.
  for (const std::string& bad : {std::string(" --save-frames ") + d + "/none", std::string(" --save-frames ") + d + "/frames --no-video"}) {
    const auto r = colibri::testing::run_colibri("link check --drone 127.0.0.1 --port-base " + base + " --seconds 1" + bad, dir.path());
    EXPECT_EQ(r.status, 2) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("--save-frames"), std::string::npos) << r.err;
  }
}

TEST(Emulator, AStrayNumberAndARestartedNumberingDoNotEndTheFlight) {
  // From the drone's own port (the source check is not what this tests): one packet numbered
  // 295,700 ahead, and in another flight the numbering starting again from 1.
  const auto m = missions::builtin("hover");
  for (const bool restart : {false, true}) {
    emulator::EmulatorOptions eo = emulator_at(port_base(restart ? 5 : 4), *m);
    eo.video = false;
    (restart ? eo.faults.sequence_restart_at_s : eo.faults.sequence_jump_at_s) = 7.0;
    Airborne up(eo);
    auto& [drone, link] = up;
    colibri::testing::TempDir dir;
    FlightOptions o;
    o.duration_s = 8.0;
    o.safety.max_fixless_s = 0.0;  // no video here: no fix to expect
    const FlightSummary s = fly_logged(link, *m, o, dir / "f.csv");
    EXPECT_EQ(s.end_cause, EndCause::kCompleted) << s.end_reason;
    const flight::ArdroneLinkStats st = link.stats();
    EXPECT_EQ(st.resyncs, restart ? 1u : 0u);
    EXPECT_EQ(st.off_run, restart ? 2u : 1u);  // the stray packet; or the new run's first two
    EXPECT_EQ(logged_event(dir / "f.csv", "navdata resynchronised"), restart);
    EXPECT_FALSE(logged_event(dir / "f.csv", "navdata silent"));
  }
}

TEST(Emulator, LatePacketsAreCountedApartFromLostOnesAndTheLogSaysTheSame) {
  colibri::testing::TempDir dir;
  const int base = port_base(6);
  const std::string bin = COLIBRI_BINARY, params_file = std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml";
  const std::string d = dir.path().string();
  const std::string script = bin + " emulate --params " + params_file + " --duration 30 --navdata-reorder 0.2 --port-base " +
                             std::to_string(base) + " >" + d + "/emu.txt 2>&1 & e=$!; sleep 0.3; " + bin + " fly hover --params " +
                             params_file + " --duration 4 --drone 127.0.0.1 --port-base " + std::to_string(base) + " --out " + d +
                             "/f.csv >" + d + "/fly.txt 2>&1; echo $? >" + d + "/status.txt; kill -INT $e; wait $e";
  ASSERT_EQ(std::system(("bash -c '" + script + "'").c_str()), 0);
  const std::string out = colibri::testing::read_text(dir / "fly.txt");
  EXPECT_EQ(colibri::testing::read_text(dir / "status.txt"), "0\n") << out;
  const FlightLog log = read_log(dir / "f.csv");
  ASSERT_FALSE(log.events.empty());
  const std::string counts = log.events.back().text;
  EXPECT_NE(out.find(counts), std::string::npos) << counts << "\n" << out;
  // about one packet in ten arrives behind its successor (each swap makes one late)
  const auto late_at = counts.find(" late");
  ASSERT_NE(late_at, std::string::npos);
  const auto from = counts.rfind(", ", late_at) + 2;
  EXPECT_GT(std::stoul(counts.substr(from, late_at - from)), 50u) << counts;
}

TEST(Emulator, ABoxTheMissionLeavesIsRefusedBeforeTakeOff) {
  colibri::testing::TempDir dir;
  const std::string params_file = std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml";
  // no drone at this address: the refusal comes before any packet
  const auto r = colibri::testing::run_colibri("fly hover --params " + params_file + " --drone 127.0.0.1 --port-base " +
                                                   std::to_string(port_base(3)) + " --box 0.5,2,-1,1,0.2,2.5 --out " +
                                                   (dir / "f.csv").string(),
                                               dir.path());
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "colibri: --box: the mission's start point (0.00, 0.00, 1.20) m is outside the box; not taking off\n");
  const auto c = colibri::testing::run_colibri("fly circle --params " + params_file + " --drone 127.0.0.1 --box -0.5,0.5,-2,2,0.2,2.5 --out " +
                                                   (dir / "f.csv").string(),
                                               dir.path());
  EXPECT_EQ(c.status, 2);
  EXPECT_NE(c.err.find("the mission's reference leaves the box at "), std::string::npos) << c.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "f.csv"));
}

TEST(Emulator, APortAlreadyBoundIsRefusedBeforeTheEmulatorListens) {
  const int base = port_base(0);
  ardrone::UdpSocket taken("127.0.0.1", base);
  emulator::EmulatorOptions o;
  o.port_base = base;
  o.duration_s = 1.0;
  std::atomic<bool> stop{false};
  bool listened = false;
  try {
    emulator::run_emulator(params(), o, stop, [&] { listened = true; });
    ADD_FAILURE() << "a second socket bound the same UDP port";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bind UDP 127.0.0.1:" + std::to_string(base) + ": Address already in use"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(listened);
}

TEST(Emulator, ALinkToADroneThatDoesNotAnswerThrowsAndEndsItsThreads) {
  ArdroneLinkOptions l = link_to(port_base(1));  // nothing of this process listens there
  l.connect_timeout_s = 0.3;
  // Before, the navdata thread outlived the throwing constructor and std::terminate ended the process.
  EXPECT_THROW({ ArdroneLink link(l); }, std::runtime_error);
}

}  // namespace
}  // namespace colibri::flight
