// `colibri emulate`: the simulator behind the AR.Drone's protocol.
#include "commands.hpp"

#include <atomic>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "colibri/core/error.hpp"
#include "colibri/emulator/emulator.hpp"
#include "colibri/missions/mission.hpp"
#include "view_session.hpp"

namespace colibri::apps {
namespace {

struct EmulateCommands {
  std::string cmdline;
  emulator::EmulatorOptions emu;
  std::string emu_params, emu_mission;
  ViewFlags view;
  bool emu_no_wind = false, emu_no_video = false;
  std::vector<double> emu_silent, emu_freeze;
  CLI::App* emulate = nullptr;
  void add(CLI::App& app);
};

void EmulateCommands::add(CLI::App& app) {
  emulate = app.add_subcommand("emulate", "Run the simulator behind the AR.Drone's protocol on 127.0.0.1 (docs/real-drone.md)");
  emulate->add_option("--params", emu_params, "parameter file (default: colibri params defaults)");
  emulate->add_option("--plant", emu.plant, "linear or ardrone")->capture_default_str();
  emulate->add_option("--port-base", emu.port_base, "navdata port; video on +1, AT commands on +2")->capture_default_str();
  emulate->add_option("--seed", emu.seed, "master seed of every noise source")->capture_default_str();
  emulate->add_option("--mission", emu_mission, "place the landed drone where this mission starts");
  emulate->add_option("--duration", emu.duration_s, "s to run (0: until Ctrl-C)")->capture_default_str();
  emulate->add_option("--battery", emu.battery_percent, "battery at start, %")->capture_default_str();
  emulate->add_option("--battery-drain", emu.battery_drain_per_s, "battery drain while flying, % per s (0: a bench supply)")->capture_default_str();
  emulate->add_flag("--no-wind", emu_no_wind, "still air");
  emulate->add_flag("--no-video", emu_no_video, "no camera stream");
  emulate->add_option("--navdata-loss", emu.faults.navdata_loss, "probability a navdata packet is lost")->capture_default_str();
  emulate->add_option("--navdata-latency", emu.faults.navdata_latency_s, "s added to every navdata packet")->capture_default_str();
  emulate->add_option("--navdata-jitter", emu.faults.navdata_jitter_s, "s of uniform spread on top")->capture_default_str();
  emulate->add_option("--navdata-reorder", emu.faults.navdata_reorder, "probability a packet swaps with the next")->capture_default_str();
  emulate->add_option("--navdata-corrupt", emu.faults.navdata_corrupt, "probability a packet gets a flipped byte")->capture_default_str();
  emulate->add_option("--burst-every", emu.faults.burst_every_s, "s between navdata slow-downs (0: none)")->capture_default_str();
  emulate->add_option("--burst-length", emu.faults.burst_s, "s each slow-down lasts")->capture_default_str();
  emulate->add_option("--burst-rate", emu.faults.burst_rate_hz, "navdata rate during a slow-down, Hz")->capture_default_str();
  emulate->add_option("--navdata-silent", emu_silent, "no navdata from FROM to TO s")->expected(2)->delimiter(',');
  emulate->add_option("--video-freeze", emu_freeze, "no video frame from FROM to TO s")->expected(2)->delimiter(',');
  emulate->add_option("--freeze-every", emu.faults.video_freeze_every_s, "s between video freezes (0: none)")->capture_default_str();
  emulate->add_option("--freeze-length", emu.faults.video_freeze_s, "s each freeze lasts")->capture_default_str();
  emulate->add_option("--navdata-seq-jump", emu.faults.sequence_jump_at_s, "at S s, one packet numbered 295,700 ahead (a stray number)");
  emulate->add_option("--emergency", emu.faults.emergency_at_s, "at S s, the motors cut (a crash, the vendor app's emergency button)");
  emulate->add_option("--navdata-seq-restart", emu.faults.sequence_restart_at_s, "at S s, the numbering starts again from 1 (a reboot)");
  emulate->add_flag("--lockstep", emu.lockstep,
                    "no wall clock: step only when `colibri fly --lockstep` has answered each navdata packet (the same flight on every run)");
  add_view_options(emulate, view);
  emulate->add_option("--truth", emu.truth_log, "write the emulator's own flight log here: navdata as measured, command applied, ground truth");
  emulate->callback([&] {
    Params p = load_params(emu_params);
    emu.wind = !emu_no_wind;
    emu.video = !emu_no_video;
    if (!emu_mission.empty()) emu.set_mission(*missions::load(emu_mission));
    if (!emu_silent.empty()) emu.faults.navdata_silent_from_s = emu_silent[0], emu.faults.navdata_silent_to_s = emu_silent[1];
    if (!emu_freeze.empty()) emu.faults.video_freeze_from_s = emu_freeze[0], emu.faults.video_freeze_to_s = emu_freeze[1];
    emu.validate();
    // The drone's side: the truth and the camera it sends; the mission's path when one is named.
    const auto shown = missions::load(emu_mission.empty() ? "hover" : emu_mission);
    view::ViewInfo info = mission_view_info("emulate" + (emu_mission.empty() ? std::string() : " " + emu_mission), "emulate", p, *shown,
                                            emu_mission.empty() ? 0.0 : shown->duration(), std::nullopt, true, emu.video);
    ViewSession vs(view, std::move(info));
    emu.watch = vs.feed();
    emu.image_watch = vs.feed();
    static std::atomic<bool> stop{false};
    std::signal(SIGINT, [](int) { stop = true; });
    std::signal(SIGTERM, [](int) { stop = true; });
    const emulator::EmulatorStats st = emulator::run_emulator(p, emu, stop, [&] {
      std::cerr << "emulate: AR.Drone on " << emu.host << ", navdata " << emu.port_base << ", video " << emu.port_base + 1 << ", AT "
                << emu.port_base + 2 << (emu.lockstep ? "; lockstep: steps only for colibri fly --lockstep" : "")
                << (emu.duration_s > 0 ? "" : "; Ctrl-C stops") << "\n";
    }, [](const std::string& line) { std::cerr << "emulate: " << line << "\n"; });
    std::cout << "emulated: " << st.at_commands << " AT commands (" << st.pcmd << " AT*PCMD, " << st.at_errors << " malformed, "
              << st.at_out_of_sequence << " out of sequence), " << st.navdata_sent
              << " navdata packets sent (" << st.navdata_dropped << " dropped), " << st.frames_sent << " video frames, "
              << st.take_offs << " take-offs, " << st.landings << " landings, " << st.watchdog_hovers << " watchdog hovers; "
              << st.at_foreign << " AT datagrams and " << st.wakeups_foreign << " wake-ups from other sources ignored\n";
  });
}

}  // namespace

std::shared_ptr<void> add_emulate_commands(CLI::App& app, const std::string& cmdline) { return make_group<EmulateCommands>(app, cmdline); }

}  // namespace colibri::apps
