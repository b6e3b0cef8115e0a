// Dead reckoning from navdata: body velocities rotated by the reported yaw (eq. (7)) and integrated.
// What the paper's Figs. 3 and 12 call odometry.
#pragma once

#include <vector>

#include "colibri/core/flight_log.hpp"

namespace colibri {

/// Streaming dead reckoning: trapezoidal integration of R(yaw) [vx_b, vy_b] between samples.
class DeadReckoner {
 public:
  explicit DeadReckoner(const Vec2& start_w = Vec2::Zero()) : p_w_(start_w) {}
  /// Adds the next navdata sample (times must increase) and returns the position, m, world frame.
  const Vec2& add(const NavSample& n);
  const Vec2& position() const { return p_w_; }

 private:
  Vec2 p_w_;
  Vec2 v_prev_w_ = Vec2::Zero();
  double t_prev_ = 0.0;
  bool started_ = false;
};

/// Dead-reckoned x, y (m, world frame) of every row of `log`, from `start_w`.
std::vector<Vec2> dead_reckoning(const FlightLog& log, const Vec2& start_w);

}  // namespace colibri
