// The bundled simulator as a flight backend: SimLink feeds fly() from sim::Simulator, and
// simulate_mission flies a mission on it (docs/simulator.md).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "colibri/core/flight_log.hpp"
#include "colibri/core/params.hpp"
#include "colibri/flight/runtime.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/sim/model_error.hpp"
#include "colibri/sim/random.hpp"
#include "colibri/sim/simulator.hpp"

namespace colibri::simflight {

/// The in-process simulator behind the Link interface: deterministic, faster than real time. Each
/// receive() steps the simulator (with the last command sent) until navdata, a fix or an image
/// arrives (images when the simulator renders, geometric fixes otherwise).
class SimLink : public flight::Link {
 public:
  /// `sim` must outlive the link; `end_s`: receive() returns false past this time.
  SimLink(sim::Simulator& sim, double end_s, bool realtime = false);
  bool receive(flight::LinkInput& in) override;
  void send(double t, const Vec4& u, bool hover) override;
  /// The firmware's landing: its descent within its hover, each navdata sample to `sample` (with
  /// the truth then), until the truth touches down (true) or timeout_s passes (false).
  bool land(double timeout_s, const std::function<void(const NavSample&, const TruthState&)>& sample);
  /// From now on, measures how far outside `box` the truth goes, at every physics step (landing,
  /// not below it).
  void watch(const flight::Box& box) { box_ = box; }
  double outside_box_m() const { return outside_m_; }  ///< m, the farthest so far

 private:
  sim::Simulator& sim_;
  double end_s_;
  // Real time (a flight watched live): receive() waits until the wall clock catches up.
  bool realtime_;
  std::optional<std::chrono::steady_clock::time_point> wall0_;
  Vec4 u_ = Vec4::Zero();
  bool hover_ = false;
  std::optional<flight::Box> box_;
  double outside_m_ = 0.0;
  bool landing_ = false;
  sim::SimOutput step(const Vec4& u, bool hover);
  void pace(double t);  // s of simulated time: waits for the wall clock (realtime)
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
  /// Fly in real time (for the live view) instead of as fast as it computes; the same flight.
  bool realtime = false;
  /// The drone flown is this far off the model (its plant only; the runtime keeps p's model).
  sim::ModelError model_error;
};
/// The landing that follows a simulated flight (truth, world frame).
struct SimLanding {
  bool landed = false;      ///< touched down within the landing's timeout (10 s)
  double duration_s = 0.0;  ///< s, from the land command to touchdown
  Vec2 start_w = Vec2::Zero(), touchdown_w = Vec2::Zero();  ///< m, where it began and ended
  /// m, how far outside the flight's box (FlightOptions::safety.box) the truth went, from the
  /// mission's start to touchdown (below it only before the landing); 0: never, or no box.
  double outside_box_m = 0.0;
};

/// Flies m in the simulator. With `landing`, the flight then lands as the drone's firmware does
/// (SimLink::land), unless the link ended it; the landing's rows go to the log (navdata and truth,
/// no command) and its figures to *landing.
flight::FlightSummary simulate_mission(const Params& p, const missions::Mission& m, const SimulateOptions& so,
                                       const flight::FlightOptions& o, LogWriter* log, SimLanding* landing = nullptr);

}  // namespace colibri::simflight
