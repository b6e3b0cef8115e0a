// Linear interpolation's bracket on increasing times, shared by the clock alignment and the truth
// it adds.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace colibri::importers {

/// t lies between ts[k] and ts[k + 1], at the fraction w in [0, 1] (clamped outside the span).
struct Bracket {
  std::size_t k = 0;
  double w = 0.0;
};

/// The bracket of t in ts (at least two times, increasing); `cursor` is kept between calls of
/// rising t, so a pass over a log is linear.
inline Bracket bracket(const std::vector<double>& ts, double t, std::size_t& cursor) {
  std::size_t& k = cursor;
  while (k + 2 < ts.size() && ts[k + 1] < t) ++k;
  while (k > 0 && ts[k] > t) --k;
  const double w = ts[k + 1] > ts[k] ? std::clamp((t - ts[k]) / (ts[k + 1] - ts[k]), 0.0, 1.0) : 0.0;
  return {k, w};
}

}  // namespace colibri::importers
