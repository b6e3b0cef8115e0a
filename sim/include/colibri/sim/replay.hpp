// Recorded commands flown again in the simulator: how it is held against a real flight
// (docs/simulator.md, "Replaying a flight").
#pragma once

#include <functional>
#include <vector>

#include "colibri/core/flight_log.hpp"
#include "colibri/sim/simulator.hpp"

namespace colibri::sim {

/// A command as recorded: sent at t (s, on the recording's clock), in force until the next.
struct RecordedCommand {
  double t = 0.0;
  Vec4 u = Vec4::Zero();
  bool hover = false;  ///< the firmware's hover (PCMD flag 0, the log's state "hovering")
};

struct ReplaySummary {
  std::size_t rows = 0;
  double t0 = 0.0, t1 = 0.0;  ///< s, on the recording's clock
  std::uint64_t packets_sent = 0, packets_lost = 0;
};

/// Flies `commands` (at least one, by increasing t) from `start` at the first command's time to
/// end_t: each physics step takes the command in force at its start (so a command's time is
/// rounded up to the step). Gives `row` a row per navdata packet that arrives, on the recording's
/// clock, with the command in force, the geometric visual fix and the truth (replay_log_groups).
ReplaySummary fly_replay(Simulator& sim, const std::vector<RecordedCommand>& commands, const TruthState& start, double end_t,
                         const std::function<void(const LogRow&)>& row);

/// The groups fly_replay writes.
LogGroups replay_log_groups();

/// A row's state as the simulator's truth to start from: its gt group when it has one, else what
/// its navdata say (the reported altitude, attitude and body velocity turned by the reported yaw,
/// at x = y = 0).
TruthState start_state(const LogRow& row);

}  // namespace colibri::sim
