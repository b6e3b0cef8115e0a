// Beyond the paper: the navdata yaw's slowly drifting offset from the true heading, estimated from
// the heading the mark's pose gives (a scalar Kalman filter over a random walk). The navdata yaw
// corrected by it feeds the 8-state filter and the vision's own world transform, so the drift
// neither bends the visual fixes (2.5 m from the mark, 0.04 rad of drift is 0.1 m) nor the yaw.
// With the filter's own heading offset state on, this only gives that state its start.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "colibri/core/params.hpp"

namespace colibri::estimation {

class HeadingBias {
 public:
  /// Uses f.yaw_bias_walk (rad/sqrt(s)) and f.meas_vis_yaw (rad); gate in standard deviations.
  explicit HeadingBias(const FilterParams& f, double gate_sigma = 3.0);
  /// Fuses one mark heading at time t: navdata yaw at capture minus the mark's heading measures
  /// the offset. Returns false when gated out (a bad pose).
  bool add(double t, double nav_yaw, double mark_yaw);
  /// rad, navdata yaw minus true heading (wrapped); 0 until the first 15 headings have come.
  double offset() const { return b_; }
  double offset_std() const;
  /// navdata yaw corrected by the offset, wrapped to (-pi, pi].
  double corrected(double nav_yaw) const;
  /// Whether the offset has started (the first kInit headings have come).
  bool started() const { return started_; }
  std::uint64_t fused() const { return fused_; }
  std::uint64_t rejected() const { return rejected_; }

 private:
  static constexpr std::size_t kInit = 15;  // headings (half a second at 30 Hz) before any correction
  double q2_, r2_, gate_;
  std::vector<double> first_;
  double b_ = 0.0, p_ = 0.0, t_ = 0.0;
  bool started_ = false;
  std::uint64_t fused_ = 0, rejected_ = 0;
};

}  // namespace colibri::estimation
