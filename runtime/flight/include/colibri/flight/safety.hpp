// The flight loop's safety stage: a state machine over the estimate, run once a cycle. A lost or
// broken estimate hovers until it recovers and lands when it lasts; leaving the box hovers and
// lands at once. The link's own failsafes (navdata silence, battery) live in the link.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "colibri/core/odometry.hpp"
#include "colibri/core/types.hpp"
#include "colibri/missions/mission.hpp"

namespace colibri::flight {

/// A world-frame box (m) the estimate must stay in.
struct Box {
  Vec3 min = Vec3::Zero(), max = Vec3::Zero();
  bool contains(const Vec3& p_w) const { return (p_w.array() >= min.array()).all() && (p_w.array() <= max.array()).all(); }
  void validate() const;  ///< throws InputError unless each min lies below its max
};

/// Where the mission leaves the box before it is flown: the start point (the take-off spot at the
/// mission's first height) and the reference every 0.05 s up to duration_s; empty when inside.
std::optional<std::string> mission_outside_box(const Box& box, const missions::Mission& m, double duration_s);

struct SafetyOptions {
  /// m: a horizontal position standard deviation above this commands a hover (all zeros).
  double max_position_std = 0.5;
  /// s without an accepted visual fix (since the last one's capture, or the start): hover, as
  /// for a lost estimate; 0: off. The mark's loss timed by the clock, not by a covariance that
  /// may be too small (docs/runtime.md: at the worst dead-reckoning drift measured, 0.022 m/s
  /// in the 10 s after the mark is lost, 3 s is 0.07 m of the 0.3 m margin).
  double max_fixless_s = 3.0;
  /// s: that hover lasting this long ends the flight: land.
  double land_after_hover_s = 10.0;
  std::optional<Box> box;  ///< none: no box
  void validate() const;   ///< throws InputError naming the bad field
};

/// What the safety says of one cycle.
struct SafetyVerdict {
  bool lost = false;   ///< the estimate is lost or broken: hover (the command all zeros)
  bool hover = false;  ///< lost, or outside the box: command all zeros
  std::string event;   ///< a hover begun or ended, for the log's event column
  std::string end;     ///< non-empty: end the flight (land), and why
  bool end_box = false;  ///< the end is the box's (else, with end, the lost estimate's)
};

/// The box watched through a landing, when the flight loop no longer runs: dead reckoning of the
/// navdata from the last estimate. The landing goes on (there is nothing safer to do); the watch
/// says so, once, when the drone leaves the box sideways or above.
class LandingWatch {
 public:
  LandingWatch(const Box& box, const Vec2& start_w) : box_(box), odo_(start_w) {}
  /// The next navdata sample of the landing; an event the first time it is outside, else empty.
  std::string add(const NavSample& n);

 private:
  Box box_;
  DeadReckoner odo_;
  bool told_ = false;
};

class Safety {
 public:
  explicit Safety(const SafetyOptions& o) : o_(o) {}
  /// The cycle at time t (s) with the estimate x (eq. (5) order, world frame), its horizontal
  /// position standard deviation (m), and the s since the last accepted fix.
  SafetyVerdict check(double t, const Vec8& x, double position_std, double since_fix_s = 0.0);
  std::uint64_t hovers() const { return hovers_; }  ///< cycles hovered on a lost estimate

 private:
  SafetyOptions o_;
  std::optional<double> hover_since_;  // s, when the hover on a lost estimate began
  std::uint64_t hovers_ = 0;
};

}  // namespace colibri::flight
