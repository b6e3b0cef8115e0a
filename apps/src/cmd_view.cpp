// `colibri view LOG.csv`: a recorded flight on the live view's page, played back at its own pace.
#include "commands.hpp"

#include <algorithm>
#include <chrono>
#include <iostream>
#include <thread>

#include "colibri/ardrone/pave.hpp"
#include "colibri/ardrone/video_decoder.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/camera_geometry.hpp"
#include "colibri/core/files.hpp"
#include "colibri/vision/marker.hpp"
#include "view_session.hpp"

namespace colibri::apps {
namespace {

// The video's images on the log's clock: the first frame at the first row plus offset_s, the
// others at their PaVE timestamps after it.
struct TimedImage {
  double t;
  cv::Mat bgr;
};
std::vector<TimedImage> read_video(const std::string& path, double t0, double offset_s) {
  const std::vector<std::uint8_t> bytes = read_file_bytes(path);
  const ardrone::PaveSplit split = ardrone::split_pave(bytes);
  if (split.frames.empty()) throw InputError(path + ": no PaVE frame in it (a capture of the drone's video port, 5555)");
  ardrone::H264Decoder dec;
  std::vector<TimedImage> out;
  const std::uint32_t ts0 = split.frames.front().timestamp_ms;
  for (const ardrone::PaveFrame& f : split.frames)
    if (auto img = dec.decode(f, 0.0)) out.push_back({t0 + offset_s + 1e-3 * static_cast<double>(img->timestamp_ms - ts0), std::move(img->bgr)});
  for (auto& img : dec.flush()) out.push_back({t0 + offset_s + 1e-3 * static_cast<double>(img.timestamp_ms - ts0), std::move(img.bgr)});
  if (out.empty()) throw InputError(path + ": no frame of it decodes (" + std::to_string(dec.errors()) + " decoding errors)");
  return out;
}

struct ViewCommands {
  std::string cmdline;
  std::string log, video, params;
  double speed = 1.0, video_offset = 0.0;
  ViewFlags flags;
  CLI::App* c = nullptr;
  void add(CLI::App& app) {
    c = app.add_subcommand("view", "Play a recorded flight back on the live view's page (docs/view.md)");
    c->add_option("LOG", log, "flight log (CSV, docs/formats.md)")->required();
    c->add_option("--video", video, "the flight's video: a capture of the drone's PaVE stream (port 5555)");
    c->add_option("--video-offset", video_offset, "s from the log's first row to the video's first frame")->capture_default_str();
    c->add_option("--params", params, "parameter file whose camera and marker find the mark in the video (default: colibri params defaults)");
    c->add_option("--speed", speed, "playback speed, 1: as flown")->capture_default_str();
    c->add_option("--port", flags.port, "port to serve the page on (0: any free port)")->default_str("8080");
    c->add_option("--host", flags.host, "address to listen on; other than 127.0.0.1, anyone who can reach it sees the flight")->capture_default_str();
    c->add_option("--linger", flags.linger_s, "s the page stays up after the playback (default: until Ctrl-C)");
    c->callback([&] { run(); });
  }
  void run();
};

void ViewCommands::run() {
  if (!(speed > 0.0 && speed <= 1000.0)) throw InputError("--speed: must be in (0, 1000], got " + fmt(speed));
  if (!flags.port) flags.port = 8080;
  // The whole log first: a malformed one is refused as `log check` refuses it, before anything is served.
  const FlightLog fl = read_log(log);
  if (fl.rows.empty()) throw InputError(log + ": no navdata rows to play back");
  const Params p = load_params(params);
  const double t0 = fl.rows.front().t;
  std::vector<TimedImage> images;
  if (!video.empty()) images = read_video(video, t0, video_offset);
  view::ViewInfo info;
  info.title = "view " + log;
  info.source = "view";
  double last_path_t = -1e300;
  for (const LogRow& r : fl.rows)
    if (r.has_ref && r.t >= last_path_t + 0.1) {
      info.path.push_back(r.ref);
      last_path_t = r.t;
    }
  if (p.marker)
    for (const Vec3& q : marker_points_w(*p.marker)) info.mark_w.push_back(q);
  info.truth = fl.groups.gt;
  info.camera = !images.empty();
  ViewSession vs(flags, std::move(info));
  view::Feed& feed = *vs.feed();
  std::cerr << "view: playing " << log << " (" << fl.rows.size() << " rows, " << fmt(fl.rows.back().t - t0, 1) << " s"
            << (images.empty() ? std::string() : ", " + std::to_string(images.size()) + " images") << ") at " << fmt(speed, 2) << "x\n";
  const auto wall0 = std::chrono::steady_clock::now();
  const auto wait_for = [&](double t) {
    std::this_thread::sleep_until(wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>((t - t0) / speed)));
  };
  std::size_t ri = 0, ei = 0, ii = 0;
  const LogRow* last = &fl.rows.front();
  while (ri < fl.rows.size() || ei < fl.events.size() || ii < images.size()) {
    const double tr = ri < fl.rows.size() ? fl.rows[ri].t : 1e300;
    const double te = ei < fl.events.size() ? fl.events[ei].t : 1e300;
    const double tv = ii < images.size() ? images[ii].t : 1e300;
    if (tr <= te && tr <= tv) {
      wait_for(tr);
      last = &fl.rows[ri];
      feed.row(fl.rows[ri++]);
    } else if (te <= tv) {
      wait_for(te);
      feed.event(te, fl.events[ei++].text);
    } else {
      wait_for(tv);
      // The mark found as the runtime would, with the attitude of the row before.
      if (p.camera && p.marker) {
        const vision::MarkObservation obs =
            vision::locate_mark(images[ii].bgr, last->nav.roll, last->nav.pitch, last->nav.yaw, *p.camera, *p.marker);
        feed.image(tv, images[ii].bgr, &obs);
      } else {
        feed.image(tv, images[ii].bgr, nullptr);
      }
      ++ii;
    }
  }
  std::cerr << "view: played to the end\n";
  vs.linger();
}

}  // namespace

std::shared_ptr<void> add_view_commands(CLI::App& app, const std::string& cmdline) { return make_group<ViewCommands>(app, cmdline); }

}  // namespace colibri::apps
