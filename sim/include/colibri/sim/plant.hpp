// The simulator's plants behind one interface: `linear` (eq. (3) exactly) and `ardrone` (what the
// firmware does, so that (2) is only an approximation; docs/simulator.md).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "colibri/core/params.hpp"
#include "colibri/core/types.hpp"

namespace colibri::sim {

/// Per-axis input delay with exact timing: a step is cut where a delayed command changes, so a
/// delay need not be a multiple of the step. Commands issued before the first one are zero.
class DelayLine {
 public:
  DelayLine(const Vec4& delay_s, double dt);
  /// Records the command issued at the start of the coming step.
  void push(const Vec4& u);
  /// Pieces of the coming step: fraction of the step each lasts and the command in force.
  /// Returns the number of pieces (1 to 5); fractions add up to 1.
  int pieces(std::array<double, 5>& frac, std::array<Vec4, 5>& u) const;

 private:
  double command_steps_ago(int axis, int n) const;
  std::array<int, 4> whole_{};   // delay in whole steps
  std::array<double, 4> frac_{}; // remaining fraction of a step, in [0, 1)
  std::vector<Vec4> ring_;
  std::size_t head_ = 0;         // index of the newest command
  std::size_t count_ = 0;
};

enum class PlantKind { kLinear, kArdrone };

/// Parses "linear" or "ardrone"; throws InputError naming the flag otherwise.
PlantKind parse_plant(const std::string& name);
const char* plant_name(PlantKind k);

class Plant {
 public:
  virtual ~Plant() = default;
  /// Sets the truth state (world frame) and forgets the command history.
  virtual void reset(const TruthState& s) = 0;
  /// Advances dt seconds (the step given at construction) with the command issued now and a
  /// horizontal wind (m/s, world frame) held over the step.
  virtual void step(const Vec4& u, const Vec2& wind_w) = 0;
  /// Adds a velocity impulse (m/s, world frame), as a push on the vehicle.
  virtual void push(const Vec3& dv_w) = 0;
  virtual TruthState truth() const = 0;
  /// Acceleration (or yaw acceleration) per unit of each command near hover: what a pilot would
  /// assume (m/s^2 for vx, vy, z; rad/s^2 for yaw).
  virtual Vec4 authority() const = 0;
};

/// Eq. (3) with the given K and per-axis input delays, integrated by model_step (the same function
/// identification fits). Roll and pitch are reported as zero: eq. (3) has no attitude.
std::unique_ptr<Plant> make_linear_plant(const ModelParams& m, double dt);
/// The AR.Drone with its firmware loops (docs/simulator.md).
std::unique_ptr<Plant> make_ardrone_plant(const ArdronePlantParams& a, double dt);
std::unique_ptr<Plant> make_plant(PlantKind kind, const Params& p, double dt);

}  // namespace colibri::sim
