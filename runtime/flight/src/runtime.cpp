// The flight loop (runtime.hpp).
#include "colibri/flight/runtime.hpp"

#include <algorithm>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "colibri/core/error.hpp"
#include "colibri/flight/tracking.hpp"
#include "colibri/flight/scheduling.hpp"

namespace colibri::flight {

void add_event(std::string& events, std::string_view e) {
  if (e.empty()) return;
  if (!events.empty()) events += "; ";
  events += e;
}

DelayCompensation parse_delay_compensation(const std::string& s) {
  if (s == "none") return {.horizontal = false, .z = false, .yaw = false};
  if (s == "vertical") return {.horizontal = false, .z = true, .yaw = true};
  if (s == "all") return {.horizontal = true, .z = true, .yaw = true};
  throw InputError("--delay-compensation: unknown value \"" + s + "\" (expected none, vertical or all)");
}

void FlightOptions::validate() const {
  estimator.validate();
  vision.validate();
  safety.validate();
  if (!(duration_s > 0)) throw InputError("flight: duration must be > 0 s, got " + std::to_string(duration_s));
  if (vision_off && !(vision_off->from_s <= vision_off->to_s)) throw InputError("flight: the vision's hidden window ends before it begins");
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
                      const ModelParams& model, const control::DelayPredictor& predictor, const CommandHistory& sent,
                      const DelayCompensation& dc) {
  const bool compensate[3] = {dc.horizontal, dc.z, dc.yaw};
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
  estimation::Estimator est(fp, o.estimator, model);
  Safety safety(o.safety);
  TrackingScore score;
  const control::DelayPredictor predictor(model, 0.01);
  FlightSummary sum;
  std::optional<double> t0;
  std::array<bool, 4> was_saturated{};
  LinkInput in;
  std::optional<VisualFix> logged_fix;  // a fix logged with the next navdata row
  const CameraParams* cam = p.camera ? &*p.camera : nullptr;
  const MarkerParams* mark = p.marker ? &*p.marker : nullptr;
  // Fixes whose images were taken while the mark is to be hidden (mission time) never reach the filter.
  auto hidden = [&](double t_capture) { return o.vision_off && o.vision_off->contains(t_capture - *t0); };
  std::string link_events;  // the link's events, logged with the next row
  // A visual fix, from an image or from the link: fused, and logged with the next row.
  auto fuse = [&](const VisualFix& fix) {
    est.add_fix(fix);
    logged_fix = fix;
  };
  // An observation of the mark, from the loop or from the vision thread: a fix and a heading.
  auto observed = [&](const VisionWorker::Done& d) {
    ++sum.images;
    if (d.obs.ok && !hidden(d.t_capture)) {
      est.add_mark_heading(d.t_capture, d.att.yaw, d.obs.yaw_from_mark);
      fuse({d.t_capture, d.obs.p_w_b(0), d.obs.p_w_b(1)});
    } else if (!d.obs.ok) {
      ++sum.bad_observations;
    }
  };
  std::optional<VisionWorker> worker;
  if (o.vision_thread && cam && mark) worker.emplace(*cam, *mark, o.vision);
  bool ended = false;  // by the link, not by the mission or the safety
  for (;;) {
    if (!link.receive(in)) {
      ended = true;
      break;
    }
    // An event without navdata (the link gone silent): logged now, not with a row that may never come.
    if (!in.nav && !in.event.empty() && log) {
      add_event(link_events, in.event);
      log->write_event(in.t, link_events);
      link_events.clear();
    } else {
      add_event(link_events, in.event);
    }
    if (in.image && t0) {
      if (!cam || !mark) throw InputError(p.source + ": images need the camera and marker sections");
      const NavSample att = est.attitude_at(in.image->t_capture);
      const double yaw = est.corrected_yaw(att.yaw);
      if (worker) worker->submit(in.image->t_capture, std::move(in.image->bgr), att, yaw);
      else observed({in.image->t_capture, att, vision::locate_mark(in.image->bgr, att.roll, att.pitch, yaw, *cam, *mark, o.vision)});
    }
    if (worker)
      for (const VisionWorker::Done& d : worker->collect()) observed(d);
    if (in.fix && t0 && !hidden(in.fix->t_capture)) fuse(*in.fix);
    if (!in.nav) continue;  // a fix alone: fused, the next navdata sample runs the cycle
    const NavSample& nav = *in.nav;
    if (!t0) {
      t0 = nav.t;
      est.start(nav, m.at(0.0).x.head<2>());  // the take-off spot: where the mission starts
    }
    const double tm = nav.t - *t0;
    est.add_navdata(nav);
    const Vec8& x = est.state().x;
    const control::Reference ref = m.at(tm);
    const Target tgt = control_target(x, nav.t, tm, ref, m, model, predictor, est.commands(), o.delay_compensation);
    control::ControlOutput c = control::inverse_dynamics(tgt.x, tgt.ref, cp, model.K);
    const double since_fix = nav.t - std::max(*t0, est.filter().last_fix_time().value_or(*t0));
    const SafetyVerdict v = safety.check(nav.t, x, est.filter().position_std(), since_fix);
    if (v.hover) c.u.setZero();
    std::string ev = v.event;
    add_event(ev, v.end);
    add_event(ev, link_events);
    link_events.clear();
    bool any = false;
    for (int a = 0; a < 4; ++a) {
      const bool sat = c.saturated[static_cast<std::size_t>(a)] && !v.lost;
      any = any || sat;
      if (sat && !was_saturated[static_cast<std::size_t>(a)]) add_event(ev, std::string("saturated u_") + kAxisNames[a]);
      was_saturated[static_cast<std::size_t>(a)] = sat;
    }
    if (any) ++sum.saturated;
    link.send(nav.t, c.u);
    est.sent(nav.t, c.u);
    ++sum.cycles;
    sum.flown_s = tm;
    if (log) log->write(log_row({nav, c.u, x, ref.x, logged_fix, in.truth, ev, in.link}));
    if (logged_fix) ++sum.fixes_logged;
    logged_fix.reset();
    if (in.truth && tm >= o.score_after_s) score.add(ref.x, *in.truth, any);
    if (!v.end.empty()) {
      sum.end_reason = v.end;
      sum.end_cause = v.end_box ? EndCause::kBox : EndCause::kEstimateLost;
      break;
    }
    if (tm >= o.duration_s) break;
  }
  if (ended) {
    const FlightEnd e = link.end();
    sum.end_cause = e.cause;
    sum.end_reason = e.reason;
    add_event(link_events, in.event);
    add_event(link_events, "end: " + e.reason);
    if (log && log->last_t()) log->write_event(in.t, link_events);
  }
  sum.safety_hovers = safety.hovers();
  sum.tracking_rmse = score.rmse();
  sum.tracking_max = score.max();
  sum.scored_cycles = score.cycles();
  sum.scored_saturated = score.saturated();
  sum.filter = est.filter().stats();
  sum.heading_offset = est.heading().offset();
  return sum;
}

}  // namespace colibri::flight
