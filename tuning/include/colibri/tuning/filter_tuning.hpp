// Filter tuning: the runtime's own Kalman filter replayed over flight logs, its standard
// deviations searched with NLopt in log space (docs/tuning.md).
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "colibri/core/consistency.hpp"
#include "colibri/core/flight_log.hpp"
#include "colibri/core/params.hpp"
#include "colibri/estimation/estimator.hpp"

namespace colibri::tuning {

/// A normalized squared error's statistics against its chi-square distribution.
/// What one replay of the logs gives.
struct ReplayFigures {
  bool has_truth = false;
  bool has_fixes = false;      ///< some log holds a visual fix
  double position_rmse = 0.0;  ///< m, horizontal, against gt_x, gt_y
  double z_rmse = 0.0;         ///< m
  double yaw_rmse = 0.0;       ///< rad
  /// rad, the yaw error less its mean: without fixes the filter's heading is the navdata's, whose
  /// zero is not the truth's.
  double yaw_rmse_unbiased = 0.0;
  /// m, the z error less its mean: motion capture's zero is not the sonar's (its markers ride on
  /// top of the drone).
  double z_rmse_unbiased = 0.0;
  /// m/s, horizontal velocity, each in its own body frame (the estimate's turned by its heading,
  /// the truth's by the true one): no heading's zero enters it.
  double velocity_rmse = 0.0;
  /// The navdata's own error, what dead reckoning flies on: its body velocities (m/s) and its
  /// altitude (m) against the truth.
  double navdata_velocity_rmse = 0.0, navdata_z_rmse = 0.0, navdata_z_rmse_unbiased = 0.0;
  double nll = 0.0;            ///< negative log-likelihood of every innovation, per update
  Consistency nav_nis, fix_nis, nees;  ///< NEES over the 8 states, with truth
  /// With truth, per eq. (5) state the mean of e_i^2 / P_ii: 1 where the filter's variance is its
  /// error's.
  Vec8 state_error_ratio = Vec8::Zero();
  /// nav_nis split into its z row (1 dof, the vertical block) and its yaw and velocity rows (3
  /// dof, the planar block), for a filter whose P keeps the two blocks apart.
  Consistency nav_z_nis, nav_planar_nis;
};

/// Replays every log through the runtime's estimation stage (estimation::Estimator: navdata, the
/// logged fixes at their capture times, the commands sent), as the flight loop drives it.
/// Needs the model and filter sections.
ReplayFigures replay(const std::vector<FlightLog>& logs, const Params& p, const estimation::EstimatorOptions& fo);

enum class Objective { kTruth, kNll };
Objective parse_objective(const std::string& s);  ///< "truth" | "nll", else InputError

/// The tuned numbers, in this order, with their bounds (absolute, in their units).
struct TunedValue {
  const char* name;
  double lo, hi;
};
inline constexpr std::size_t kTunedValues = 15;
const std::array<TunedValue, kTunedValues>& filter_tuning_values();

struct FilterTuningOptions {
  Objective objective = Objective::kTruth;
  std::string algorithm = "LN_SBPLX";  ///< any NLopt algorithm name that needs no gradient
  int max_evaluations = 300;
  double relative_tolerance = 1e-4;    ///< on the log-space parameters
  /// truth: the weight of the planar consistency penalty (m per squared log ratio; 0: the RMSE
  /// alone, the scales still calibrated).
  double consistency_weight = 0.1;
  /// truth: the weight of the states' consistency penalty (m per squared log ratio, mean over the
  /// 8 states of ln(state_error_ratio)^2; 0: none).
  double state_weight = 0.0;
  void validate() const;               ///< throws InputError naming the bad field
};

struct FilterTuningResult {
  FilterParams tuned;
  ReplayFigures before, after;
  double cost_before = 0.0, cost_after = 0.0;
  int evaluations = 0;  ///< candidates the search tried
  int replays = 0;      ///< replays of the logs, the truth objective's calibration passes counted
  /// Values left as they were because the logs cannot observe them (the fixes' deviations and the
  /// position walk, when no log holds a visual fix).
  std::vector<std::string> held;
};

// The truth objective and the covariances' scale. Model (3) couples no state of the vertical
// block {z, zdot} with the planar rest {x, y, psi, xdot, ydot, psidot}, and neither does any Q or
// R of the filter. Multiplying every variance of one block (its process noises and the
// measurement noises of its rows) by s multiplies the block's P and S by s and leaves K, and so
// every estimate, as it was: the RMSE cannot see the two scales, the innovations can. So the
// search picks the ratios by the RMSE, and then each block's scale is set so that its navdata
// rows' mean NIS equals their degrees of freedom (z: 1, yaw and velocities: 3). What one scale
// cannot do, put the fixes' NIS at its 2 dof as well, is the ratio's job: the cost adds
// FilterTuningOptions::consistency_weight x (|log rho| - slack)^2 outside the slack, rho the
// ratio of the planar navdata rows' and the fixes' mean NIS, each per degree of freedom, the
// slack kPlanarRatioSlack of the fixes' band (its upper end over 2, in log): the more fixes, the
// narrower.

/// Variance factors of the two blocks.
struct BlockScales {
  double vertical = 1.0, planar = 1.0;
};
inline constexpr double kPlanarRatioSlack = 0.5;  ///< share of the fixes' band, in log ratio
inline constexpr int kCalibrationPasses = 3;

/// (|log rho| - slack)^2 outside the slack, else 0 (and 0 without fixes).
double planar_consistency_penalty(const ReplayFigures& r);
/// The factors that put each block's navdata rows' mean NIS at its degrees of freedom.
BlockScales consistency_scales(const ReplayFigures& r);
/// f with each block's standard deviations multiplied by the square root of its factor.
FilterParams scaled(FilterParams f, const BlockScales& s);

/// Cost of a replay: truth, position RMSE + z RMSE + 1 m/rad x yaw RMSE + consistency_weight x the
/// planar consistency penalty; without fixes (the position dead reckoning, in a frame of its own)
/// 1 s x velocity RMSE + the unbiased z RMSE + 1 m/rad x the unbiased yaw RMSE; nll, the mean negative
/// log-likelihood.
double cost(const ReplayFigures& r, Objective o, double consistency_weight, double state_weight = 0.0);
/// The mean over eq. (5)'s states of ln(e_i^2 / P_ii)^2 (0 without truth).
double state_consistency_penalty(const ReplayFigures& r);

/// Tunes p.filter's standard deviations (filter_tuning_values()) from p.filter's.
FilterTuningResult tune_filter(const std::vector<FlightLog>& logs, const Params& p, const FilterTuningOptions& o);

/// Held-out flights replayed with the filter before and after tuning.
struct Validation {
  ReplayFigures before, after;
};
Validation validate_filter(const std::vector<FlightLog>& logs, const Params& p, const FilterTuningResult& r);

/// What a tuned file's `meta` records: candidates, the objective before and after, the
/// consistency weight (truth), the mean NIS after, the RMSEs before and after (with truth) and
/// the navdata's own, the same on held-out flights when given, and the bounds.
std::vector<std::pair<std::string, double>> meta_figures(const FilterTuningResult& r, const FilterTuningOptions& o,
                                                         const std::optional<Validation>& v = std::nullopt);

}  // namespace colibri::tuning
