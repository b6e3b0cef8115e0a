// Dead reckoning from logged navdata.
#include "colibri/core/odometry.hpp"

#include "colibri/core/angles.hpp"

namespace colibri {

const Vec2& DeadReckoner::add(const NavSample& n) {
  const Vec2 v_w = rotate_yaw<double>(n.yaw, Vec2(n.vx_b, n.vy_b));
  if (started_) p_w_ += 0.5 * (v_w + v_prev_w_) * (n.t - t_prev_);
  started_ = true;
  v_prev_w_ = v_w;
  t_prev_ = n.t;
  return p_w_;
}

std::vector<Vec2> dead_reckoning(const FlightLog& log, const Vec2& start_w) {
  std::vector<Vec2> p;
  p.reserve(log.rows.size());
  DeadReckoner dr(start_w);
  for (const auto& r : log.rows) p.push_back(dr.add(r.nav));
  return p;
}

}  // namespace colibri
