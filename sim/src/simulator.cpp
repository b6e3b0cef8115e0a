// One clock for the plant, the sensors, the wind, the pushes and the camera.
#include "colibri/sim/simulator.hpp"

#include <stdexcept>
#include <string>

#include "colibri/core/error.hpp"

namespace colibri::sim {
namespace {
// The options, checked: a replay needs a complete recording of the same seed. A recording is
// stamped with the seed it is made with.
const SimOptions& checked(const SimOptions& o) {
  if (o.replay_noise && (!o.replay_noise->complete || o.replay_noise->seed != o.seed))
    throw std::logic_error("simulator: the noise to replay is not a complete recording of seed " + std::to_string(o.seed));
  if (o.record_noise && o.replay_noise) throw std::logic_error("simulator: noise both recorded and replayed");
  if (o.record_noise) o.record_noise->seed = o.seed;
  return o;
}
}  // namespace

Rng Simulator::rng(Source source) const {
  const std::uint64_t seed = derive_seed(opt_.seed, source);
  const auto i = static_cast<std::size_t>(source);
  if (opt_.record_noise) return Rng::recording(seed, &opt_.record_noise->by_source.at(i));
  if (opt_.replay_noise) return Rng::replaying(seed, &opt_.replay_noise->by_source.at(i));
  return Rng(seed);
}

Simulator::Simulator(const Params& p, const SimOptions& o) : Simulator(p, sim_params(p, "the simulator"), o) {}

Simulator::Simulator(const Params& p, const SimParams& s, const SimOptions& o)
    : sim_(s),
      opt_(checked(o)),
      dt_(s.step),
      plant_(make_plant(o.plant, p, s, dt_)),
      nav_(s.navdata, rng(Source::kNavdataNoise), rng(Source::kNavdataLoss)),
      wind_(s.wind, rng(Source::kWind), o.wind),
      loop_(s.disturbance, dt_, rng(Source::kAir), o.wind && o.plant == PlantKind::kArdrone),
      fix_model_(require_section(p.camera, p, "camera", "the simulator"),
                 require_section(p.marker, p, "marker", "the simulator"), s.camera,
                 rng(Source::kCameraFix)) {
  if (1.0 / s.camera.rate < dt_)
    throw InputError(p.source + ": sim.camera.rate: the camera cannot be faster than the physics step");
  if (1.0 / s.navdata.rate < dt_ * (1.0 - 1e-9))
    throw InputError(p.source + ": sim.navdata.rate: navdata cannot be faster than the physics step");
  if (o.render) renderer_.emplace(*p.camera, *p.marker, s.camera, derive_seed(o.seed, Source::kCameraImage));
}

SimOutput Simulator::reset(const TruthState& s0) {
  plant_->reset(s0);
  k_ = 0;
  next_capture_ = 0.0;
  next_push_ = 0;
  fix_queue_.clear();
  frame_queue_.clear();
  wind_now_ = wind_.current() + wind_.steps_at(0.0);
  return sense();
}

SimOutput Simulator::step(const Vec4& u, bool hover) {
  plant_->step(u, Hover{hover, nav_.velocity_bias()}, wind_now_, LoopRates{loop_.vz(), loop_.yaw_rate()});
  ++k_;
  wind_now_ = wind_.advance(dt_) + wind_.steps_at(time());
  loop_.advance();
  const auto& pushes = sim_.pushes;
  pushed_ = false;
  while (next_push_ < pushes.size() && pushes[next_push_].t <= time() + 1e-9) {
    plant_->push(pushes[next_push_].dv_w);
    ++next_push_;
    pushed_ = true;
  }
  return sense();
}

SimOutput Simulator::sense() {
  SimOutput out;
  out.t = time();
  out.pushed = pushed_;
  const TruthState truth = plant_->truth();
  out.nav = nav_.sample(out.t, truth);
  const double latency = sim_.camera.latency;
  if (out.t + 1e-6 >= next_capture_) {
    next_capture_ += 1.0 / sim_.camera.rate;
    ++captures_;
    if (opt_.geometric_fixes) {
      if (auto fix = fix_model_.capture(out.t, truth)) {
        ++fixes_seen_;
        fix_queue_.push_back(*fix);
      }
    }
    if (renderer_) {
      RenderedFrame f = renderer_->render(out.t, truth);
      frame_queue_.push_back(CameraFrame{f.t_capture, std::move(f.bgr)});
    }
  }
  if (!fix_queue_.empty() && fix_queue_.front().t_capture + latency <= out.t + 1e-9) {
    out.fix = fix_queue_.front();
    fix_queue_.pop_front();
  }
  if (!frame_queue_.empty() && frame_queue_.front().t_capture + latency <= out.t + 1e-9) {
    out.frame = std::move(frame_queue_.front());
    frame_queue_.pop_front();
  }
  return out;
}

}  // namespace colibri::sim
