// Simulated navdata (altitude, body velocities, attitude, yaw) with noise, bias, drift, outliers and
// packet loss, and the horizontal wind (docs/simulator.md).
#pragma once

#include <cstdint>
#include <optional>

#include "colibri/core/params.hpp"
#include "colibri/core/types.hpp"
#include "colibri/sim/random.hpp"

namespace colibri::sim {

/// Counters of what the navdata link did.
struct NavdataStats {
  std::uint64_t scheduled = 0;  ///< packets the drone sent
  std::uint64_t delivered = 0;  ///< packets that arrived
  std::uint64_t in_burst = 0;   ///< packets sent while the link was degraded
};

class NavdataSensor {
 public:
  /// Noise and loss draw from separate generators, so that changing the loss leaves the noise as it was.
  NavdataSensor(const NavdataSimParams& p, Rng noise, Rng loss);

  /// Called at every physics step time t (s) with the truth at t. Returns a sample when a packet is
  /// due at t and arrives. The error processes advance at every due packet, lost or not.
  std::optional<NavSample> sample(double t, const TruthState& truth);

  const NavdataStats& stats() const { return stats_; }
  /// Current velocity bias (m/s, body frame) and yaw error (rad): what dead reckoning integrates.
  Vec2 velocity_bias() const { return bias_b_; }
  double yaw_error() const { return yaw_drift_; }

 private:
  NavdataSimParams p_;
  Rng noise_;
  Rng loss_;
  double period_;
  double next_due_ = 0.0;
  double last_due_ = 0.0;
  bool started_ = false;
  Vec2 bias_b_ = Vec2::Zero();
  double yaw_drift_ = 0.0;       // rad, accumulated yaw error
  double yaw_rate_bias_ = 0.0;   // rad/s
  // The Gauss-Markov processes' exact discretization over decay_dt_ (s): decay exp(-dt/T), and
  // the kick sigma sqrt(1 - decay^2) that keeps the stationary spread sigma.
  double decay_dt_ = -1.0, bias_decay_ = 0.0, bias_kick_ = 0.0, yaw_decay_ = 0.0, yaw_kick_ = 0.0;
  double burst_until_ = -1.0;
  double next_burst_delivery_ = 0.0;
  NavdataStats stats_;
};

/// Horizontal wind: mean plus a first-order Gauss-Markov gust per axis (stationary std gust_std,
/// correlation time gust_time), advanced exactly over each step.
class Wind {
 public:
  Wind(const WindParams& p, Rng rng, bool enabled);
  /// Advances dt seconds and returns the wind (m/s, world frame) to hold over the next step.
  Vec2 advance(double dt);
  Vec2 current() const { return p_.mean_w + gust_; }

 private:
  WindParams p_;
  Rng rng_;
  bool enabled_;
  Vec2 gust_ = Vec2::Zero();
  double decay_dt_ = -1.0, decay_ = 0.0, kick_ = 0.0;  // as NavdataSensor's, for the gusts
};

}  // namespace colibri::sim
