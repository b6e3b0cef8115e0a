// Navdata yaw offset from the mark's heading (heading_bias.hpp).
#include "colibri/estimation/heading_bias.hpp"

#include <algorithm>
#include <cmath>

#include "colibri/core/angles.hpp"

namespace colibri::estimation {

HeadingBias::HeadingBias(const FilterParams& f, double gate_sigma)
    : q2_(f.yaw_bias_walk * f.yaw_bias_walk), r2_(f.meas_vis_yaw * f.meas_vis_yaw), gate_(gate_sigma) {
  throw_if_invalid(f.validate(), "filter");
}

bool HeadingBias::add(double t, double nav_yaw, double mark_yaw) {
  const double z = wrap_angle(nav_yaw - mark_yaw);
  if (!started_) {
    // The offset starts from the circular median of the first kInit headings: one pose of the
    // planar mark can be off by a tenth of a radian or more (IPPE's two-fold ambiguity), and a
    // first heading trusted alone would bend every fix until the filter gates them all out.
    first_.push_back(z);
    if (first_.size() < kInit) return true;
    double best = 0.0, best_spread = 1e300;
    for (double c : first_) {
      std::vector<double> d;
      for (double v : first_) d.push_back(std::abs(wrap_angle(v - c)));
      std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
      if (d[d.size() / 2] < best_spread) best_spread = d[d.size() / 2], best = c;
    }
    b_ = best;
    p_ = r2_ / static_cast<double>(kInit);
    t_ = t;
    started_ = true;
    fused_ += kInit;
    first_.clear();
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
