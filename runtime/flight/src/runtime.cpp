// The flight loop (runtime.hpp).
#include "colibri/flight/runtime.hpp"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <sstream>
#include <thread>

#include "colibri/core/angles.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/estimation/heading_bias.hpp"
#include "colibri/flight/scheduling.hpp"

namespace colibri::flight {

void add_event(std::string& events, std::string_view e) {
  if (e.empty()) return;
  if (!events.empty()) events += "; ";
  events += e;
}

void FlightOptions::validate() const {
  filter.validate();
  vision.validate();
  if (!(max_position_std > 0)) throw InputError("flight: max_position_std must be > 0 m");
  if (!(duration_s > 0)) throw InputError("flight: duration must be > 0 s, got " + std::to_string(duration_s));
  if (!(land_after_hover_s > 0)) throw InputError("flight: land_after_hover_s must be > 0 s");
}

LogGroups flight_log_groups() {
  LogGroups g;
  g.vis = g.est = g.ref = g.gt = g.event = true;
  return g;
}

namespace {

// The marker vision on its own thread: the newest image waits (an older one still waiting is
// dropped: a late fix is worth less than a fresh one), observations are collected by the loop.
class VisionWorker {
 public:
  struct Done {
    double t_capture;
    NavSample att;
    vision::MarkObservation obs;
  };
  VisionWorker(const CameraParams& cam, const MarkerParams& mark, const vision::VisionOptions& o)
      : cam_(cam), mark_(mark), o_(o), thread_([this] { run(); }) {}
  ~VisionWorker() {
    {
      std::lock_guard lk(m_);
      quit_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  void submit(double t_capture, cv::Mat bgr, const NavSample& att, double yaw) {
    {
      std::lock_guard lk(m_);
      job_ = Job{t_capture, std::move(bgr), att, yaw};
    }
    cv_.notify_all();
  }
  std::vector<Done> collect() {
    std::lock_guard lk(m_);
    std::vector<Done> out;
    out.swap(done_);
    return out;
  }

 private:
  struct Job {
    double t_capture;
    cv::Mat bgr;
    NavSample att;
    double yaw;
  };
  void run() {
    lower_priority();
    std::unique_lock lk(m_);
    for (;;) {
      cv_.wait(lk, [&] { return quit_ || job_; });
      if (quit_) return;
      Job j = std::move(*job_);
      job_.reset();
      lk.unlock();
      Done d{j.t_capture, j.att, vision::locate_mark(j.bgr, j.att.roll, j.att.pitch, j.yaw, cam_, mark_, o_)};
      lk.lock();
      done_.push_back(std::move(d));
    }
  }
  const CameraParams& cam_;
  const MarkerParams& mark_;
  vision::VisionOptions o_;
  std::mutex m_;
  std::condition_variable cv_;
  std::optional<Job> job_;
  std::vector<Done> done_;
  bool quit_ = false;
  std::thread thread_;
};

// The state the law acts on: with delay compensation, each axis group's part of the state
// predicted over that group's delay (horizontal pair, z, yaw), and the reference there.
struct Target {
  Vec8 x;
  control::Reference ref;
};

Target control_target(const Vec8& x_est, double t, double t_mission, const control::Reference& now, const missions::Mission& m,
                      const ModelParams& model, const control::DelayPredictor& predictor, const control::CommandHistory& sent,
                      const std::array<bool, 3>& compensate) {
  Target out;
  out.x = x_est;
  const double h[3] = {std::max(model.delay_s(0), model.delay_s(1)), model.delay_s(2), model.delay_s(3)};
  const int axes[3][2] = {{0, 1}, {2, 2}, {3, 3}};
  // Groups with the same delay (z and yaw, usually) share one prediction and one reference; the
  // horizontal group's comes first and predicts every state, the others only z and yaw.
  double h_done = -1.0;
  Vec8 xp = x_est;
  control::Reference r = now;
  for (std::size_t g = 0; g < 3; ++g) {
    const bool on = compensate[g] && h[g] > 0.0;
    if (!on) {
      xp = x_est;
      r = now;
      h_done = -1.0;
    } else if (h[g] != h_done) {
      xp = predictor.ahead(x_est, t, h[g], sent, g == 0);
      r = m.at(t_mission + h[g]);
      h_done = h[g];
    }
    for (int a : axes[g]) {
      out.x(a) = xp(a);
      out.x(a + 4) = xp(a + 4);
      out.ref.x(a) = r.x(a);
      out.ref.xd(a) = r.xd(a);
      out.ref.xdd(a) = r.xdd(a);
    }
  }
  return out;
}

}  // namespace

FlightSummary fly(Link& link, const missions::Mission& m, const Params& p, const FlightOptions& o, LogWriter* log) {
  o.validate();
  const ModelParams& model = require_section(p.model, p, "model", "the flight runtime");
  const FilterParams& fp = require_section(p.filter, p, "filter", "the flight runtime");
  const ControllerParams& cp = require_section(p.controller, p, "controller", "the flight runtime");
  estimation::KalmanFilter filter(fp, o.filter, model);
  estimation::HeadingBias heading(fp);
  control::CommandHistory sent;
  const control::DelayPredictor predictor(model, 0.01);
  FlightSummary sum;
  std::optional<double> t0;
  std::array<bool, 4> was_saturated{};
  LinkInput in;
  std::optional<VisualFix> logged_fix;  // a fix logged with the next navdata row
  std::deque<NavSample> recent_nav;     // the attitude at each image's capture time
  const CameraParams* cam = p.camera ? &*p.camera : nullptr;
  const MarkerParams* mark = p.marker ? &*p.marker : nullptr;
  // Fixes whose images were taken while the mark is to be hidden (mission time) never reach the filter.
  auto hidden = [&](double t_capture) {
    const double tc = t_capture - *t0;
    return tc >= o.vision_off_from_s && tc < o.vision_off_to_s;
  };
  Vec4 sq_error = Vec4::Zero();  // sums of squared tracking errors, for the summary's RMSE
  std::string link_events;       // the link's events, logged with the next row
  double hover_since = -1.0;     // s, when the safety's hover began
  const bool boxed = (o.box_min.array() <= o.box_max.array()).all();
  bool completed = false;
  // A visual fix, from an image or from the link: fused, and logged with the next row.
  auto fuse = [&](const VisualFix& fix) {
    filter.add_fix(fix);
    logged_fix = fix;
  };
  // An observation of the mark, from the loop or from the vision thread: a fix and a heading.
  auto observed = [&](const VisionWorker::Done& d) {
    ++sum.images;
    if (d.obs.ok && !hidden(d.t_capture)) {
      if (o.filter.heading_bias) heading.add(d.t_capture, d.att.yaw, d.obs.yaw_from_mark);
      fuse({d.t_capture, d.obs.p_w_b(0), d.obs.p_w_b(1)});
    } else if (!d.obs.ok) {
      ++sum.bad_observations;
    }
  };
  std::optional<VisionWorker> worker;
  if (o.vision_thread && cam && mark) worker.emplace(*cam, *mark, o.vision);
  while (link.receive(in)) {
    add_event(link_events, in.event);
    if (in.image && t0) {
      if (!cam || !mark) throw InputError(p.source + ": images need the camera and marker sections");
      NavSample att = recent_nav.empty() ? NavSample{} : recent_nav.back();
      for (auto it = recent_nav.rbegin(); it != recent_nav.rend(); ++it)
        if (it->t <= in.image->t_capture) {
          att = *it;
          break;
        }
      const double yaw = o.filter.heading_bias ? heading.corrected(att.yaw) : att.yaw;
      if (worker) worker->submit(in.image->t_capture, std::move(in.image->bgr), att, yaw);
      else observed({in.image->t_capture, att, vision::locate_mark(in.image->bgr, att.roll, att.pitch, yaw, *cam, *mark, o.vision)});
    }
    if (worker)
      for (const VisionWorker::Done& d : worker->collect()) observed(d);
    if (in.fix && t0 && !hidden(in.fix->t_capture)) fuse(*in.fix);
    if (!in.nav) continue;  // a fix alone: fused, the next navdata sample runs the cycle
    const NavSample& nav = *in.nav;
    recent_nav.push_back(nav);
    while (recent_nav.size() > 1 && nav.t - recent_nav.front().t > 1.0) recent_nav.pop_front();
    if (!t0) {
      t0 = nav.t;
      // Start where the mission starts (the take-off spot), heading and height as reported.
      const control::Reference r0 = m.at(0.0);
      Vec8 x0 = Vec8::Zero();
      x0 << r0.x(0), r0.x(1), nav.z, nav.yaw, 0, 0, 0, 0;  // no mark heading yet: navdata's yaw
      x0.segment<2>(kXDot) = rotate_yaw(nav.yaw, Vec2(nav.vx_b, nav.vy_b));
      filter.reset(nav.t, x0, estimation::start_std());
    }
    const double tm = nav.t - *t0;
    NavSample nav_c = nav;
    if (o.filter.heading_bias) nav_c.yaw = heading.corrected(nav.yaw);
    filter.add_navdata(nav_c, sent.delayed(nav.t, model.delay_s));
    const Vec8& x = filter.state().x;
    const control::Reference ref = m.at(tm);
    const Target tgt = control_target(x, nav.t, tm, ref, m, model, predictor, sent, o.delay_compensation);
    control::ControlOutput c = control::inverse_dynamics(tgt.x, tgt.ref, cp, model.K);
    std::string ev;
    // In-loop safety: a broken or lost estimate hovers (all zeros) until it recovers.
    const bool unsafe = !x.allFinite() || !(filter.position_std() <= o.max_position_std);
    const bool hovering = hover_since >= 0.0;  // since an earlier cycle
    if (unsafe) {
      c.u.setZero();
      ++sum.safety_hovers;
      if (!hovering) add_event(ev, "hover: " + (x.allFinite() ? "position std " + std::to_string(filter.position_std()) + " m above limit" : std::string("non-finite estimate")));
    } else if (hovering) {
      add_event(ev, "resume: estimate recovered");
    }
    if (unsafe && !hovering) hover_since = nav.t;
    if (!unsafe) hover_since = -1.0;
    std::string end;
    if (unsafe && nav.t - hover_since >= o.land_after_hover_s)
      end = "hovered " + format_fixed(o.land_after_hover_s, 1) + " s on a lost estimate: land";
    if (boxed && x.allFinite() && ((x.head<3>().array() < o.box_min.array()).any() || (x.head<3>().array() > o.box_max.array()).any())) {
      c.u.setZero();
      end = "outside the box at (" + format_fixed(x(0), 2) + ", " + format_fixed(x(1), 2) + ", " + format_fixed(x(2), 2) + ") m: hover, land";
    }
    add_event(ev, end);
    add_event(ev, link_events);
    link_events.clear();
    bool any = false;
    for (int a = 0; a < 4; ++a) {
      const bool s = c.saturated[static_cast<std::size_t>(a)] && !unsafe;
      any = any || s;
      if (s && !was_saturated[static_cast<std::size_t>(a)]) add_event(ev, std::string("saturated u_") + kAxisNames[a]);
      was_saturated[static_cast<std::size_t>(a)] = s;
    }
    if (any) ++sum.saturated;
    link.send(nav.t, c.u);
    sent.push(nav.t, c.u);
    sent.trim(nav.t, 1.5);
    ++sum.cycles;
    if (log) {
      LogRow row;
      if (logged_fix) {
        row.has_vis = true;
        row.vis = *logged_fix;
        logged_fix.reset();
      }
      row.t = nav.t;
      row.u = c.u;
      row.nav = nav;
      row.has_est = true;
      row.est = x;
      row.has_ref = true;
      row.ref = ref.x;
      if (in.truth) {
        row.has_gt = true;
        row.gt = in.truth->s;
      }
      row.event = ev;
      log->write(row);
    }
    if (in.truth && tm >= o.score_after_s) {
      Vec4 e = ref.x - in.truth->s.head<4>();
      e(3) = wrap_angle(e(3));
      sq_error += e.cwiseAbs2();
      sum.tracking_max = sum.tracking_max.cwiseMax(e.cwiseAbs());
      ++sum.scored_cycles;
      if (any) ++sum.scored_saturated;
    }
    if (!end.empty()) {
      sum.end_reason = end;
      break;
    }
    if (tm >= o.duration_s) {
      completed = true;
      break;
    }
  }
  if (!completed && sum.end_reason.empty()) sum.end_reason = "the link ended";
  if (sum.scored_cycles) sum.tracking_rmse = (sq_error / static_cast<double>(sum.scored_cycles)).cwiseSqrt();
  sum.filter = filter.stats();
  sum.heading_offset = heading.offset();
  return sum;
}

}  // namespace colibri::flight
