// The simulator: a plant, navdata, wind, pushes and the front camera on one clock (docs/simulator.md).
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>

#include <opencv2/core.hpp>

#include "colibri/core/params.hpp"
#include "colibri/core/types.hpp"
#include "colibri/sim/camera.hpp"
#include "colibri/sim/params.hpp"
#include "colibri/sim/plant.hpp"
#include "colibri/sim/sensors.hpp"

namespace colibri::sim {

struct SimOptions {
  PlantKind plant = PlantKind::kArdrone;
  std::uint64_t seed = 1;        ///< master seed; each noise source derives its own (random.hpp)
  bool wind = true;              ///< false: still air, and no disturbance in the loops
  bool geometric_fixes = true;   ///< deliver VisualFix values from the geometric model
  bool render = false;           ///< deliver rendered images
  /// Common random numbers without their cost (random.hpp): with `record_noise`, the flight keeps
  /// every draw of its navdata, wind and fix generators in it (the caller sets `complete` once the
  /// flight is over); with `replay_noise`, a complete recording of the same seed, it takes those
  /// draws from it instead of drawing them: the same flight as without, bit for bit.
  std::shared_ptr<NoiseRecording> record_noise;
  std::shared_ptr<const NoiseRecording> replay_noise;
};

/// An image delivered by the camera.
struct CameraFrame {
  double t_capture = 0.0;  ///< s
  cv::Mat bgr;
};

/// What became available at time t.
struct SimOutput {
  double t = 0.0;                     ///< s
  std::optional<NavSample> nav;       ///< a navdata packet arrived
  std::optional<VisualFix> fix;       ///< a geometric visual fix arrived (captured earlier)
  std::optional<CameraFrame> frame;   ///< a rendered image arrived (captured earlier)
  bool pushed = false;                ///< a scheduled push hit the vehicle in the last step
};

class Simulator {
 public:
  /// Needs the `sim`, `camera` and `marker` sections (and `model` for the linear plant); throws
  /// InputError naming the missing one.
  Simulator(const Params& p, const SimOptions& o);
  /// The same with the `sim` section given as read (sim_params), not read again from p.
  Simulator(const Params& p, const SimParams& s, const SimOptions& o);

  /// Puts the vehicle at `s0` at time 0 and returns what the sensors give there.
  SimOutput reset(const TruthState& s0);
  /// Applies the command u (issued now) for one step, then returns what the sensors give. With
  /// `hover`, the firmware's hover instead of u's horizontal axes and yaw (Hover, plant.hpp): on
  /// the velocity the navdata report, with their bias.
  SimOutput step(const Vec4& u, bool hover = false);
  /// A push now (dv_w, m/s, world frame), on top of the scheduled `sim.pushes`: for a driver that
  /// times pushes on its own clock (the emulator, from the start of a mission).
  void push(const Vec3& dv_w) { plant_->push(dv_w); }

  double time() const { return static_cast<double>(k_) * dt_; }
  double dt() const { return dt_; }
  TruthState truth() const { return plant_->truth(); }
  Vec4 authority() const { return plant_->authority(); }
  Vec2 wind() const { return wind_.current(); }
  const NavdataStats& navdata_stats() const { return nav_.stats(); }
  const NavdataSensor& navdata() const { return nav_; }
  std::uint64_t captures() const { return captures_; }
  std::uint64_t fixes_seen() const { return fixes_seen_; }

 private:
  SimOutput sense();
  // The generator of `source` for opt_'s seed, recording or replaying as opt_ says.
  Rng rng(Source source) const;

  SimParams sim_;
  SimOptions opt_;
  double dt_;
  std::unique_ptr<Plant> plant_;
  NavdataSensor nav_;
  Wind wind_;
  Vec2 wind_now_ = Vec2::Zero();
  LoopDisturbance loop_;
  GeometricFixModel fix_model_;
  std::optional<MarkRenderer> renderer_;
  std::int64_t k_ = 0;
  double next_capture_ = 0.0;
  std::size_t next_push_ = 0;
  bool pushed_ = false;
  std::deque<VisualFix> fix_queue_;     // captured, waiting for their delivery time
  std::deque<CameraFrame> frame_queue_;
  std::uint64_t captures_ = 0;
  std::uint64_t fixes_seen_ = 0;
};

}  // namespace colibri::sim
