// The live view's server (server.hpp): one pump thread turns the feed into updates and JPEG images,
// cpp-httplib's threads hand them to the pages.
#include "colibri/view/server.hpp"

#include <httplib.h>
#include <sys/socket.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "colibri/core/error.hpp"
#include "colibri/flight/scheduling.hpp"
#include "colibri/view/overlay.hpp"

#ifndef COLIBRI_VIEW_WEB_DIR
#error "COLIBRI_VIEW_WEB_DIR: the build tree's page directory"
#endif

namespace colibri::view {

using nlohmann::json;

std::filesystem::path default_web_dir() { return COLIBRI_VIEW_WEB_DIR; }

namespace {

// The page's own files; nothing else is served from the directory.
struct PageFile {
  const char* path;
  const char* name;
  const char* type;
};
constexpr PageFile kPageFiles[] = {
    {"/", "index.html", "text/html; charset=utf-8"},
    {"/view.js", "view.js", "text/javascript; charset=utf-8"},
    {"/view.css", "view.css", "text/css; charset=utf-8"},
    {"/uPlot.iife.min.js", "uPlot.iife.min.js", "text/javascript; charset=utf-8"},
    {"/uPlot.min.css", "uPlot.min.css", "text/css; charset=utf-8"},
};

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw InputError(p.string() + ": the live view's page file is missing (build the project, or npm ci in view/web)");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

json vec(const Vec4& v) { return json::array({v(0), v(1), v(2), v(3)}); }
json opt_vec(bool has, const Vec4& v) { return has ? vec(v) : json(nullptr); }

// The figures over the last second of the log's clock, and the link's losses.
class LinkFigures {
 public:
  void add(const Sample& s) {
    if (!s.nav) return;
    last_t_ = s.t;
    navs_.push_back(s.t);
    if (s.has_vis) fixes_.push_back(s.t);
    if (s.has_link) {
      if (last_seq_ && s.seq > *last_seq_ + 1) lost_ += s.seq - *last_seq_ - 1;
      last_seq_ = s.seq;
    }
    while (!navs_.empty() && navs_.front() <= last_t_ - 1.0) navs_.pop_front();
    while (!fixes_.empty() && fixes_.front() <= last_t_ - 1.0) fixes_.pop_front();
  }
  json to_json(double silence_s, std::uint64_t dropped_rows, std::uint64_t dropped_frames) const {
    return {{"rate_hz", navs_.size()}, {"fixes_hz", fixes_.size()}, {"lost", lost_}, {"silence_s", silence_s},
            {"dropped_rows", dropped_rows}, {"dropped_frames", dropped_frames}};
  }

 private:
  std::deque<double> navs_, fixes_;  // row times within the last second: bounded by the rates
  double last_t_ = 0.0;
  std::optional<std::uint32_t> last_seq_;
  std::uint64_t lost_ = 0;
};

// What the drone is doing, as far as the rows tell.
std::string phase(const Sample& s, const std::string& last) {
  const std::string_view ev(s.event.data());
  if (s.state[0] != '\0') return s.state.data();
  if (ev.find("landed") != std::string_view::npos) return "landed";
  if (s.has_status) return s.status.hover ? "hovering (safety)" : "flying";
  if (s.nav && !s.has_u) return ev.find("landing") != std::string_view::npos || last == "flying" || last == "landing" ? "landing" : last;
  // The emulator's rows: the truth alone says whether it is up (its state goes with packets only).
  if (s.nav && s.has_gt) return s.gt(2) <= 0.02 ? "landed" : "flying";
  return last;
}

json now_json(const Sample& s, const std::string& ph) {
  json j = {{"t", s.t},
            {"u", vec(s.u)},
            {"est", opt_vec(s.has_est, s.est)},
            {"ref", opt_vec(s.has_ref, s.ref)},
            {"gt", opt_vec(s.has_gt, s.gt)},
            {"nav", {s.navdata.vx_b, s.navdata.vy_b, s.navdata.z, s.navdata.roll, s.navdata.pitch, s.navdata.yaw}},
            {"phase", ph}};
  if (s.has_status)
    j["status"] = {{"mission_s", s.status.mission_s}, {"position_std", s.status.position_std}, {"since_fix_s", s.status.since_fix_s},
                   {"hover", s.status.hover}, {"battery", s.status.battery_percent}};
  return j;
}

}  // namespace

struct ViewServer::Impl {
  Impl(const ViewOptions& opt, ViewInfo inf, Feed& f, ViewControls c) : o(opt), info(std::move(inf)), feed(f), controls(std::move(c)) {}
  ViewOptions o;
  ViewInfo info;
  Feed& feed;
  ViewControls controls;
  httplib::Server svr;
  int bound_port = 0;
  std::vector<std::pair<PageFile, std::string>> files;
  std::string info_json;

  mutable std::mutex m;
  std::condition_variable cv;
  std::deque<std::pair<std::uint64_t, std::shared_ptr<const std::string>>> batches;  // the last history_s
  std::uint64_t next_batch = 0;
  std::size_t history_bytes = 0;
  std::shared_ptr<const std::string> jpeg;
  std::uint64_t jpeg_seq = 0;
  bool quit = false;
  ViewStats st;
  std::thread listener, pump;

  // The pump's own.
  LinkFigures link;
  std::string last_phase = "waiting";
  double last_pt_t = -1e300;
  double last_row_wall = 0.0;
  std::optional<Sample> last_nav;

  void load_files() {
    const std::filesystem::path dir = o.web_dir.empty() ? default_web_dir() : o.web_dir;
    for (const PageFile& f : kPageFiles) files.emplace_back(f, read_file(dir / f.name));
    json j = {{"title", info.title}, {"source", info.source}, {"truth", info.truth}, {"camera", info.camera},
              {"max_position_std", info.max_position_std}, {"max_fixless_s", info.max_fixless_s},
              {"link_silence_s", info.link_silence_s}, {"controls", static_cast<bool>(controls.land)},
              {"history_s", o.history_s}};
    json path = json::array();
    for (const Vec4& p : info.path) path.push_back(vec(p));
    j["path"] = path;
    json mark = json::array();
    for (const Vec3& p : info.mark_w) mark.push_back({p(0), p(1), p(2)});
    j["mark"] = mark;
    if (info.box) j["box"] = {{info.box->first(0), info.box->first(1), info.box->first(2)}, {info.box->second(0), info.box->second(1), info.box->second(2)}};
    info_json = j.dump();
  }

  void publish(std::string text) {
    auto b = std::make_shared<const std::string>(std::move(text));
    std::lock_guard lk(m);
    history_bytes += b->size();
    batches.emplace_back(next_batch++, std::move(b));
    const auto keep = static_cast<std::size_t>(o.history_s / o.batch_s) + 1;
    while (batches.size() > keep) {
      history_bytes -= batches.front().second->size();
      batches.pop_front();
    }
    ++st.batches;
    cv.notify_all();
  }

  // One update: the strips' points, the fixes, the events, the latest row and the link's figures.
  void batch(const std::vector<Sample>& got, double now_s) {
    json pts = json::array(), fixes = json::array(), events = json::array();
    for (const Sample& s : got) {
      link.add(s);
      last_row_wall = s.wall_s;
      if (s.event[0] != '\0') events.push_back({s.t, s.event.data()});
      if (!s.nav) continue;
      last_phase = phase(s, last_phase);
      if (s.has_vis) fixes.push_back({s.vis.x_w, s.vis.y_w});
      if (s.t >= last_pt_t + o.batch_s - 1e-9 && (s.has_est || s.has_gt)) {
        pts.push_back({s.t, opt_vec(s.has_est, s.est), opt_vec(s.has_ref, s.ref), opt_vec(s.has_gt, s.gt)});
        last_pt_t = s.t;
      }
      last_nav = s;
    }
    json j = {{"pts", pts}, {"fixes", fixes}, {"events", events}, {"phase", last_phase},
              {"sent_ms", std::chrono::duration<double, std::milli>(std::chrono::system_clock::now().time_since_epoch()).count()}};
    if (last_nav) {
      j["now"] = now_json(*last_nav, last_phase);
      j["age_s"] = got.empty() ? 0.0 : now_s - got.back().wall_s;  // how long the newest row waited here
    }
    j["link"] = link.to_json(last_row_wall > 0.0 ? now_s - last_row_wall : 0.0, feed.dropped_rows(), feed.dropped_frames());
    publish(j.dump());
  }

  // Every 10 ms an image, when one came (the camera's 30 Hz, not the updates' rate); every
  // batch_s an update.
  void run_pump() {
    flight::lower_priority();
    constexpr double kFramePoll_s = 0.01;
    std::vector<Sample> got;
    auto next = std::chrono::steady_clock::now();
    double last_batch = 0.0, last_update = 0.0;
    for (;;) {
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(kFramePoll_s));
      {
        std::unique_lock lk(m);
        if (cv.wait_until(lk, next, [&] { return quit; })) return;
      }
      if (std::optional<Frame> f = feed.take_frame()) {
        auto j = std::make_shared<const std::string>(encode_jpeg(draw_observation(*f)));
        std::lock_guard lk(m);
        jpeg = std::move(j);
        ++jpeg_seq;
        ++st.frames;
        cv.notify_all();
      }
      const double now_s = steady_now_s();
      if (now_s - last_update < o.batch_s - 1e-3) continue;
      last_update = now_s;
      got.clear();
      feed.drain(got);
      if (!got.empty() || now_s - last_batch > 0.5) {
        batch(got, now_s);
        last_batch = now_s;
      }
      std::lock_guard lk(m);
      st.rows += got.size();
    }
  }

  // A long-lived response (the events, the camera): counted while open, never cached.
  void stream(httplib::Response& res, const char* type, httplib::ContentProviderWithoutLength provider) {
    {
      std::lock_guard lk(m);
      ++st.clients;
    }
    res.set_header("Cache-Control", "no-store");
    res.set_chunked_content_provider(type, std::move(provider), [this](bool) {
      std::lock_guard lk(m);
      --st.clients;
    });
  }

  void routes() {
    for (const auto& [f, text] : files) {
      const std::string* body = &text;
      const char* type = f.type;
      svr.Get(f.path, [body, type](const httplib::Request&, httplib::Response& res) { res.set_content(*body, type); });
    }
    svr.Get("/info", [this](const httplib::Request&, httplib::Response& res) { res.set_content(info_json, "application/json"); });
    svr.Get("/frame.jpg", [this](const httplib::Request&, httplib::Response& res) {
      std::shared_ptr<const std::string> j;
      {
        std::lock_guard lk(m);
        j = jpeg;
      }
      if (!j) {
        res.status = 404;
        res.set_content("no image yet\n", "text/plain");
        return;
      }
      res.set_header("Cache-Control", "no-store");
      res.set_content(*j, "image/jpeg");
    });
    svr.Get("/events", [this](const httplib::Request&, httplib::Response& res) {
      auto cursor = std::make_shared<std::uint64_t>(0);
      stream(res, "text/event-stream", [this, cursor](std::size_t, httplib::DataSink& sink) {
        std::vector<std::shared_ptr<const std::string>> out;
        {
          std::unique_lock lk(m);
          cv.wait_for(lk, std::chrono::seconds(1), [&] { return quit || next_batch > *cursor; });
          if (quit) return false;
          for (const auto& [n, b] : batches)
            if (n >= *cursor) out.push_back(b);
          *cursor = next_batch;
        }
        if (out.empty()) return sink.write(": still here\n\n", 14);
        for (const auto& b : out) {
          const std::string msg = "data: " + *b + "\n\n";
          if (!sink.write(msg.data(), msg.size())) return false;
        }
        return true;
      });
    });
    svr.Get("/camera.mjpg", [this](const httplib::Request&, httplib::Response& res) {
      auto seen = std::make_shared<std::uint64_t>(0);
      stream(res, "multipart/x-mixed-replace; boundary=colibriframe", [this, seen](std::size_t, httplib::DataSink& sink) {
        std::shared_ptr<const std::string> j;
        {
          std::unique_lock lk(m);
          cv.wait_for(lk, std::chrono::seconds(1), [&] { return quit || (jpeg && jpeg_seq > *seen); });
          if (quit) return false;
          if (!jpeg || jpeg_seq <= *seen) return true;
          j = jpeg;
          *seen = jpeg_seq;
        }
        const std::string head = "--colibriframe\r\nContent-Type: image/jpeg\r\nContent-Length: " + std::to_string(j->size()) + "\r\n\r\n";
        return sink.write(head.data(), head.size()) && sink.write(j->data(), j->size()) && sink.write("\r\n", 2);
      });
    });
    if (controls.land) {
      svr.Post("/land", [this](const httplib::Request&, httplib::Response& res) {
        controls.land();
        res.set_content("landing\n", "text/plain");
      });
    }
    if (controls.emergency) {
      svr.Post("/emergency", [this](const httplib::Request&, httplib::Response& res) {
        controls.emergency();
        res.set_content("emergency: motors cut\n", "text/plain");
      });
    }
    // Anything else, by any method, is not the page's: 404.
    const auto not_found = [](const httplib::Request&, httplib::Response& res) {
      res.status = 404;
      res.set_content("404 not found\n", "text/plain");
    };
    svr.Get(".*", not_found);
    svr.Post(".*", not_found);
    svr.Put(".*", not_found);
    svr.Delete(".*", not_found);
    svr.Patch(".*", not_found);
    svr.Options(".*", not_found);
    svr.set_error_handler([](const httplib::Request&, httplib::Response& res) {
      if (res.body.empty()) res.set_content(std::to_string(res.status) + "\n", "text/plain");
    });
  }
};

ViewServer::ViewServer(const ViewOptions& o, ViewInfo info, Feed& feed, ViewControls controls)
    : impl_(std::make_unique<Impl>(o, std::move(info), feed, std::move(controls))) {
  Impl& d = *impl_;
  if (!(o.batch_s > 0.0) || !(o.history_s > 0.0)) throw InputError("view: batch_s and history_s must be > 0");
  d.load_files();
  d.routes();
  // SO_REUSEADDR alone: cpp-httplib's default SO_REUSEPORT would let two programs share a port.
  // A send timeout too, which the connections inherit (as they do what follows): a browser that stops reading would
  // otherwise hold a blocking send, and its thread, forever.
  d.svr.set_socket_options([t = o.write_timeout_s](socket_t s) {
    int yes = 1;
    setsockopt(s, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
    timeval tv{t, 0};
    setsockopt(s, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv));
    // And a bounded send buffer: what a stuck browser is owed waits in at most this, not in the
    // 4 MB the kernel would grow it to.
    int bytes = 128 * 1024;
    setsockopt(s, SOL_SOCKET, SO_SNDBUF, &bytes, sizeof(bytes));
  });
  d.svr.set_write_timeout(o.write_timeout_s, 0);
  // Streams hold a thread each for as long as a page is open.
  d.svr.new_task_queue = [] { return new httplib::ThreadPool(16); };
  const bool bound = o.port == 0 ? (d.bound_port = d.svr.bind_to_any_port(o.host)) > 0 : d.svr.bind_to_port(o.host, o.port);
  if (!bound)
    throw InputError("--view: cannot listen on " + o.host + ":" + std::to_string(o.port) + " (the port is in use, or the address is not this machine's)");
  if (o.port != 0) d.bound_port = o.port;
  d.listener = std::thread([&d] { d.svr.listen_after_bind(); });
  // Until it listens: cpp-httplib's stop() before then is lost, and the listener would run on
  // past the destructor's join.
  for (int i = 0; i < 5000 && !d.svr.is_running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  d.pump = std::thread([&d] { d.run_pump(); });
}

ViewServer::~ViewServer() {
  Impl& d = *impl_;
  {
    std::lock_guard lk(d.m);
    d.quit = true;
  }
  d.cv.notify_all();
  d.pump.join();
  d.svr.stop();
  d.listener.join();
}

int ViewServer::port() const { return impl_->bound_port; }
std::string ViewServer::url() const { return "http://" + impl_->o.host + ":" + std::to_string(impl_->bound_port) + "/"; }

ViewStats ViewServer::stats() const {
  std::lock_guard lk(impl_->m);
  ViewStats s = impl_->st;
  s.history_bytes = impl_->history_bytes;
  return s;
}

}  // namespace colibri::view
