// What a flight shows while it flies: the rows it logs, its events and the safety's margins, handed
// to a watcher (the live view, docs/view.md) by the loop that makes them.
#pragma once

#include <string_view>

#include "colibri/core/flight_log.hpp"

namespace colibri {

/// The safety's margins at one cycle, beside its row.
struct CycleStatus {
  double t = 0.0;                ///< s, the row's time
  double mission_s = 0.0;        ///< s of mission time
  double position_std = 0.0;     ///< m, the filter's horizontal position standard deviation
  double since_fix_s = 0.0;      ///< s since the last accepted visual fix's capture (or the start)
  bool hover = false;            ///< the safety commands a hover this cycle
  int battery_percent = -1;      ///< the drone's battery; -1: not known (simulation)
};

/// Everything here is called from the thread that flies and must return without waiting: a
/// watcher that cannot keep up drops what it cannot hold.
class FlightWatcher {
 public:
  virtual ~FlightWatcher() = default;
  /// A row, as the log has it (or would: a flight without a log is watched the same).
  virtual void row(const LogRow& r) = 0;
  /// An event row at t (s).
  virtual void event(double t, std::string_view text) = 0;
  /// The margins of the cycle whose row comes next.
  virtual void status(const CycleStatus& s) = 0;
};

}  // namespace colibri
