// The simulator as a flight backend (simulate.hpp).
#include "colibri/simflight/simulate.hpp"

#include <algorithm>
#include <thread>
#include <utility>

namespace colibri::simflight {

SimLink::SimLink(sim::Simulator& sim, double end_s, bool realtime) : sim_(sim), end_s_(end_s), realtime_(realtime) {}

sim::SimOutput SimLink::step(const Vec4& u, bool hover) {
  sim::SimOutput o = sim_.step(u, hover);
  if (box_) {
    const Vec3 p = sim_.truth().s.head<3>();
    Vec3 out = (box_->min - p).cwiseMax(p - box_->max).cwiseMax(Vec3::Zero());
    if (landing_) out(2) = std::max(0.0, p(2) - box_->max(2));  // a landing goes under the floor of the box
    outside_m_ = std::max(outside_m_, out.maxCoeff());
  }
  return o;
}

bool SimLink::receive(flight::LinkInput& in) {
  while (sim_.time() < end_s_ - 1e-9) {
    sim::SimOutput o = step(u_, hover_);
    if (!o.nav && !o.fix && !o.frame) continue;
    in = flight::LinkInput{};
    in.t = o.t;
    in.nav = o.nav;
    in.fix = o.fix;
    if (o.frame) in.image = flight::LinkInput::Image{o.frame->t_capture, std::move(o.frame->bgr)};
    in.truth = sim_.truth();
    pace(o.t);
    return true;
  }
  in = flight::LinkInput{};
  in.t = sim_.time();
  return false;
}

void SimLink::pace(double t) {
  if (!realtime_) return;
  const auto at = [](double s) { return std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(s)); };
  if (!wall0_) wall0_ = std::chrono::steady_clock::now() - at(t);
  std::this_thread::sleep_until(*wall0_ + at(t));
}

void SimLink::send(double /*t*/, const Vec4& u, bool hover) {
  u_ = u;
  hover_ = hover;
}

bool SimLink::land(double timeout_s, const std::function<void(const NavSample&, const TruthState&)>& sample) {
  const double until = sim_.time() + timeout_s;
  landing_ = true;
  while (sim_.time() < until - 1e-9) {
    const sim::SimOutput o = step(Vec4(0.0, 0.0, sim::kLandingDescent, 0.0), true);
    if (o.nav) pace(o.t);
    const TruthState truth = sim_.truth();
    if (o.nav && sample) sample(*o.nav, truth);
    if (truth.s(kZ) <= sim::kTouchdownHeight) return true;
  }
  return false;
}

flight::FlightSummary simulate_mission(const Params& p, const missions::Mission& m, const SimulateOptions& so,
                                       const flight::FlightOptions& o, LogWriter* log, SimLanding* landing) {
  o.validate();
  sim::SimParams sp = sim::sim_params(p, "simulate");
  sp.pushes = missions::push_schedule(m, sp.pushes);
  Params plant_p = p;  // what the plant flies; the runtime below flies p
  if (!so.model_error.nominal()) {
    if (p.model) plant_p.model = sim::with_model_error(*p.model, so.model_error);
    sp.ardrone = sim::with_model_error(sp.ardrone, so.model_error);
  }
  sim::SimOptions opt;
  opt.plant = sim::parse_plant(so.plant);
  opt.seed = so.seed;
  opt.wind = so.wind;
  opt.render = so.render;
  opt.geometric_fixes = !so.render;
  opt.record_noise = so.record_noise;
  opt.replay_noise = so.replay_noise;
  sim::Simulator simulator(plant_p, sp, opt);
  TruthState s0;
  s0.s.head<4>() = m.at(0.0).x;
  simulator.reset(s0);
  // A little past the mission's end and its brake: the loop stops itself before.
  SimLink link(simulator, o.duration_s + o.brake_max_s + 1.0, so.realtime);
  if (o.safety.box) link.watch(*o.safety.box);
  const flight::FlightSummary sum = flight::fly(link, m, p, o, log);
  if (!landing || sum.end_cause == flight::EndCause::kLinkEnded) return sum;
  *landing = SimLanding{};
  landing->start_w = simulator.truth().s.head<2>();
  const double t_land = simulator.time();
  bool first = true;
  landing->landed = link.land(10.0, [&](const NavSample& nav, const TruthState& truth) {
    if (!log && !o.watch) return;
    LogRow r;
    r.t = nav.t;
    r.nav = nav;
    r.has_u = false;  // the firmware's own descent, not a command
    r.has_gt = true;
    r.gt = truth.s;
    r.event = truth.s(kZ) <= sim::kTouchdownHeight ? "landed" : first ? "landing" : "";
    first = false;
    if (log && (!log->last_t() || r.t > *log->last_t())) log->write(r);
    if (o.watch) o.watch->row(r);
  });
  landing->duration_s = simulator.time() - t_land;
  landing->touchdown_w = simulator.truth().s.head<2>();
  landing->outside_box_m = link.outside_box_m();
  return sum;
}

}  // namespace colibri::simflight
