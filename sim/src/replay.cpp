// Replaying recorded commands.
#include "colibri/sim/replay.hpp"

#include <cmath>
#include <stdexcept>

#include "colibri/core/angles.hpp"

namespace colibri::sim {

LogGroups replay_log_groups() {
  LogGroups g;
  g.vis = true;
  g.gt = true;
  g.event = true;
  return g;
}

TruthState start_state(const LogRow& row) {
  TruthState s;
  if (row.has_gt) {
    s.s = row.gt;
  } else {
    s.s(kZ) = row.nav.z;
    s.s(kPsi) = row.nav.yaw;
    s.s.segment<2>(kXDot) = rotate_yaw<double>(row.nav.yaw, Vec2(row.nav.vx_b, row.nav.vy_b));
  }
  s.roll = row.nav.roll;
  s.pitch = row.nav.pitch;
  return s;
}

ReplaySummary fly_replay(Simulator& sim, const std::vector<RecordedCommand>& commands, const TruthState& start, double end_t,
                         const std::function<void(const LogRow&)>& out) {
  if (commands.empty()) throw std::logic_error("fly_replay: no commands");
  ReplaySummary sum;
  sum.t0 = commands.front().t;
  SimOutput so = sim.reset(start);
  std::size_t next = 0;  // the first command not yet in force
  RecordedCommand now;
  std::optional<VisualFix> pending_fix;
  const auto steps = static_cast<std::int64_t>(std::floor((end_t - sum.t0) / sim.dt() + 1e-9));
  for (std::int64_t k = 0; k <= steps; ++k) {
    if (k > 0) {
      // The command in force at the step's start, with CommandHistory's tie rule (stamped within
      // 1e-9 s after it counts).
      const double t = sum.t0 + static_cast<double>(k - 1) * sim.dt();
      while (next < commands.size() && commands[next].t <= t + 1e-9) now = commands[next++];
      so = sim.step(now.u, now.hover);
    }
    if (so.fix) pending_fix = so.fix;
    if (!so.nav) continue;
    LogRow row;
    row.t = sum.t0 + so.t;
    row.u = now.u;
    row.nav = *so.nav;
    row.nav.t = row.t;
    row.has_vis = pending_fix.has_value();
    if (pending_fix) {
      row.vis = *pending_fix;
      row.vis.t_capture += sum.t0;
    }
    pending_fix.reset();
    row.has_gt = true;
    row.gt = sim.truth().s;
    if (sum.rows == 0) row.event = "start";
    out(row);
    ++sum.rows;
    sum.t1 = row.t;
  }
  sum.packets_sent = sim.navdata_stats().scheduled;
  sum.packets_lost = sim.navdata_stats().scheduled - sim.navdata_stats().delivered;
  return sum;
}

}  // namespace colibri::sim
