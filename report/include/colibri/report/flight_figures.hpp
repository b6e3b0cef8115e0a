// Figures of a flown mission from its log: tracking errors like the paper's Tables I and II, the
// filter's error against ground truth, and dead reckoning's (Figs. 3 and 12).
#pragma once

#include <array>
#include <optional>

#include "colibri/core/flight_log.hpp"

namespace colibri::report {

struct ErrorFigures {
  double rmse = 0.0;  ///< m or rad
  double max = 0.0;   ///< m or rad, largest absolute error
};

/// Per axis x, y, z, yaw (yaw errors wrapped), over the mission's rows with t >= t0 + skip_s.
struct FlightFigures {
  std::size_t rows = 0;
  /// Reference minus the filter's estimate: what the paper could measure (it had no truth).
  std::array<ErrorFigures, 4> tracking_est{};
  /// Reference minus ground truth (simulated flights): what the vehicle really did.
  std::optional<std::array<ErrorFigures, 4>> tracking_truth;
  /// Estimate minus ground truth.
  std::optional<std::array<ErrorFigures, 4>> estimation;
  /// Horizontal distance from truth: of the filter (RMSE) and of dead reckoning at the end, m.
  std::optional<double> position_rmse_est, odometry_end_error;
};

/// The rows the flight loop wrote, with an estimate and a reference: a real flight's log also
/// holds the take-off and the landing, which no mission drives. Throws InputError naming the
/// file when there are none.
FlightLog mission_rows(const FlightLog& log);

/// Over the mission's rows (mission_rows), t0 the first of them. Needs the est and ref groups;
/// truth figures when the log has gt. Throws InputError naming the file and the missing group.
FlightFigures analyse(const FlightLog& log, double skip_s);

}  // namespace colibri::report
