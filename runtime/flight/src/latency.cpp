// Control-cycle latencies in fixed memory (latency.hpp).
#include "colibri/flight/latency.hpp"

#include <algorithm>
#include <cmath>

namespace colibri::flight {

void LatencyHistogram::add(double latency_s) {
  const double s = std::max(0.0, latency_s);
  const double bin = std::floor(s / kBin_s);
  ++bins_[bin >= kBins - 1 ? kBins - 1 : static_cast<std::uint32_t>(bin)];
  ++count_;
  max_s_ = std::max(max_s_, s);
}

double LatencyHistogram::quantile(double q) const {
  if (count_ == 0) return 0.0;
  if (q >= 1.0) return max_s_;
  const auto rank = static_cast<std::uint64_t>(std::max(0.0, q) * static_cast<double>(count_ - 1));  // 0-based
  std::uint64_t seen = 0;
  for (std::uint32_t b = 0; b < kBins; ++b) {
    seen += bins_[b];
    if (seen > rank) return b == kBins - 1 ? max_s_ : (b + 0.5) * kBin_s;
  }
  return max_s_;
}

}  // namespace colibri::flight
