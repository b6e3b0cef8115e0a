// Helpers of the tests that fly the emulator over loopback: ports of their own, the emulator on a
// thread, and the options of an emulator and of a link to it.
#pragma once

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "colibri/core/flight_log.hpp"
#include "colibri/core/params.hpp"
#include "colibri/emulator/emulator.hpp"
#include "colibri/flight/ardrone_link.hpp"
#include "colibri/missions/mission.hpp"

namespace colibri::testing {

// A port base of this process's own (tests run in parallel processes): k in [0, 7), three ports
// each (navdata, video, AT), 21 a process, so that processes whose pids are neighbours do not
// share one (at 15 a process, one's k = 5 was its neighbour's k = 0: an emulator thread's bind
// failed, and the test aborted). Below the 61554 of the tests that set PORT_BASE.
inline int port_base(int k) {
  if (k < 0 || k >= 7) throw std::invalid_argument("port_base: k must be in [0, 7)");
  return 20000 + static_cast<int>(::getpid() % 1970) * 21 + 3 * k;
}

inline Params drone_params() { return read_params(std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml"); }

// The emulator on its own thread for the life of the object.
class Drone {
 public:
  explicit Drone(emulator::EmulatorOptions o) : o_(std::move(o)) {
    thread_ = std::thread([this] { stats_ = emulator::run_emulator(p_, o_, stop_); });
  }
  ~Drone() { finish(); }
  const emulator::EmulatorStats& finish() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    return stats_;
  }

 private:
  Params p_ = drone_params();
  emulator::EmulatorOptions o_;
  std::atomic<bool> stop_{false};
  emulator::EmulatorStats stats_;
  std::thread thread_;
};

inline emulator::EmulatorOptions emulator_at(int base, const missions::Mission& m) {
  emulator::EmulatorOptions o;
  o.port_base = base;
  o.set_mission(m);
  o.duration_s = 60.0;
  return o;
}

// Flies m over the link, logging to `path` (no gt_* columns: the link has no ground truth).
// With `link_group`, the log has colibri fly's link group too (its arrival times differ run to run).
inline flight::FlightSummary fly_logged(flight::ArdroneLink& link, const missions::Mission& m, const flight::FlightOptions& o,
                                        const std::filesystem::path& path, bool link_group = false) {
  LogGroups g = flight::flight_log_groups();
  g.gt = false;
  g.link = link_group;
  LogWriter w(path, g);
  const flight::FlightSummary s = flight::fly(link, m, drone_params(), o, &w);
  w.close();
  return s;
}

inline flight::ArdroneLinkOptions link_to(int base) {
  flight::ArdroneLinkOptions l;
  l.host = "127.0.0.1";
  l.port_base = base;
  return l;
}

// An emulated drone, a link to it, and a take-off: how every real-time flight starts.
struct Airborne {
  Drone drone;
  flight::ArdroneLink link;
  explicit Airborne(const emulator::EmulatorOptions& eo) : drone(eo), link(link_to(eo.port_base)) {
    if (const auto end = link.take_off()) throw std::runtime_error("take-off: " + end->reason);
  }
};

// `colibri emulate --lockstep` for mission m on this process's ports k (until stopped).
inline emulator::EmulatorOptions lockstep_drone(int k, const missions::Mission& m) {
  emulator::EmulatorOptions eo = emulator_at(port_base(k), m);
  eo.duration_s = 0.0;
  eo.lockstep = true;
  return eo;
}

// `colibri fly --lockstep` to that drone, airborne.
struct LockstepLink {
  flight::ArdroneLink link;
  std::optional<flight::FlightEnd> take_off_end;  // why the take-off did not reach steady flight
  explicit LockstepLink(const emulator::EmulatorOptions& eo, double low_battery_percent = 15.0) : link([&] {
    flight::ArdroneLinkOptions lo = link_to(eo.port_base);
    lo.lockstep = true;
    lo.low_battery_percent = low_battery_percent;
    return lo;
  }()) {
    take_off_end = link.take_off();
  }
};

// Whether a row or an event row of the log holds `what` in its event.
inline bool logged_event(const std::filesystem::path& path, const std::string& what) {
  const FlightLog log = read_log(path);
  for (const LogRow& r : log.rows)
    if (r.event.find(what) != std::string::npos) return true;
  for (const LogEvent& e : log.events)
    if (e.text.find(what) != std::string::npos) return true;
  return false;
}

}  // namespace colibri::testing
