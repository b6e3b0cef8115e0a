// A flight log cut to the stretch identification and tuning should see (docs/formats.md): a time
// window, and the excitation alone (the drone airborne and commanded, without the firmware's own
// take-off and landing).
#pragma once

#include <optional>

#include "colibri/core/flight_log.hpp"

namespace colibri {

struct LogTrim {
  std::optional<double> from_s, to_s;  ///< s of log time: rows with from_s <= t <= to_s
  /// From the first to the last row with a non-zero command while the drone is airborne (the
  /// `state` column's flying or hovering; every row counts as airborne in a log without it).
  bool excitation_only = false;
};

/// The rows of `log` that the trim keeps, times unchanged. Throws InputError naming the log when
/// the window is empty or backwards, or nothing is left.
FlightLog trim_log(const FlightLog& log, const LogTrim& trim);

}  // namespace colibri
