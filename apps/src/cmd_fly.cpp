// `colibri fly`: a mission flown on an AR.Drone 2.0 (or the emulator).
#include "commands.hpp"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "colibri/core/error.hpp"
#include "colibri/flight/ardrone_link.hpp"
#include "colibri/flight/gauges.hpp"
#include "colibri/flight/runtime.hpp"
#include "colibri/missions/mission.hpp"
#include "view_session.hpp"

namespace colibri::apps {
namespace {

struct FlyCommands {
  std::string cmdline;
  std::string real_mission, real_params, real_out, real_gauges;
  flight::ArdroneLinkOptions real_link;
  flight::FlightOptions real_opt;
  std::vector<double> real_box;
  std::string delay_comp = "vertical";
  bool no_cancel = false;
  flight::ExcitationOptions real_ex;
  ViewFlags view;
  CLI::App* flyc = nullptr;
  void add(CLI::App& app);
  void run();
};

void FlyCommands::add(CLI::App& app) {
  flyc = app.add_subcommand("fly", "Fly a mission on an AR.Drone 2.0 (or the emulator): take off, fly, land (docs/real-drone.md)");
  flyc->add_option("MISSION", real_mission,
                   "hover, waypoints, circle, eight, a mission file, or excite (an identification flight, docs/ident.md)")
      ->required();
  flyc->add_option("--params", real_params, "parameter file (model, filter, controller, camera, marker)")->required();
  flyc->add_option("--drone", real_link.host, "the drone's IPv4 address")->capture_default_str();
  flyc->add_option("--port-base", real_link.port_base, "navdata port; video on +1, AT commands on +2")->capture_default_str();
  flyc->add_option("--out", real_out, "flight log to write")->required();
  flyc->add_option("--duration", real_opt.duration_s, "mission time flown, s (default: the mission's length)");
  add_box_option(flyc, real_box);
  add_flight_mode(flyc, delay_comp, no_cancel);
  flyc->add_option("--gauges", real_gauges, "write the queues, memory and descriptors here as CSV, every --gauges-every s (a long flight's watch)");
  flyc->add_option("--gauges-every", real_opt.gauge_every_s, "s of flight between two gauge rows")->capture_default_str();
  flyc->add_option("--amplitude", real_ex.amplitude, "excite: peak excitation per command channel, in (0, 1]")->capture_default_str();
  flyc->add_option("--hold-gain", real_ex.hold_gain, "excite: the hold's stiffness against the controller's, in (0, 2]")->capture_default_str();
  flyc->add_option("--seed", real_ex.seed, "excite: seed of the excitation (written in the log)")->capture_default_str();
  flyc->add_flag("--lockstep", real_link.lockstep, "against `colibri emulate --lockstep` on 127.0.0.1: the same flight on every run, as fast as it computes");
  add_view_options(flyc, view);
  flyc->callback([&] { run(); });
}

// Once, before take-off: without real-time scheduling a busy machine delays control cycles by
// milliseconds (docs/performance.md, bench/load_latency.sh). Busy: a 1-minute load average above
// half the cores.
void warn_if_loaded_without_realtime(const flight::ArdroneLink& link) {
  if (link.realtime()) return;
  double load = 0.0;
  std::ifstream("/proc/loadavg") >> load;
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  if (load > 0.5 * cores)
    std::cerr << "fly: warning: no real-time scheduling on a busy machine (load " << fmt(load, 2) << " on " << cores
              << " cores): control cycles may wait for other programs; run as root or give an rtprio limit\n";
}

void FlyCommands::run() {
  const Params p = read_all_params(real_params);
  const auto mission = missions::load(real_mission);
  if (flyc->count("--duration") == 0) real_opt.duration_s = mission->duration();
  const bool excite = real_mission == "excite";
  for (const char* o : {"--amplitude", "--hold-gain", "--seed"})
    if (!excite && flyc->count(o) > 0) throw InputError(std::string(o) + ": only for `colibri fly excite`");
  if (excite) {
    // The excitation moves the drone by up to a metre: on a real drone the box is not optional.
    if (real_box.empty() && !real_link.lockstep)
      throw InputError("fly excite: --box is required on a real drone; for the hold at (0, 0, 1.2) m in front of the mark, "
                       "for instance --box " + std::string(kExciteBox));
    real_opt.excitation = real_ex;
  }
  real_opt.safety.box = checked_box(real_box, *mission, real_opt.duration_s, "not taking off");
  real_opt.delay_compensation = flight::parse_delay_compensation(delay_comp);
  real_opt.cancel_disturbance = !no_cancel;
  real_opt.vision_thread = !real_link.lockstep;  // lockstep: each image before the packet that announces it
  if (flyc->count("--gauges-every") > 0 && real_gauges.empty()) throw InputError("--gauges-every: only with --gauges FILE");
  real_opt.validate();
  ensure_parent_dir(real_out);
  std::optional<flight::GaugeLog> gauges;
  if (!real_gauges.empty()) {
    ensure_parent_dir(real_gauges);
    gauges.emplace(real_gauges);
  }
  // The page first: a port in use is refused before the drone is touched.
  std::atomic<flight::ArdroneLink*> live{nullptr};  // what the page's buttons act on, once connected
  view::ViewInfo info = mission_view_info("fly " + mission->name(), "fly", p, *mission, real_opt.duration_s, real_opt.safety.box, false, true);
  info.link_silence_s = real_link.navdata_land_s;
  ViewSession vs(view, std::move(info),
                 view::ViewControls{[&] { if (auto* l = live.load()) l->request_land(); }, [&] { if (auto* l = live.load()) l->emergency(); }});
  real_opt.watch = vs.feed();
  real_opt.image_watch = vs.feed();
  static flight::ArdroneLink* active = nullptr;
  flight::ArdroneLink link(real_link);
  live = &link;
  // Before the link goes: the buttons then have nothing to act on.
  struct Unlive {
    std::atomic<flight::ArdroneLink*>& l;
    ~Unlive() { l = nullptr; }
  } unlive{live};
  active = &link;
  warn_if_loaded_without_realtime(link);
  auto on_signal = [](int) {
    if (active) active->stop();
  };
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  LogGroups groups = flight::flight_log_groups();
  groups.gt = false;   // a real drone has no ground truth
  groups.link = true;  // but a sequence number, an arrival time and a state per sample
  LogWriter w(real_out, groups);
  if (gauges) real_opt.gauge = [&](const flight::LoopGauges& g) { gauges->write(g, link.take_queue_peaks(), w.buffered()); };
  // Taking off and landing: the navdata rows, with no command, estimate or reference.
  std::optional<flight::LandingWatch> watch;  // the box, through the landing
  const auto log_sample = [&](const flight::LinkSample& s) {
    LogRow r;
    r.t = s.nav.t;
    r.nav = s.nav;
    r.has_link = true;
    r.seq = s.link.seq;
    r.t_rx = s.link.t_rx;
    r.state = s.link.state;
    r.event = s.event;
    if (watch) flight::add_event(r.event, watch->add(s.nav));
    r.has_u = false;  // the firmware's own climb and descent, not a command
    if (!w.last_t() || r.t > *w.last_t()) w.write(r);
    if (real_opt.watch) real_opt.watch->row(r);
  };
  const auto log_event = [&](double t, const std::string& text) {
    w.write_event(t, text);
    if (real_opt.watch) real_opt.watch->event(t, text);
  };
  std::cerr << "fly: taking off; Ctrl-C lands\n";
  std::optional<flight::FlightEnd> end;
  flight::FlightSummary sum;
  bool landed = false;
  flight::ArdroneLinkStats ls;  // one reading, for the log and the summary
  try {
    end = link.take_off(15.0, log_sample);
    if (end) log_event(link.now(), "end: " + end->reason);
    if (!end) {
      std::cerr << "fly: flying " << mission->name() << " for " << fmt(real_opt.duration_s, 1) << " s; Ctrl-C lands\n";
      link.take_queue_peaks();  // the gauges read the flight's queues, not the take-off's
      sum = flight::fly(link, *mission, p, real_opt, &w);
      if (sum.end_cause != flight::EndCause::kCompleted) end = flight::FlightEnd{sum.end_cause, sum.end_reason};
    }
    if (real_opt.safety.box && sum.last_position_w) watch.emplace(*real_opt.safety.box, *sum.last_position_w);
    // Navdata silent: the landing cannot be seen, and the drone's own watchdog lands it.
    landed = link.land(end && end->cause == flight::EndCause::kLinkLost ? 3.0 : 10.0, log_sample);
    if (!landed) log_event(link.now(), "landing not confirmed: the drone did not report landed");
    ls = link.stats();
    log_event(link.now(), flight::navdata_counts(ls));  // what the summary says too
    w.close();
    if (gauges) gauges->close();
  } catch (...) {
    link.land(3.0, log_sample);
    w.close();  // the rows so far, readable, in place of the partial file
    throw;
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  active = nullptr;
  if (!link.realtime())
    std::cerr << "fly: note: no real-time scheduling for the control loop (needs CAP_SYS_NICE, or root); cycles may "
                 "have waited for the video threads\n";
  std::cout << "flew " << mission->name() << ": " << sum.cycles << " cycles, " << sum.fixes_logged << " visual fixes from "
            << sum.images << " images (" << ls.images << " received, " << sum.windowed << " fixes in the tracking window), " << sum.safety_hovers << " cycles of safety hover, "
            << ls.silence_hovers << " hovers on navdata silence; " << flight::navdata_counts(ls) << "; wrote " << real_out << "\n";
  if (excite) std::cout << excitation_text(sum, real_out) << "\n";
  const std::string landing = landed ? "landed" : "landing not confirmed (no navdata)";
  std::cout.flush();
  vs.linger();
  if (end) throw CommandExit{exit_status(end->cause), "ended early: " + end->reason + "; " + landing};
  if (!landed) throw CommandExit{kExitNotLanded, "mission flown; " + landing};
  std::cout << "mission flown to its end; landed\n";
}

}  // namespace

std::shared_ptr<void> add_fly_commands(CLI::App& app, const std::string& cmdline) { return make_group<FlyCommands>(app, cmdline); }

}  // namespace colibri::apps
