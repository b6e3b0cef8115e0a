// Simulated navdata (altitude, body velocities, attitude, yaw) with noise, bias, drift, outliers and
// packet loss, and the horizontal wind (docs/simulator.md).
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>

#include "colibri/core/params.hpp"
#include "colibri/sim/params.hpp"
#include "colibri/core/types.hpp"
#include "colibri/sim/random.hpp"

namespace colibri::sim {

/// Counters of what the navdata link did.
struct NavdataStats {
  std::uint64_t scheduled = 0;  ///< packets the drone sent
  std::uint64_t delivered = 0;  ///< packets that arrived
  std::uint64_t in_burst = 0;   ///< packets sent while the link was degraded
};

/// The exact discretization of a first-order Gauss-Markov process over a step dt: x' = decay x +
/// kick n, n standard normal, decay = exp(-dt / time) and kick = sigma sqrt(1 - decay^2), which keeps
/// the stationary spread sigma. The factors of the last dt are kept: the same few step lengths
/// recur, and the exponential dominates the step.
class GaussMarkovStep {
 public:
  /// Sets the factors for dt (s), correlation time `time` (s) and spread `sigma` (which must stay
  /// the same between calls).
  void over(double dt, double time, double sigma) {
    if (dt == dt_) return;
    dt_ = dt;
    decay = std::exp(-dt / time);
    kick = sigma * std::sqrt(1.0 - decay * decay);
  }
  double decay = 0.0, kick = 0.0;

 private:
  double dt_ = -1.0;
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
  double altitude_offset_ = 0.0;  // m, the sonar's wandering offset
  double yaw_drift_ = 0.0;       // rad, accumulated yaw error
  double yaw_rate_bias_ = 0.0;   // rad/s
  GaussMarkovStep bias_step_, yaw_rate_step_, altitude_offset_step_;
  double burst_until_ = -1.0;
  double next_burst_delivery_ = 0.0;
  NavdataStats stats_;
};

/// A critically damped second-order Gauss-Markov process, exactly discretized over a fixed step:
/// a smooth wander w (stationary std sigma, time constant `time`) and its rate. Started from its
/// stationary distribution.
class SmoothWander {
 public:
  SmoothWander(double sigma, double time, double dt, Rng& rng);
  /// Advances one step; two draws.
  void advance(Rng& rng);
  double value() const { return w_; }
  double rate() const { return v_; }

 private:
  double phi_[2][2]{};  // state transition over dt
  double l_[2][2]{};    // Cholesky factor of the step's noise covariance
  double w_ = 0.0, v_ = 0.0;
};

/// The disturbances inside the firmware's loops (DisturbanceParams): the rates of the height's and
/// the heading's wanders, to add to the vertical-speed and yaw-rate set-points.
class LoopDisturbance {
 public:
  /// Disabled (still air, or the `linear` plant), it draws nothing and gives zeros.
  LoopDisturbance(const DisturbanceParams& p, double dt, Rng rng, bool enabled);
  /// Advances one step: six draws.
  void advance();
  double vz() const { return enabled_ ? slow_.rate() + fast_.rate() : 0.0; }  ///< m/s
  double yaw_rate() const { return enabled_ ? heading_.rate() : 0.0; }       ///< rad/s

 private:
  Rng rng_;
  bool enabled_;
  SmoothWander slow_, fast_, heading_;
};

/// Horizontal wind: mean plus a first-order Gauss-Markov gust per axis (stationary std gust_std,
/// correlation time gust_time), advanced exactly over each step.
class Wind {
 public:
  Wind(const WindParams& p, Rng rng, bool enabled);
  /// Advances dt seconds and returns the wind (m/s, world frame) to hold over the next step.
  Vec2 advance(double dt);
  Vec2 current() const { return p_.mean_w + gust_; }
  /// m/s, world frame: the sum of the mean's steps that have come by time t (s).
  Vec2 steps_at(double t) const;

 private:
  WindParams p_;
  Rng rng_;
  bool enabled_;
  Vec2 gust_ = Vec2::Zero();
  GaussMarkovStep gust_step_;
};

}  // namespace colibri::sim
