// The bundled simulator as a flight backend: SimLink feeds fly() from sim::Simulator, and
// simulate_mission flies a mission on it (docs/simulator.md).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "colibri/core/flight_log.hpp"
#include "colibri/core/params.hpp"
#include "colibri/flight/runtime.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/sim/random.hpp"
#include "colibri/sim/simulator.hpp"

namespace colibri::simflight {

/// The in-process simulator behind the Link interface: deterministic, faster than real time. Each
/// receive() steps the simulator (with the last command sent) until navdata, a fix or an image
/// arrives (images when the simulator renders, geometric fixes otherwise).
class SimLink : public flight::Link {
 public:
  /// `sim` must outlive the link; `end_s`: receive() returns false past this time.
  SimLink(sim::Simulator& sim, double end_s);
  bool receive(flight::LinkInput& in) override;
  void send(double t, const Vec4& u) override;

 private:
  sim::Simulator& sim_;
  double end_s_;
  Vec4 u_ = Vec4::Zero();
};

/// A mission flown in the bundled simulator: the vehicle placed at rest at X_d(0), the mission's
/// pushes scheduled, navdata and fixes (geometric, from the camera model) through SimLink.
struct SimulateOptions {
  std::string plant = "ardrone";  ///< linear | ardrone
  std::uint64_t seed = 1;
  bool wind = true;
  /// Render every camera image and find the mark in it (the whole runtime); false: the simulator's
  /// geometric fix model, no images (fast, for tuning).
  bool render = true;
  /// The simulator's draws kept for, or taken from, another flight of the same seed (sim/random.hpp's
  /// NoiseRecording; geometric fixes only): what gain tuning's candidates share.
  std::shared_ptr<sim::NoiseRecording> record_noise;
  std::shared_ptr<const sim::NoiseRecording> replay_noise;
};
flight::FlightSummary simulate_mission(const Params& p, const missions::Mission& m, const SimulateOptions& so,
                                       const flight::FlightOptions& o, LogWriter* log);

}  // namespace colibri::simflight
