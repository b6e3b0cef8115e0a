// Chi-square consistency of a filter's normalized errors (NIS, NEES): their mean against the 95 %
// band of a mean of independent values, and the share inside their own 95 % band.
#pragma once

#include <array>
#include <cstddef>

namespace colibri {

struct Consistency {
  int dof = 0;
  std::size_t n = 0;
  double mean = 0.0;
  /// 95 % band of the mean of n independent values (dof +- 1.96 sqrt(2 dof / n)).
  double mean_lo = 0.0, mean_hi = 0.0;
  /// Share of the values inside their own 95 % chi-square band.
  double share_in_band = 0.0;
  bool mean_inside() const { return mean >= mean_lo && mean <= mean_hi; }
};

/// The 2.5 % and 97.5 % chi-square quantiles for 1-4 and 8 degrees of freedom (others throw
/// std::invalid_argument).
std::array<double, 2> chi2_band(int dof);

/// Accumulates values of one dof.
class ConsistencyAccumulator {
 public:
  explicit ConsistencyAccumulator(int dof);
  void add(double v);
  Consistency get() const;

 private:
  int dof_;
  std::array<double, 2> band_;
  std::size_t n_ = 0, inside_ = 0;
  double sum_ = 0.0;
};

}  // namespace colibri
