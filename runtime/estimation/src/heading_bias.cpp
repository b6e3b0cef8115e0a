// Navdata yaw offset from the mark's heading (heading_bias.hpp).
#include "colibri/estimation/heading_bias.hpp"

#include <cmath>

#include "colibri/core/angles.hpp"
#include "colibri/core/error.hpp"

namespace colibri::estimation {

HeadingBias::HeadingBias(const FilterParams& f, double gate_sigma)
    : q2_(f.yaw_bias_walk * f.yaw_bias_walk), r2_(f.meas_vis_yaw * f.meas_vis_yaw), gate_(gate_sigma) {
  if (!(f.meas_vis_yaw > 0)) throw InputError("filter: measurement.vis_yaw must be > 0");
  if (!(f.yaw_bias_walk >= 0)) throw InputError("filter: yaw_bias_walk must be >= 0");
}

bool HeadingBias::add(double t, double nav_yaw, double mark_yaw) {
  const double z = wrap_angle(nav_yaw - mark_yaw);
  if (!started_) {
    // The first heading sets the offset (with the mark's own uncertainty).
    b_ = z;
    p_ = r2_;
    t_ = t;
    started_ = true;
    ++fused_;
    return true;
  }
  p_ += q2_ * std::max(0.0, t - t_);
  t_ = std::max(t_, t);
  const double nu = wrap_angle(z - b_), s = p_ + r2_;
  if (nu * nu > gate_ * gate_ * s) {
    ++rejected_;
    return false;
  }
  const double k = p_ / s;
  b_ = wrap_angle(b_ + k * nu);
  p_ = (1 - k) * p_;
  ++fused_;
  return true;
}

double HeadingBias::offset_std() const { return started_ ? std::sqrt(p_) : 0.0; }

double HeadingBias::corrected(double nav_yaw) const { return wrap_angle(nav_yaw - b_); }

}  // namespace colibri::estimation
