// Navdata noise, bias, drift, outliers and loss; wind gusts.
#include "colibri/sim/sensors.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "colibri/core/angles.hpp"

namespace colibri::sim {

NavdataSensor::NavdataSensor(const NavdataSimParams& p, Rng noise, Rng loss)
    : p_(p), noise_(std::move(noise)), loss_(std::move(loss)), period_(1.0 / p.rate) {
  // The bias starts from its stationary distribution, so dead reckoning drifts from the first second.
  bias_b_ = Vec2(noise_.normal(), noise_.normal()) * p_.velocity_bias;
  yaw_rate_bias_ = noise_.normal() * p_.yaw_drift;
  altitude_offset_ = noise_.normal() * p_.altitude_offset;
}

std::optional<NavSample> NavdataSensor::sample(double t, const TruthState& truth) {
  // Due packets: one per period, on a grid anchored at the first call. A tolerance of a
  // microsecond keeps the grid from slipping a step through rounding.
  if (!started_) {
    started_ = true;
    next_due_ = t;
    last_due_ = t;
  }
  if (t < next_due_ - 1e-6) return std::nullopt;
  const double dt = t - last_due_;
  last_due_ = t;
  next_due_ += period_;
  ++stats_.scheduled;

  // Error processes: exact discretization of the velocity bias and of the yaw-rate bias (both
  // Gauss-Markov); the yaw error integrates the latter, a gyro's bias instability.
  if (dt > 0.0) {
    bias_step_.over(dt, p_.velocity_bias_time, p_.velocity_bias);
    bias_b_ = bias_step_.decay * bias_b_ + bias_step_.kick * Vec2(noise_.normal(), noise_.normal());
    yaw_drift_ += yaw_rate_bias_ * dt;
    yaw_rate_step_.over(dt, p_.yaw_drift_time, p_.yaw_drift);
    yaw_rate_bias_ = yaw_rate_step_.decay * yaw_rate_bias_ + yaw_rate_step_.kick * noise_.normal();
    altitude_offset_step_.over(dt, p_.altitude_offset_time, p_.altitude_offset);
    altitude_offset_ = altitude_offset_step_.decay * altitude_offset_ + altitude_offset_step_.kick * noise_.normal();
  }
  const Vec8& s = truth.s;
  const double psi = s(kPsi);
  // The drone reports its horizontal velocity in the heading frame: v_b = R(-psi) v_w.
  const Vec2 v_b = rotate_yaw<double>(-psi, Vec2(s(kXDot), s(kYDot)));
  NavSample n;
  n.t = t;
  n.vx_b = v_b(0) + bias_b_(0) + p_.velocity_noise * noise_.normal();
  n.vy_b = v_b(1) + bias_b_(1) + p_.velocity_noise * noise_.normal();
  // The sonar: a wandering offset and white noise that grows with the tilt (its cone leaves the floor
  // below).
  const double tilt = std::hypot(truth.roll, truth.pitch);
  n.z = s(kZ) + altitude_offset_ + (p_.altitude_noise + p_.altitude_noise_tilt * tilt) * noise_.normal();
  // Outliers of the ultrasound altimeter: draw both numbers every sample (fixed consumption).
  const double outlier_u = noise_.uniform();
  const double outlier_v = noise_.uniform(-1.0, 1.0);
  if (outlier_u < p_.altitude_outlier_probability) n.z = s(kZ) + p_.altitude_outlier_size * outlier_v;
  n.roll = truth.roll + p_.attitude_noise * noise_.normal();
  n.pitch = truth.pitch + p_.attitude_noise * noise_.normal();
  n.yaw = wrap_angle(psi + yaw_drift_ + p_.yaw_noise * noise_.normal());

  // Loss: independent drops plus bursts during which only burst_packet_rate packets arrive.
  const double u_loss = loss_.uniform();
  const double u_burst = loss_.uniform();
  if (t >= burst_until_ && u_burst < p_.burst_rate * period_) {
    burst_until_ = t + p_.burst_duration;
    next_burst_delivery_ = t;
  }
  bool delivered = u_loss >= p_.loss_probability;
  if (t < burst_until_) {
    ++stats_.in_burst;
    if (t + 1e-6 >= next_burst_delivery_)
      next_burst_delivery_ += 1.0 / p_.burst_packet_rate;
    else
      delivered = false;
  }
  if (!delivered) return std::nullopt;
  ++stats_.delivered;
  return n;
}

SmoothWander::SmoothWander(double sigma, double time, double dt, Rng& rng) {
  // x' = A x + q n with A = [0, 1; -w^2, -2 w], w = 1 / time: the stationary covariance is
  // diag(sigma^2, sigma^2 w^2), and the step's noise covariance is P - Phi P Phi'.
  const double w = 1.0 / time, e = std::exp(-w * dt);
  phi_[0][0] = e * (1.0 + w * dt);
  phi_[0][1] = e * dt;
  phi_[1][0] = -e * w * w * dt;
  phi_[1][1] = e * (1.0 - w * dt);
  const double p0 = sigma * sigma, p1 = sigma * sigma * w * w;
  const double q00 = p0 - (phi_[0][0] * phi_[0][0] * p0 + phi_[0][1] * phi_[0][1] * p1);
  const double q01 = -(phi_[0][0] * phi_[1][0] * p0 + phi_[0][1] * phi_[1][1] * p1);
  const double q11 = p1 - (phi_[1][0] * phi_[1][0] * p0 + phi_[1][1] * phi_[1][1] * p1);
  l_[0][0] = std::sqrt(std::max(0.0, q00));
  l_[1][0] = l_[0][0] > 0.0 ? q01 / l_[0][0] : 0.0;
  l_[1][1] = std::sqrt(std::max(0.0, q11 - l_[1][0] * l_[1][0]));
  w_ = sigma * rng.normal();
  v_ = sigma * w * rng.normal();
}

void SmoothWander::advance(Rng& rng) {
  const double n0 = rng.normal(), n1 = rng.normal();
  const double w = phi_[0][0] * w_ + phi_[0][1] * v_ + l_[0][0] * n0;
  const double v = phi_[1][0] * w_ + phi_[1][1] * v_ + l_[1][0] * n0 + l_[1][1] * n1;
  w_ = w;
  v_ = v;
}

LoopDisturbance::LoopDisturbance(const DisturbanceParams& p, double dt, Rng rng, bool enabled)
    : rng_(std::move(rng)),
      enabled_(enabled),
      slow_(p.height_slow, p.height_slow_time, dt, rng_),
      fast_(p.height_fast, p.height_fast_time, dt, rng_),
      heading_(p.heading, p.heading_time, dt, rng_) {}

void LoopDisturbance::advance() {
  if (!enabled_) return;  // still air, or a plant without the loops: no draws
  slow_.advance(rng_);
  fast_.advance(rng_);
  heading_.advance(rng_);
}

Wind::Wind(const WindParams& p, Rng rng, bool enabled) : p_(p), rng_(std::move(rng)), enabled_(enabled) {
  if (!enabled_) {
    p_.mean_w.setZero();
    p_.gust_std = 0.0;
    p_.steps.clear();
  }
  gust_ = Vec2(rng_.normal(), rng_.normal()) * p_.gust_std;
}

Vec2 Wind::steps_at(double t) const {
  Vec2 sum = Vec2::Zero();
  for (const WindParams::Step& st : p_.steps)
    if (st.t <= t + 1e-9) sum += st.dw_w;
  return sum;
}

Vec2 Wind::advance(double dt) {
  gust_step_.over(dt, p_.gust_time, p_.gust_std);
  gust_ = gust_step_.decay * gust_ + gust_step_.kick * Vec2(rng_.normal(), rng_.normal());
  return current();
}

}  // namespace colibri::sim
