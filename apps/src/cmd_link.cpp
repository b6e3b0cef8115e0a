// `colibri link check`: is the drone there, and ready to fly? Without a motion command.
#include "commands.hpp"

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/flight/ardrone_link.hpp"

namespace colibri::apps {
namespace {

struct LinkCommands {
  std::string cmdline;
  flight::ArdroneLinkOptions opt;
  double seconds = 2.0;
  bool no_video = false;
  std::string frames_dir;
  double frame_every = 1.0;
  CLI::App* link = nullptr;
  void add(CLI::App& app);
  void check() const;
};

void LinkCommands::add(CLI::App& app) {
  link = app.add_subcommand("link", "The link to an AR.Drone 2.0 (docs/real-drone.md)");
  link->require_subcommand(1);
  CLI::App* c = link->add_subcommand("check", "Wake the navdata, print the drone's state, battery, navdata, video and round trip; "
                                              "sends no motion command");
  c->add_option("--drone", opt.host, "the drone's IPv4 address")->capture_default_str();
  c->add_option("--port-base", opt.port_base, "navdata port; video on +1, AT commands on +2")->capture_default_str();
  c->add_option("--seconds", seconds, "s to listen to the navdata")->capture_default_str()->check(CLI::Range(0.2, 60.0));
  c->add_flag("--no-video", no_video, "do not connect to the video stream (and do not count its absence against flying)");
  c->add_option("--save-frames", frames_dir,
                "write the front camera's images into this existing directory as frame_NNN.png (for vision calibrate-colour "
                "and calibrate-camera)");
  c->add_option("--frame-every", frame_every, "s between images saved")->capture_default_str()->check(CLI::PositiveNumber);
  c->callback([this] { check(); });
}

void LinkCommands::check() const {
  flight::ArdroneLinkOptions o = opt;
  o.motion = false;
  o.video = !no_video;
  if (!frames_dir.empty() && no_video) throw InputError("--save-frames: the images come from the video: drop --no-video");
  if (!frames_dir.empty() && !std::filesystem::is_directory(frames_dir)) throw InputError("--save-frames: " + frames_dir + ": no such directory");
  flight::ArdroneLink l(o);  // the handshake: wake-up, full navdata, acknowledgement
  int saved = 0;
  std::optional<double> last_saved;  // s, the link's clock
  const auto save = [&](const flight::LinkInput::Image& im) {
    if (last_saved && im.t_capture < *last_saved + frame_every) return;
    last_saved = im.t_capture;
    char name[32];
    std::snprintf(name, sizeof name, "frame_%03d.png", saved);
    std::vector<uchar> png;
    if (!cv::imencode(".png", im.bgr, png)) throw std::runtime_error("PNG encoding failed");
    write_file_atomic(std::filesystem::path(frames_dir) / name, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
    ++saved;
  };
  const flight::LinkCheck c = frames_dir.empty() ? l.check(seconds) : l.check(seconds, save);
  std::cout << "AR.Drone at " << o.host << " (ports " << o.port_base << "-" << o.port_base + 2 << ")\n";
  std::cout << "  navdata: " << c.packets << " packets in " << fmt(c.seconds, 1) << " s (" << fmt(c.navdata_hz, 1) << " Hz), "
            << (c.demo_mode ? "demo mode" : "full mode (demo mode off)") << ", lost " << c.lost << ", rejected " << c.rejected
            << "; arrival over the least-delayed packet p50 " << fmt(1e3 * c.delay_p50_s, 2) << " ms, p99 " << fmt(1e3 * c.delay_p99_s, 2)
            << " ms\n";
  std::cout << "  drone: " << (c.state.empty() ? "no state" : c.state) << ", battery " << c.battery_percent << " %"
            << (c.low_battery ? " (low-battery bit set)" : "") << (c.emergency ? ", EMERGENCY" : "")
            << (c.com_watchdog ? ", command watchdog set (no motion command for 2 s: expected here)" : "") << "\n";
  std::cout << "  round trip: configuration acknowledged " << fmt(1e3 * c.configuration_round_trip_s, 1) << " ms after the first AT*CONFIG\n";
  if (!no_video)
    std::cout << "  video: " << (c.video ? "connected, " + std::to_string(c.images) + " images decoded (" +
                                               fmt(static_cast<double>(c.images) / std::max(c.seconds, 1e-9), 1) + " per s), " +
                                               std::to_string(c.video_errors) + " decode errors"
                                         : std::string("not connected")) << "\n";
  if (!frames_dir.empty()) std::cout << "  saved " << saved << " images into " << frames_dir << "\n";
  std::cout << "  sent: the wake-up, AT*CONFIG, AT*CTRL and AT*COMWDG only (no AT*REF, AT*FTRIM or AT*PCMD)\n";
  std::vector<std::string> no;
  if (c.packets == 0) no.push_back("no navdata while listening");
  if (c.emergency) no.push_back("the drone is in its emergency state");
  if (c.low_battery || static_cast<double>(c.battery_percent) < o.low_battery_percent)
    no.push_back("battery " + std::to_string(c.battery_percent) + " %, below what a flight needs");
  if (c.state != "landed" && c.packets > 0) no.push_back("the drone is not landed (" + c.state + ")");
  if (!no_video && c.images == 0) no.push_back("no video image: a flight would have no visual fix");
  if (no.empty()) {
    std::cout << "ready to fly\n";
    return;
  }
  std::string why = no.front();
  for (std::size_t i = 1; i < no.size(); ++i) why += "; " + no[i];
  throw CommandExit{1, "not ready to fly: " + why};
}

}  // namespace

std::shared_ptr<void> add_link_commands(CLI::App& app, const std::string& cmdline) { return make_group<LinkCommands>(app, cmdline); }

}  // namespace colibri::apps
