// Gain tuning: kp and kd of eq. (12) chosen with NLopt by flying the runtime's own filter and
// controller in closed-loop simulation, over missions and seeds with common random numbers
// (docs/tuning.md).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "colibri/core/params.hpp"
#include "colibri/flight/runtime.hpp"
#include "colibri/sim/model_error.hpp"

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
  /// Every axis's RMSE and largest error divided by the starting gains' on the same flight, so that
  /// every mission, seed and axis weighs in proportion to itself whatever its scale (a waypoint
  /// step's errors are ten times a circle's, and z's a tenth of x's: in absolute terms the
  /// horizontal steps would decide every gain). Off: the absolute cost.
  bool relative = true;
  /// Model error: each seed after the first flies a drone off the model, at a corner of K_i (1 +-
  /// span_i) and delays +- model_error_delay_s drawn from the seed (sim::model_error_draw; span_i
  /// is model_error_k, or three of model.sigma where larger). Both 0: every flight the model.
  double model_error_k = 0.2;
  double model_error_delay_s = 0.05;   ///< s
  bool model_error_on() const { return model_error_k > 0.0 || model_error_delay_s > 0.0; }
  /// How the flights fly (flight::FlightOptions): the gains are tuned for the runtime as flown.
  flight::DelayCompensation delay_compensation;
  bool cancel_disturbance = true;
  int threads = 0;                      ///< 0: every core
  const std::atomic<bool>* stop = nullptr;  ///< set (from a signal handler) to stop with the best so far
  void validate() const;                ///< throws InputError naming the bad field
};

/// The drone each flight of o flies: missions in order, the seeds within each, as "circle, seed 2:
/// K x1.20 ..., delays -0.050 s" (sim::ModelError::describe).
std::vector<std::string> tuning_drones(const Params& p, const GainTuningOptions& o);

struct GainTuningProgress {
  int evaluations = 0, max_evaluations = 0;
  double best = 0.0, elapsed_s = 0.0, remaining_s = 0.0;
};

struct GainTuningResult {
  ControllerParams tuned;
  /// Per axis x, y, z, yaw: whether the missions excite it (tuned_axes); an axis they do not keeps
  /// its starting gains, out of the search.
  std::array<bool, 4> tuned_axis{};
  /// Each gain the search left on a bound (within 0.2 % of the log range), as "kd yaw = 20 (its
  /// upper bound): " and why: the cost 10 % inside the bound against the cost at it.
  std::vector<std::string> on_bounds;
  double cost_before = 0.0, cost_after = 0.0;  ///< the objective (relative: 1 + saturation term before)
  double absolute_before = 0.0, absolute_after = 0.0;  ///< the plain mean of the flights' costs
  int evaluations = 0;
  bool stopped = false;  ///< by the stop flag
};

/// Per axis x, y, z, yaw, whether some mission moves its reference by more than 0.05 (m or rad)
/// over [0, duration_s], or pushes the vehicle along it (x, y, z) by more than 0.05 m/s: an axis
/// neither moves nor pushes gives the cost nothing to tell its gains by (the yaw of a circle).
std::array<bool, 4> tuned_axes(const std::vector<std::string>& missions, double duration_s);

/// The gains' axes as messages and `meta` name them.
inline constexpr const char* kGainAxisNames[4] = {"x", "y", "z", "yaw"};

/// Bounds of kp and kd, 1/s^2 and 1/s, every axis.
inline constexpr double kKpMin = 0.2, kKpMax = 30.0, kKdMin = 0.2, kKdMax = 20.0;

/// What a tuned file's `meta` records: candidates, the objective before and after (relative and
/// absolute), the seeds flown, the model error and how many flights flew a drone off the model,
/// the bounds and which axes were tuned (1) or kept (0).
std::vector<std::pair<std::string, double>> meta_figures(const GainTuningResult& r, const GainTuningOptions& o);

/// The absolute cost: mean over missions and seeds of sum RMSE(x, y, z) + w_yaw RMSE(yaw) + w_max
/// sum of the largest errors + w_saturation share of saturated cycles, each flight through the
/// runtime's filter and controller with geometric fixes (no rendering). Relative (the default
/// objective): per flight, (sum_a w_a RMSE_a / RMSE0_a + w_max sum_a w_a max_a / max0_a) /
/// ((1 + w_max) sum_a w_a) + w_saturation share, 0 marking the starting gains. Throws InputError
/// when a mission saturates the commands through most of its first second.
double tracking_cost(const Params& p, const GainTuningOptions& o);
/// Each flight's cost, missions in order and the seeds within each.
std::vector<double> tracking_costs(const Params& p, const GainTuningOptions& o);

GainTuningResult tune_gains(const Params& p, const GainTuningOptions& o,
                            const std::function<void(const GainTuningProgress&)>& progress = {});

/// `colibri tune robustness`: one mission flown by the runtime with p's model and gains on the
/// model itself and on every corner of K_i (1 +- span_i), delays +- delay_s (docs/tuning.md).
struct RobustnessOptions {
  std::string mission = "circle";
  std::uint64_t seed = 1;
  std::string plant = "ardrone";  ///< linear | ardrone
  double k_error = 0.2;           ///< span of every K (model.sigma's three where larger)
  double delay_s = 0.05;          ///< s
  double duration_s = 60.0;       ///< s
  double settle_s = 5.0;          ///< s left out of the errors
  /// A flight is stable when it flies the whole mission with x, y and z RMSE under this (m).
  double stable_rmse_m = 0.25;
  flight::DelayCompensation delay_compensation;  ///< flight::FlightOptions' own, as flown
  bool cancel_disturbance = true;
  int threads = 0;                ///< 0: every core
  void validate() const;          ///< throws InputError naming the bad field
};

struct RobustnessFlight {
  sim::ModelError error;
  Vec4 rmse = Vec4::Zero();  ///< reference minus truth after settle_s: x, y, z (m), yaw (rad)
  std::string why;           ///< empty when stable; else the flight's end, or the error that grew
  bool stable() const { return why.empty(); }
  /// sum of x, y, z RMSE (m): what the worst corner is chosen by.
  double rmse_xyz() const { return rmse.head<3>().sum(); }
};

struct RobustnessResult {
  RobustnessFlight nominal;
  std::vector<RobustnessFlight> corners;  ///< the 512, in sim::model_error_corner's order
  std::size_t worst = 0;                  ///< the corner of the largest rmse_xyz (an unstable one first)
  std::size_t unstable = 0;
  /// Per axis x, y, z, yaw: the largest RMSE over the corners over the nominal's.
  Vec4 worst_ratio = Vec4::Zero();
  /// What each error costs: per K1..K8 and the delay, the mean rmse_xyz (m) of the corners with it
  /// high (late) minus that of the corners with it low (early).
  std::array<double, 9> effect{};
};

/// The corners as CSV: corner, the nine factors (k1..k8, delay_s), the RMSE per axis, stable, why.
std::string robustness_csv(const RobustnessResult& r);

RobustnessResult robustness(const Params& p, const RobustnessOptions& o);

}  // namespace colibri::tuning
