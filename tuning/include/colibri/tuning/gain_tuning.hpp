// Gain tuning: kp and kd of eq. (12) chosen with NLopt by flying the runtime's own filter and
// controller in closed-loop simulation, over missions and seeds with common random numbers
// (docs/tuning.md).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "colibri/core/params.hpp"

namespace colibri::tuning {

struct GainTuningOptions {
  std::vector<std::string> missions{"circle", "eight", "waypoints"};  ///< builtins or mission files
  std::vector<std::uint64_t> seeds{1, 2, 3, 4};
  std::string plant = "linear";         ///< linear (the model in the parameter file) | ardrone
  std::string algorithm = "LN_SBPLX";   ///< derivative-free NLopt algorithm
  int max_evaluations = 300;
  int restarts = 2;                     ///< local methods: restarted from the best so far
  double duration_s = 60.0;             ///< s per flight
  double settle_s = 5.0;                ///< s left out of the errors
  /// Cost weights: RMSE of x, y, z (per m) and yaw (per rad), the largest error (overshoot), and
  /// the share of cycles with a saturated command.
  double w_yaw = 1.0, w_max = 0.1, w_saturation = 0.1;
  int threads = 0;                      ///< 0: every core
  const std::atomic<bool>* stop = nullptr;  ///< set (from a signal handler) to stop with the best so far
  void validate() const;                ///< throws InputError naming the bad field
};

struct GainTuningProgress {
  int evaluations = 0, max_evaluations = 0;
  double best = 0.0, elapsed_s = 0.0, remaining_s = 0.0;
};

struct GainTuningResult {
  ControllerParams tuned;
  double cost_before = 0.0, cost_after = 0.0;
  int evaluations = 0;
  bool stopped = false;  ///< by the stop flag
};

/// Bounds of kp and kd, 1/s^2 and 1/s, every axis.
inline constexpr double kKpMin = 0.2, kKpMax = 30.0, kKdMin = 0.2, kKdMax = 20.0;

/// Mean over missions and seeds of sum RMSE(x, y, z) + w_yaw RMSE(yaw) + w_max sum of the largest
/// errors + w_saturation share of saturated cycles: each flight through the runtime's filter and
/// controller with geometric fixes (no rendering). Throws InputError when a mission saturates the
/// commands through most of its first second.
double tracking_cost(const Params& p, const GainTuningOptions& o);

GainTuningResult tune_gains(const Params& p, const GainTuningOptions& o,
                            const std::function<void(const GainTuningProgress&)>& progress = {});

}  // namespace colibri::tuning
