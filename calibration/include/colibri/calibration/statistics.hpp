// What a flight says about the drone and its sensors, computed the same way on real flights (with
// motion capture as gt_*) and on simulated ones (docs/simulator.md, "Calibration").
#pragma once

#include <limits>
#include <optional>
#include <string>

#include "colibri/core/flight_log.hpp"

namespace colibri::calibration {

/// A hover's statistics over its steady part (hover_span).
struct HoverStats {
  double t0 = 0.0, t1 = 0.0;      ///< s, the span used
  double z_std = 0.0;             ///< m, true height
  double z_slow_std = 0.0;        ///< m, its 2 s centred moving average
  double z_fast_std = 0.0;        ///< m, what the moving average leaves
  double sonar_error_std = 0.0;   ///< m, reported z minus true z
  double velocity_error_std = 0.0;  ///< m/s, reported body velocity minus the truth's, both axes pooled
  /// rad: the turn of the truth's body frame that best matches the reported velocities (a rigid
  /// body defined off the drone's axes shows here).
  double velocity_frame_yaw = 0.0;
  /// m: reported velocities integrated on the true heading, off the truth at the end of the longest
  /// quiet stretch, per minute of it; NaN when that stretch is under 20 s.
  double dead_reckoning_per_min = std::numeric_limits<double>::quiet_NaN();
  double quiet_s = 0.0;           ///< s, that stretch
  double heading_turn_std = 0.0;  ///< rad, the true heading's turn over 1 s, quiet rows
};

/// The height statistics cover the steady hover; the velocity, dead-reckoning and heading ones its
/// quiet rows, where the true heading turns under 0.3 rad in the second around them (a hover with
/// commanded turns has both).
///
/// The steady hover of a log with ground truth: from 2 s after the true height first comes within
/// 0.15 m of the airborne median (rows over 0.3 m) to the last row within it. Throws InputError
/// naming the log when it has no truth or under 10 s of such hover.
std::pair<double, double> hover_span(const FlightLog& log);
HoverStats hover_statistics(const FlightLog& log);

/// A first-order fit of one axis's response to its command, v' = k u(t - delay) - v / tau, by output
/// error over the whole log from its first measured velocity (a grid over delay in [0, 0.8] s at
/// 10 ms and tau in [0.05, 30] s, 11 % apart; k by least squares). The velocity is the truth's:
/// body-frame vx, vy (axes 0, 1), vertical speed (2), yaw rate (3). A single short run pins the
/// gain but trades tau against the delay.
struct PulseFit {
  int axis = 0;
  double accel_gain = 0.0;   ///< k: m/s^2 (rad/s^2) per unit command
  double steady_gain = 0.0;  ///< k tau: m/s (rad/s) per unit command at steady state
  double tau_s = 0.0;        ///< s, time constant (the velocity's decay time)
  double delay_s = 0.0;      ///< s
  double fit_pct = 0.0;      ///< 100 (1 - |v - v_hat| / |v - mean v|)
};
PulseFit fit_pulse(const FlightLog& log, int axis);

/// The axis a single-axis run excites (the one command with any non-zero value); InputError naming
/// the log when none or several do.
int pulsed_axis(const FlightLog& log);

}  // namespace colibri::calibration
