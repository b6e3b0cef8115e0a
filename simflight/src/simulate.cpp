// The simulator as a flight backend (simulate.hpp).
#include "colibri/simflight/simulate.hpp"

#include <utility>

namespace colibri::simflight {

SimLink::SimLink(sim::Simulator& sim, double end_s) : sim_(sim), end_s_(end_s) {}

bool SimLink::receive(flight::LinkInput& in) {
  while (sim_.time() < end_s_ - 1e-9) {
    sim::SimOutput o = sim_.step(u_);
    if (!o.nav && !o.fix && !o.frame) continue;
    in = flight::LinkInput{};
    in.t = o.t;
    in.nav = o.nav;
    in.fix = o.fix;
    if (o.frame) in.image = flight::LinkInput::Image{o.frame->t_capture, std::move(o.frame->bgr)};
    in.truth = sim_.truth();
    return true;
  }
  in = flight::LinkInput{};
  in.t = sim_.time();
  return false;
}

void SimLink::send(double /*t*/, const Vec4& u) { u_ = u; }

flight::FlightSummary simulate_mission(const Params& p, const missions::Mission& m, const SimulateOptions& so,
                                       const flight::FlightOptions& o, LogWriter* log) {
  o.validate();
  Params q = p;
  require_section(q.sim, q, "sim", "simulate");
  q.sim->pushes = missions::push_schedule(m, q.sim->pushes);
  sim::SimOptions opt;
  opt.plant = sim::parse_plant(so.plant);
  opt.seed = so.seed;
  opt.wind = so.wind;
  opt.render = so.render;
  opt.geometric_fixes = !so.render;
  opt.record_noise = so.record_noise;
  opt.replay_noise = so.replay_noise;
  sim::Simulator simulator(q, opt);
  TruthState s0;
  s0.s.head<4>() = m.at(0.0).x;
  simulator.reset(s0);
  // A little past the mission's end: the loop stops itself at o.duration_s of navdata time.
  SimLink link(simulator, o.duration_s + 1.0);
  return flight::fly(link, m, q, o, log);
}

}  // namespace colibri::simflight
