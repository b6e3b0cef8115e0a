// The live view for one command (view_session.hpp).
#include "view_session.hpp"

#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <thread>

#include "colibri/core/camera_geometry.hpp"
#include "colibri/core/error.hpp"

namespace colibri::apps {

namespace {
std::atomic<bool> g_interrupted{false};
}

void add_view_options(CLI::App* c, ViewFlags& f) {
  c->add_option("--view", f.port, "serve the live view on this port (docs/view.md); 0: any free port")
      ->expected(0, 1)
      ->default_str("8080");
  c->add_option("--view-host", f.host, "address the view listens on; other than 127.0.0.1, anyone who can reach it sees the flight")
      ->capture_default_str();
  c->add_option("--view-linger", f.linger_s, "s the page stays up after the flight (default: until Ctrl-C)");
}

view::ViewInfo mission_view_info(const std::string& title, const std::string& source, const Params& p, const missions::Mission& m,
                                 double duration_s, const std::optional<flight::Box>& box, bool truth, bool camera) {
  view::ViewInfo v;
  v.title = title;
  v.source = source;
  for (double t = 0.0; t <= duration_s + 1e-9; t += 0.1) v.path.push_back(m.at(t).x);
  if (box) v.box = std::make_pair(box->min, box->max);
  if (p.marker)
    for (const Vec3& q : marker_points_w(*p.marker)) v.mark_w.push_back(q);
  const flight::SafetyOptions safety;
  v.max_position_std = safety.max_position_std;
  v.max_fixless_s = safety.max_fixless_s;
  v.truth = truth;
  v.camera = camera;
  return v;
}

ViewSession::ViewSession(const ViewFlags& f, view::ViewInfo info, view::ViewControls controls) : f_(f) {
  if (!f.port) return;
  if (*f.port < 0 || *f.port > 65535) throw InputError("--view: port must be in [0, 65535], got " + std::to_string(*f.port));
  if (f.host != "127.0.0.1" && f.host != "localhost")
    std::cerr << "view: warning: listening on " << f.host << ", not 127.0.0.1 only: anyone who can reach it sees the flight"
              << (controls.land ? " and can land it" : "") << "\n";
  view::ViewOptions o;
  o.host = f.host;
  o.port = *f.port;
  server_ = std::make_unique<view::ViewServer>(o, std::move(info), feed_, std::move(controls));
  std::cerr << "view: " << server_->url() << "\n";
}

void ViewSession::linger() {
  if (!on()) return;
  g_interrupted = false;
  auto previous_int = std::signal(SIGINT, [](int) { g_interrupted = true; });
  auto previous_term = std::signal(SIGTERM, [](int) { g_interrupted = true; });
  if (f_.linger_s < 0) std::cerr << "view: the flight has ended; the page stays at " << server_->url() << " until Ctrl-C\n";
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(f_.linger_s < 0 ? 1e9 : f_.linger_s);
  while (!g_interrupted && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::signal(SIGINT, previous_int);
  std::signal(SIGTERM, previous_term);
}

}  // namespace colibri::apps
