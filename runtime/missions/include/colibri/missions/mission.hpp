// Missions: the reference X_d(t) = [x, y, z, psi] (world frame) with its derivatives, for the
// paper's four experiments and for user missions read from YAML (docs/missions.md).
#pragma once

#include <array>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "colibri/core/params.hpp"
#include "colibri/core/types.hpp"
#include "colibri/missions/reference.hpp"

namespace colibri::missions {

/// A reference trajectory. at(t) is defined for every t >= 0 (held after the end).
class Mission {
 public:
  virtual ~Mission() = default;
  virtual Reference at(double t) const = 0;
  virtual double duration() const = 0;  ///< s, the mission's natural length
  virtual std::string name() const = 0;
  /// Disturbance pushes the mission schedules on the simulated vehicle (experiment 1).
  virtual std::vector<Push> pushes() const { return {}; }
  /// Corners the vehicle must reach, with the time each becomes active (waypoint missions).
  struct Corner {
    double t_start = 0.0, t_end = 0.0;  ///< s
    Vec4 x = Vec4::Zero();
  };
  virtual std::vector<Corner> corners() const { return {}; }
};

/// Pushes in time order, those of equal time in the order given: what a simulator schedules.
std::vector<Push> sorted_pushes(std::vector<Push> pushes);
/// `base` (a parameter file's sim.pushes) and the mission's own pushes, in time order.
std::vector<Push> push_schedule(const Mission& m, std::vector<Push> base);

/// One axis of a parametric mission: offset + sum of amplitude sin(omega t + phase).
struct Sinusoid {
  double amplitude = 0.0;  ///< m or rad
  double omega = 0.0;      ///< rad/s
  double phase = 0.0;      ///< rad
};
struct AxisSignal {
  double offset = 0.0;
  std::vector<Sinusoid> terms;
};

/// Parametric per-axis sums of sinusoids, derivatives analytic (experiments 3 and 4).
class ParametricMission : public Mission {
 public:
  ParametricMission(std::string name, std::array<AxisSignal, 4> axes, double duration_s);
  Reference at(double t) const override;
  double duration() const override { return duration_; }
  std::string name() const override { return name_; }

 private:
  std::string name_;
  std::array<AxisSignal, 4> axes_;
  double duration_;
};

/// Waypoints held for their dwell times, in order; the last held after the end (experiment 2).
/// Steps, as the paper flies them: zero feed-forward.
class WaypointMission : public Mission {
 public:
  struct Waypoint {
    Vec4 x = Vec4::Zero();  ///< x, y, z (m), psi (rad), world frame
    double dwell_s = 0.0;   ///< s, > 0
  };
  WaypointMission(std::string name, std::vector<Waypoint> wps, std::vector<Push> pushes = {});
  Reference at(double t) const override;
  double duration() const override;
  std::string name() const override { return name_; }
  std::vector<Push> pushes() const override { return pushes_; }
  std::vector<Corner> corners() const override;

 private:
  std::string name_;
  std::vector<Waypoint> wps_;
  std::vector<Push> pushes_;
};

/// Timed set-points from a CSV (t, x, y, z, yaw), linearly interpolated; velocity feed-forward is
/// the segment's slope.
class SetpointMission : public Mission {
 public:
  SetpointMission(std::string name, std::vector<double> t, std::vector<Vec4> x);
  Reference at(double t) const override;
  double duration() const override { return t_.back(); }
  std::string name() const override { return name_; }

 private:
  std::string name_;
  std::vector<double> t_;
  std::vector<Vec4> x_;
};

/// Missions flown one after another, each from its own t = 0 for its duration, the whole `repeat`
/// times. The reference steps from one part's end to the next part's start, as waypoints do; after
/// the end it is the last part's, at its own time.
class SequenceMission : public Mission {
 public:
  struct Part {
    std::shared_ptr<const Mission> mission;
    double duration_s = 0.0;  ///< s, > 0: flown for this long
  };
  SequenceMission(std::string name, std::vector<Part> parts, int repeat = 1);
  Reference at(double t) const override;
  double duration() const override { return period_ * repeat_; }
  std::string name() const override { return name_; }
  /// Each part's pushes and corners, at their time in the sequence, in every repeat.
  std::vector<Push> pushes() const override;
  std::vector<Corner> corners() const override;

 private:
  std::string name_;
  std::vector<Part> parts_;
  int repeat_;
  double period_ = 0.0;  ///< s, one pass through the parts
  /// f(part, t0) for every part of every repeat, t0 its start in the sequence (s).
  template <class F>
  void each_part(F f) const {
    double t0 = 0.0;
    for (int r = 0; r < repeat_; ++r)
      for (const Part& p : parts_) {
        f(p, t0);
        t0 += p.duration_s;
      }
  }
};

/// The paper's experiments: "hover" (1: at (0, 0, 1.2, 0), three 0.5 m/s pushes), "waypoints" (2:
/// the house-shaped polygon, a corner every 5 s), "circle" (3), "eight" (4), and "excite" (the
/// identification flight's hold: experiment 1's point for 120 s, no pushes).
std::unique_ptr<Mission> builtin(const std::string& name);
/// Names builtin() knows.
std::vector<std::string> builtin_names();

/// A builtin name or a mission YAML file (docs/missions.md). Errors name the file and line.
std::unique_ptr<Mission> load(const std::string& name_or_path);

}  // namespace colibri::missions
