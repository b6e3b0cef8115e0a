// The excitation pilot and the identification flight.
#include "colibri/sim/excite.hpp"

#include <cmath>

#include "colibri/core/angles.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/odometry.hpp"

namespace colibri::sim {

void ExciteOptions::validate() const {
  if (!(duration_s > 0.0) || duration_s > 24 * 3600.0)
    throw InputError("--duration: must be in (0, 86400] s, got " + std::to_string(duration_s));
  check_step_design(amplitude, hold_min_s, hold_max_s);
  if (!((room_max_w - room_min_w).minCoeff() > 0.2)) throw InputError("room: must be larger than 0.2 m on each axis");
}

ExcitationPilot::ExcitationPilot(const ExciteOptions& o, const Vec4& authority, std::uint64_t seed)
    : o_(o), authority_(authority), steps_(Vec4::Constant(o.amplitude), o.hold_min_s, o.hold_max_s, seed) {
  const Vec3 c = 0.5 * (o.room_min_w + o.room_max_w);
  setpoint_ = Pose4(c(0), c(1), c(2), 0.0);
}

Vec4 ExcitationPilot::command(double t, const TruthState& truth) {
  // PD on the truth: natural frequency ~1.2 rad/s, damping ~0.9: stiff enough that a held
  // excitation level displaces the drone by well under the room's half-width, loose enough that
  // the excitation, not the pilot, dominates the commands.
  constexpr double kp = 1.5, kd = 2.2, kp_yaw = 1.0, kd_yaw = 1.5;
  const Vec8& s = truth.s;
  // Near the walls the pilot stiffens: the spring grows with the cube of the offset, so a strong
  // plant (large K1, weak drag) is held in the room as well as a gentle one.
  const Vec3 half = 0.5 * (o_.room_max_w - o_.room_min_w);
  auto spring = [&](int i) {
    const double e = setpoint_(i) - s(i);
    const double r = e / half(i);
    return kp * e * (1.0 + 3.0 * r * r);
  };
  const Vec2 a_w(spring(0) - kd * s(kXDot), spring(1) - kd * s(kYDot));
  const Vec2 a_b = rotate_yaw<double>(-s(kPsi), a_w);
  Vec4 u;
  u(0) = a_b(0) / authority_(0);
  u(1) = a_b(1) / authority_(1);
  u(2) = (spring(2) - kd * s(kZDot)) / authority_(2);
  u(3) = (kp_yaw * wrap_angle(setpoint_(3) - s(kPsi)) - kd_yaw * s(kPsiDot)) / authority_(3);
  u += steps_.at(t);
  return u.cwiseMax(-1.0).cwiseMin(1.0);
}

LogGroups excitation_log_groups() {
  LogGroups g;
  g.vis = true;
  g.ref = true;
  g.gt = true;
  g.event = true;
  return g;
}

ExciteSummary fly_excitation(Simulator& sim, const ExciteOptions& o, std::uint64_t seed, LogWriter& out) {
  o.validate();
  ExcitationPilot pilot(o, sim.authority(), derive_seed(seed, Source::kExcitation));
  TruthState s0;
  s0.s.head<3>() = 0.5 * (o.room_min_w + o.room_max_w);
  SimOutput so = sim.reset(s0);
  ExciteSummary sum;
  Vec4 u = Vec4::Zero();
  Vec4 u2 = Vec4::Zero();
  std::optional<VisualFix> pending_fix;
  bool pushed = false;
  DeadReckoner dr(s0.s.head<2>());
  const auto steps = static_cast<std::int64_t>(std::llround(o.duration_s / sim.dt()));
  for (std::int64_t k = 0; k <= steps; ++k) {
    if (k > 0) so = sim.step(u);
    // A fix or push that arrives between packets is logged with the next packet.
    if (so.fix) pending_fix = so.fix;
    pushed = pushed || so.pushed;
    const TruthState truth = sim.truth();
    sum.min_w = sum.min_w.cwiseMin(truth.s.head<3>());
    sum.max_w = sum.max_w.cwiseMax(truth.s.head<3>());
    if (!so.nav) continue;
    // The pilot reacts when navdata arrives, as the flight runtime does; the command is held
    // through lost packets, so every command change is in the log.
    u = pilot.command(so.t, truth);
    LogRow row;
    row.t = so.t;
    row.u = u;
    row.nav = *so.nav;
    row.has_vis = pending_fix.has_value();
    if (pending_fix) row.vis = *pending_fix;
    pending_fix.reset();
    row.has_ref = true;
    row.ref = pilot.setpoint();
    row.has_gt = true;
    row.gt = truth.s;
    if (sum.rows == 0) row.event = "start";
    else if (pushed) row.event = "push";
    pushed = false;
    out.write(row);
    if (row.has_vis) ++sum.fixes;
    u2 += u.cwiseAbs2();
    ++sum.rows;
    sum.duration_s = row.t;
    sum.dead_reckoning_error_m = (dr.add(row.nav) - truth.s.head<2>()).norm();
  }
  sum.packets_sent = sim.navdata_stats().scheduled;
  sum.packets_lost = sim.navdata_stats().scheduled - sim.navdata_stats().delivered;
  if (sum.rows > 0) sum.u_rms = (u2 / static_cast<double>(sum.rows)).cwiseSqrt();
  return sum;
}

}  // namespace colibri::sim
