// The flight loop (runtime.hpp).
#include "colibri/flight/runtime.hpp"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/flight/tracking.hpp"
#include "colibri/vision/colour_table.hpp"
#include "colibri/flight/scheduling.hpp"

namespace colibri::flight {

void add_event(std::string& events, std::string_view e) {
  if (e.empty()) return;
  if (!events.empty()) events += "; ";
  events += e;
}

Vec3 cancelled_disturbance(const estimation::FilterState& s, const FilterParams& f, double h_z) {
  const double z_left = f.disturbance_z_time > 0.0 ? std::exp(-h_z / f.disturbance_z_time) : 1.0;
  return {s.x(estimation::kDistX), s.x(estimation::kDistY), z_left * s.x(estimation::kDistZ)};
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
  if (!(brake_max_s >= 0)) throw InputError("flight: brake_max_s must be >= 0 s (0: off)");
  if (!(brake_speed > 0)) throw InputError("flight: brake_speed must be > 0 m/s");
  if (!(gauge_every_s > 0)) throw InputError("flight: gauge_every_s must be > 0 s");
  if (excitation) {
    excitation->validate();
    // Under 20 s, the default holds leave 12 s excited: too few levels for a fit.
    const double least = std::max(20.0, excitation->settle_s + excitation->tail_s + 10.0);
    if (!(duration_s >= least))
      throw InputError("--duration: an identification flight needs at least " + format_fixed(least, 0) + " s, got " + format_fixed(duration_s, 1));
  }
}

LogGroups flight_log_groups() {
  LogGroups g;
  g.vis = g.est = g.ref = g.gt = g.event = g.mark = true;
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
  VisionWorker(const CameraParams& cam, const MarkerParams& mark, vision::ImageWatcher* watch)
      : cam_(cam), mark_(mark), watch_(watch), thread_([this] { run(); }) {}
  ~VisionWorker() {
    {
      std::lock_guard lk(m_);
      quit_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  void submit(double t_capture, cv::Mat bgr, const NavSample& att, double yaw, const vision::VisionOptions& o,
              const std::optional<cv::Rect>& window) {
    {
      std::lock_guard lk(m_);
      job_ = Job{t_capture, std::move(bgr), att, yaw, o, window};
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
    vision::VisionOptions o;
    std::optional<cv::Rect> window;
  };
  void run() {
    lower_priority();
    // The colour table (0.2 s to build) here, off the control path, before the first image.
    (void)vision::colour_table(mark_);
    std::unique_lock lk(m_);
    for (;;) {
      cv_.wait(lk, [&] { return quit_ || job_; });
      if (quit_) return;
      Job j = std::move(*job_);
      job_.reset();
      lk.unlock();
      Done d{j.t_capture, j.att, vision::locate_mark(j.bgr, j.att.roll, j.att.pitch, j.yaw, cam_, mark_, j.o, j.window)};
      if (watch_) watch_->image(j.t_capture, j.bgr, &d.obs);
      lk.lock();
      done_.push_back(std::move(d));
    }
  }
  const CameraParams& cam_;
  const MarkerParams& mark_;
  vision::ImageWatcher* watch_;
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
                      const DelayCompensation& dc, const Vec3& d_w) {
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
      xp = predictor.ahead(x_est, t, h[g], sent, g == 0, d_w);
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

// The gauges' stage: the estimator's queues at their largest, handed on every o.gauge_every_s.
class Gauges {
 public:
  explicit Gauges(const FlightOptions& o) : o_(o) {}
  void cycle(double t, double mission_s, const estimation::Estimator& est) {
    if (!o_.gauge) return;
    const estimation::EstimatorQueues q = est.queues();
    g_.estimator.filter_history = std::max(g_.estimator.filter_history, q.filter_history);
    g_.estimator.commands = std::max(g_.estimator.commands, q.commands);
    g_.estimator.attitudes = std::max(g_.estimator.attitudes, q.attitudes);
    if (!next_) next_ = t + o_.gauge_every_s;
    if (t < *next_) return;
    g_.t = t;
    g_.mission_s = mission_s;
    o_.gauge(g_);
    g_ = LoopGauges{};
    while (*next_ <= t) *next_ += o_.gauge_every_s;  // after a silence: the next period to come
  }

 private:
  const FlightOptions& o_;
  LoopGauges g_;
  std::optional<double> next_;  // s, link time of the next reading
};

// Per axis, whether the command saturated (not while the estimate is lost: that cycle hovers); an
// axis newly saturated is logged. Returns whether any is.
bool note_saturation(const control::ControlOutput& c, bool lost, std::array<bool, 4>& was, std::string& ev) {
  bool any = false;
  for (std::size_t a = 0; a < 4; ++a) {
    const bool sat = c.saturated[a] && !lost;
    any = any || sat;
    if (sat && !was[a]) add_event(ev, std::string("saturated u_") + kAxisNames[a]);
    was[a] = sat;
  }
  return any;
}

// The brake before landing (FlightOptions::brake_max_s): zero velocity at the height and heading
// reached, flown by the same controller, with no horizontal position to go back to (fly() keeps the
// horizontal reference on the state).
class Brake {
 public:
  Brake(const Vec4& at, double t0, double max_s) : hold_("brake", {{at, max_s}}), t0_(t0) {}
  const missions::Mission& hold() const { return hold_; }
  double since(double t) const { return t - t0_; }
  // The event that ends it at t (s), at the speed estimate (m/s); empty: it goes on.
  std::string end(double t, double speed, bool lost, const FlightOptions& o) const {
    const char* why = lost ? "brake: the estimate lost, hover" : speed < o.brake_speed ? "brake: stopped" : since(t) >= o.brake_max_s ? "brake: time up" : nullptr;
    if (!why) return {};
    return std::string(why) + " at " + format_fixed(speed, 2) + " m/s after " + format_fixed(since(t), 2) + " s";
  }

 private:
  missions::WaypointMission hold_;
  double t0_;
};

// The fixes' stage: images through the marker vision (in the loop, or on its thread off the
// control path) and the link's own fixes, into the estimator; the one to log goes with the next row.
class Fixes {
 public:
  Fixes(const Params& p, const FlightOptions& o, estimation::Estimator& est, FlightSummary& sum)
      : p_(p), o_(o), est_(est), sum_(sum) {
    if (o.vision_thread && p.camera && p.marker) worker_.emplace(*p.camera, *p.marker, o.image_watch);
  }
  // What `in` brings, with the mission's start t0 (link time; none before the first navdata).
  void take(LinkInput& in, const std::optional<double>& t0) {
    t0_ = t0;
    if (in.image && t0) {
      if (!p_.camera || !p_.marker) throw InputError(p_.source + ": images need the camera and marker sections");
      const NavSample att = est_.attitude_at(in.image->t_capture);
      const double yaw = est_.corrected_yaw(att.yaw);
      // The heading check needs a yaw to check against: the navdata yaw once its offset has
      // started (before, the offset learns from the very headings the check would judge).
      vision::VisionOptions vo = o_.vision;
      if (!est_.heading().started()) vo.max_heading_error_rad = 0.0;
      const std::optional<cv::Rect> window = tracking_window(in.image->t_capture, att, yaw);
      if (worker_) worker_->submit(in.image->t_capture, std::move(in.image->bgr), att, yaw, vo, window);
      else {
        const VisionWorker::Done d{in.image->t_capture, att,
                                   vision::locate_mark(in.image->bgr, att.roll, att.pitch, yaw, *p_.camera, *p_.marker, vo, window)};
        observed(d);
        if (o_.image_watch) o_.image_watch->image(d.t_capture, in.image->bgr, &d.obs);
      }
    }
    if (worker_)
      for (const VisionWorker::Done& d : worker_->collect()) observed(d);
    if (in.fix && t0 && !hidden(in.fix->t_capture)) fuse(*in.fix);
  }
  std::optional<VisualFix> logged;  // a fix logged with the next navdata row
  std::optional<double> logged_yaw;  // and the mark's heading in its image, when the vision gave one

 private:
  // While fixes come (the last within kTrackingFixAge_s of the capture), where the estimate puts
  // the mark in the image: its position taken back to the capture time at its velocity.
  std::optional<cv::Rect> tracking_window(double t_capture, const NavSample& att, double yaw) const {
    constexpr double kTrackingFixAge_s = 0.5;
    const auto last = est_.filter().last_fix_time();
    if (!o_.vision.track || !last || t_capture - *last > kTrackingFixAge_s) return std::nullopt;
    const estimation::FilterState& s = est_.state();
    const Vec3 p_w_b = s.x.head<3>() - s.x.segment<3>(kXDot) * (s.t - t_capture);
    return vision::predict_window(*p_.camera, *p_.marker, p_w_b, att.roll, att.pitch, yaw);
  }
  // Fixes whose images were taken while the mark is to be hidden (mission time) never reach the filter.
  bool hidden(double t_capture) const { return o_.vision_off && o_.vision_off->contains(t_capture - *t0_); }
  void fuse(const VisualFix& fix, std::optional<double> mark_yaw = std::nullopt) {
    est_.add_fix(fix);
    logged = fix;
    logged_yaw = mark_yaw;
  }
  // An observation of the mark, from the loop or from the vision thread: a fix and a heading.
  void observed(const VisionWorker::Done& d) {
    ++sum_.images;
    if (d.obs.window) ++sum_.windowed;
    if (d.obs.ok && !hidden(d.t_capture)) {
      est_.add_mark_heading(d.t_capture, d.att.yaw, d.obs.yaw_from_mark);
      fuse({d.t_capture, d.obs.p_w_b(0), d.obs.p_w_b(1)}, d.obs.yaw_from_mark);
    } else if (!d.obs.ok) {
      ++sum_.bad_observations;
    }
  }
  const Params& p_;
  const FlightOptions& o_;
  estimation::Estimator& est_;
  FlightSummary& sum_;
  std::optional<double> t0_;
  std::optional<VisionWorker> worker_;
};

// The excitation on top of the controller's command, within its limits (a limit reached counts as
// saturated, as the controller's own does).
void add_excitation(control::ControlOutput& c, const Vec4& e_u, const Vec4& u_max) {
  for (int a = 0; a < 4; ++a) {
    const double u = c.u(a) + e_u(a);
    c.saturated[static_cast<std::size_t>(a)] = c.saturated[static_cast<std::size_t>(a)] || std::abs(u) > u_max(a);
    c.u(a) = std::clamp(u, -u_max(a), u_max(a));
  }
}

// Each channel's sign changes from the last command sent to this one.
void count_sign_changes(const Vec4& u, const Vec4& last_u, std::array<std::uint64_t, 4>& counts) {
  for (std::size_t a = 0; a < 4; ++a)
    if (u(static_cast<int>(a)) * last_u(static_cast<int>(a)) < 0.0) ++counts[a];
}

// The stages' figures at the end of the flight.
void summarize(FlightSummary& sum, const Safety& safety, const TrackingScore& score, const EstimateScore& consistency,
               const estimation::Estimator& est, const Excitation* excite) {
  sum.nees = consistency.nees();
  sum.nees_per_state = consistency.per_state();
  sum.safety_hovers = safety.hovers();
  sum.tracking_rmse = score.rmse();
  sum.tracking_max = score.max();
  sum.scored_cycles = score.cycles();
  sum.scored_saturated = score.saturated();
  sum.filter = est.filter().stats();
  sum.heading_offset = est.heading_offset();
  if (excite) {
    sum.excited_s = excite->excited_s();
    sum.excitation_amplitude = excite->amplitude();
    sum.excitation_guarded = excite->guarded();
  }
}

}  // namespace

FlightSummary fly(Link& link, const missions::Mission& m, const Params& p, const FlightOptions& o, LogWriter* log) {
  o.validate();
  const ModelParams& model = require_section(p.model, p, "model", "the flight runtime");
  const FilterParams& fp = require_section(p.filter, p, "filter", "the flight runtime");
  const ControllerParams& cp0 = require_section(p.controller, p, "controller", "the flight runtime");
  const ControllerParams cp = o.excitation ? hold_gains(cp0, o.excitation->hold_gain) : cp0;
  std::optional<Excitation> excite;
  if (o.excitation) {
    ExcitationOptions eo = *o.excitation;
    if (!eo.yaw_field_rad) eo.yaw_field_rad = mark_yaw_field(p, m.at(0.0).x);
    excite.emplace(eo, o.duration_s);
  }
  estimation::Estimator est(fp, o.estimator, model);
  Safety safety(o.safety);
  TrackingScore score;
  EstimateScore consistency;
  const control::DelayPredictor predictor(model, 0.01);
  FlightSummary sum;
  std::optional<double> t0;
  std::array<bool, 4> was_saturated{};
  LinkInput in;
  Fixes fixes(p, o, est, sum);
  std::string events;  // the link's and the brake's, logged with the next row
  bool ended = false;  // by the link, not by the mission or the safety
  std::optional<Brake> brake;
  Vec4 last_u = Vec4::Zero();
  Gauges gauges(o);
  for (;;) {
    if (!link.receive(in)) {
      ended = true;
      break;
    }
    add_event(events, in.event);
    // An event without navdata (the link gone silent): logged now, not with a row that may never come.
    if (!in.nav && !in.event.empty() && (log || o.watch)) {
      if (log) log->write_event(in.t, events);
      if (o.watch) o.watch->event(in.t, events);
      events.clear();
    }
    fixes.take(in, t0);
    if (!in.nav) continue;  // a fix alone: fused, the next navdata sample runs the cycle
    const NavSample& nav = *in.nav;
    if (!t0) {
      t0 = nav.t;
      est.start(nav, m.at(0.0).x.head<2>());  // the take-off spot: where the mission starts
    }
    const double tm = nav.t - *t0;
    est.add_navdata(nav);
    const Vec8 x = est.state().eq5();
    const missions::Mission& flown = brake ? brake->hold() : m;
    const double tf = brake ? brake->since(nav.t) : tm;  // s, on the flown mission's clock
    const control::Reference ref = flown.at(tf);
    const double h_z = o.delay_compensation.z ? model.delay_s(2) : 0.0;
    const Vec3 d_w = o.cancel_disturbance ? cancelled_disturbance(est.state(), fp, h_z) : Vec3::Zero();
    Target tgt = control_target(x, nav.t, tf, ref, flown, model, predictor, est.commands(), o.delay_compensation, d_w);
    if (brake) tgt.ref.x.head<2>() = tgt.x.head<2>();
    control::ControlOutput c = control::inverse_dynamics(tgt.x, tgt.ref, cp, model.K, d_w);
    const double since_fix = nav.t - std::max(*t0, est.filter().last_fix_time().value_or(*t0));
    const SafetyVerdict v = safety.check(nav.t, x, est.filter().position_std(), since_fix);
    // Braking, the box's end is already under way: only a lost estimate hovers instead.
    const bool hover = brake ? v.lost : v.hover;
    if (hover) c.u.setZero();
    std::string ev = v.event;
    if (!brake) add_event(ev, v.end);
    add_event(ev, events);
    events.clear();
    if (excite && !brake) {
      const Excitation::Step e = excite->at(tm, x, ref.x, hover, since_fix);
      add_event(ev, e.event);
      add_excitation(c, e.u, cp.u_max);
    }
    const bool any = note_saturation(c, v.lost, was_saturated, ev);
    if (any) ++sum.saturated;
    count_sign_changes(c.u, last_u, sum.sign_changes);
    last_u = c.u;
    link.send(nav.t, c.u, hover);
    est.sent(nav.t, c.u);
    ++sum.cycles;
    gauges.cycle(nav.t, tm, est);
    if (!brake) sum.flown_s = tm;
    sum.last_position_w = x.head<2>();
    const double speed = x.segment<2>(kXDot).norm();  // m/s, horizontal, estimated
    const std::string braked = brake ? brake->end(nav.t, speed, v.lost, o) : std::string();
    if (brake) sum.brake_s = brake->since(nav.t);
    add_event(ev, braked);
    // Brake rows carry no reference: the mission's figures are the mission's (report::mission_rows).
    if (o.watch)
      o.watch->status({nav.t, tm, est.filter().position_std(), since_fix, hover, in.link ? in.link->battery_percent : -1});
    if (log || o.watch) {
      const LogRow row = log_row({nav, c.u, x, brake ? nullptr : &ref.x, fixes.logged, fixes.logged_yaw, in.truth, ev, in.link});
      if (log) log->write(row);
      if (o.watch) o.watch->row(row);
    }
    if (fixes.logged) ++sum.fixes_logged;
    fixes.logged.reset();
    fixes.logged_yaw.reset();
    if (brake) {
      if (!braked.empty()) break;
      continue;
    }
    if (in.truth && tm >= o.score_after_s) {
      score.add(ref.x, *in.truth, any);
      consistency.add(nav.t, est.state(), *in.truth);
    }
    if (!v.end.empty()) {
      sum.end_reason = v.end;
      sum.end_cause = v.end_box ? EndCause::kBox : EndCause::kEstimateLost;
    }
    if (v.end.empty() && tm < o.duration_s) continue;
    // The mission's end, or the box's: brake first when the estimate can be trusted to.
    if (v.lost || !(o.brake_max_s > 0.0) || speed < o.brake_speed) break;
    Vec4 at = x.head<4>();
    if (v.end.empty()) at(2) = ref.x(2);  // the mission's last height
    brake.emplace(at, nav.t, o.brake_max_s);
    events = "brake: from " + format_fixed(speed, 2) + " m/s, before landing";
  }
  if (ended) {
    const FlightEnd e = link.end();
    sum.end_cause = e.cause;
    sum.end_reason = e.reason;
    add_event(events, in.event);
    add_event(events, "end: " + e.reason);
    if (log && log->last_t()) log->write_event(in.t, events);
    if (o.watch) o.watch->event(in.t, events);
  }
  summarize(sum, safety, score, consistency, est, excite ? &*excite : nullptr);
  return sum;
}

}  // namespace colibri::flight
