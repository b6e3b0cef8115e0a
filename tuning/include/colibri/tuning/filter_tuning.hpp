// Filter tuning: the runtime's own Kalman filter replayed over flight logs, its standard
// deviations searched with NLopt in log space (docs/tuning.md).
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "colibri/core/flight_log.hpp"
#include "colibri/core/params.hpp"
#include "colibri/estimation/filter.hpp"

namespace colibri::tuning {

/// A normalized squared error's statistics against its chi-square distribution.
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

/// What one replay of the logs gives.
struct ReplayFigures {
  bool has_truth = false;
  double position_rmse = 0.0;  ///< m, horizontal, against gt_x, gt_y
  double z_rmse = 0.0;         ///< m
  double yaw_rmse = 0.0;       ///< rad
  double nll = 0.0;            ///< negative log-likelihood of every innovation, per update
  Consistency nav_nis, fix_nis, nees;  ///< NEES over the 8 states, with truth
};

/// Replays every log through the runtime's filter (navdata, and the logged fixes at their
/// capture times), the commands delayed by the model's delays for the model-based prediction.
/// Needs the model and filter sections.
ReplayFigures replay(const std::vector<FlightLog>& logs, const Params& p, const estimation::FilterOptions& fo);

enum class Objective { kTruth, kNll };
Objective parse_objective(const std::string& s);  ///< "truth" | "nll", else InputError

/// The tuned numbers, in this order, with their bounds (absolute, in their units).
struct TunedValue {
  const char* name;
  double lo, hi;
};
const std::array<TunedValue, 11>& filter_tuning_values();

struct FilterTuningOptions {
  Objective objective = Objective::kTruth;
  std::string algorithm = "LN_SBPLX";  ///< any NLopt algorithm name that needs no gradient
  int max_evaluations = 300;
  double relative_tolerance = 1e-4;    ///< on the log-space parameters
  void validate() const;               ///< throws InputError naming the bad field
};

struct FilterTuningResult {
  FilterParams tuned;
  ReplayFigures before, after;
  double cost_before = 0.0, cost_after = 0.0;
  int evaluations = 0;
};

/// Cost of a replay: truth, position RMSE + z RMSE + 1 m/rad x yaw RMSE; nll, the mean negative
/// log-likelihood.
double cost(const ReplayFigures& r, Objective o);

/// Tunes p.filter's standard deviations (filter_tuning_values()) from p.filter's.
FilterTuningResult tune_filter(const std::vector<FlightLog>& logs, const Params& p, const FilterTuningOptions& o);

}  // namespace colibri::tuning
