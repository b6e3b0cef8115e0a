// Control-cycle latencies (a navdata packet's arrival to its AT*PCMD leaving the socket) in fixed
// memory: a flight of any length is summarized whole, and its record never grows.
#pragma once

#include <cstdint>
#include <vector>

namespace colibri::flight {

class LatencyHistogram {
 public:
  static constexpr double kBin_s = 1e-6;           ///< s, one bin
  static constexpr std::uint32_t kBins = 50000;    ///< to 50 ms; longer ones count in the last bin

  LatencyHistogram() : bins_(kBins, 0) {}
  void add(double latency_s);
  std::uint64_t count() const { return count_; }
  /// s: the q-quantile, q in [0, 1], to the bin's middle (the sample of rank q (n - 1), as a sorted
  /// record would give it); the largest exactly for q = 1; 0 when empty.
  double quantile(double q) const;
  double max() const { return max_s_; }

 private:
  std::vector<std::uint32_t> bins_;  // allocated and zeroed once: its memory is there from the start
  std::uint64_t count_ = 0;
  double max_s_ = 0.0;
};

}  // namespace colibri::flight
