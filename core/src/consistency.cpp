// Chi-square consistency (consistency.hpp).
#include "colibri/core/consistency.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace colibri {

std::array<double, 2> chi2_band(int dof) {
  switch (dof) {
    case 1: return {0.000982, 5.0239};
    case 2: return {0.0506, 7.3778};
    case 3: return {0.2158, 9.3484};
    case 4: return {0.4844, 11.1433};
    case 8: return {2.1797, 17.5345};
    default: throw std::invalid_argument("chi2_band: no quantiles for " + std::to_string(dof) + " degrees of freedom");
  }
}

ConsistencyAccumulator::ConsistencyAccumulator(int dof) : dof_(dof), band_(chi2_band(dof)) {}

void ConsistencyAccumulator::add(double v) {
  ++n_;
  sum_ += v;
  inside_ += (v >= band_[0] && v <= band_[1]) ? 1 : 0;
}

Consistency ConsistencyAccumulator::get() const {
  Consistency c;
  c.dof = dof_;
  c.n = n_;
  if (n_ == 0) return c;
  const double n = static_cast<double>(n_);
  c.mean = sum_ / n;
  const double half = 1.96 * std::sqrt(2.0 * dof_ / n);
  c.mean_lo = dof_ - half;
  c.mean_hi = dof_ + half;
  c.share_in_band = static_cast<double>(inside_) / n;
  return c;
}

}  // namespace colibri
