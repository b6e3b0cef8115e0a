// The commands sent, on one timeline, with one rule for which is in force at a time.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "colibri/core/types.hpp"

namespace colibri {

/// A command stamped t_c is in force at time t when t_c <= t + kCommandTieTolerance_s: a lookup at
/// t_row - delay lands on the row it means despite the rounding of the subtraction.
inline constexpr double kCommandTieTolerance_s = 1e-9;

/// Commands in time order, newest last: "the command in force at t", and at t - delay per axis.
/// The one timeline that identification, the filter's prediction and the delay compensation read.
class CommandHistory {
 public:
  /// Records u sent at time t (in force until the next one). Times never go back: a command
  /// stamped before the newest is taken as sent at the newest's time (it replaces it).
  void push(double t, const Vec4& u);
  /// The command in force at time t (zero before the first).
  Vec4 at(double t) const;
  /// Per axis, the command acting on the vehicle at time t: the one sent at t - delay.
  Vec4 delayed(double t, const Vec4& delay_s) const;
  /// The commands that come into force after t0 and before t1, oldest first: stamped in
  /// (t0 + tolerance, t1 - tolerance], so that one in force at t0 or at t1 by the tie rule is not
  /// among them (the changes inside a step from t0 to t1).
  std::vector<Command> between(double t0, double t1) const;
  /// The same into `out`, for steps of non-decreasing t0: `cursor` (0 to begin: the first call
  /// searches) is kept between calls, so a walk over a log is linear instead of a search a step.
  void between(double t0, double t1, std::vector<Command>& out, std::size_t& cursor) const;
  /// Drops commands no longer needed for times after t - keep_s.
  void trim(double t, double keep_s);
  /// Commands kept.
  std::size_t size() const { return cmds_.size() - head_; }

  /// delayed() at times that never decrease (a predictor's steps), each lookup going on from the
  /// last instead of searching again. The history must not change while a reader is in use.
  class Reader {
   public:
    /// `axes`: the axes looked up; the others read 0 (a z-and-yaw prediction needs no more).
    Reader(const CommandHistory& h, const Vec4& delay_s, std::array<bool, 4> axes = {true, true, true, true});
    Vec4 delayed(double t);

   private:
    const CommandHistory& h_;
    Vec4 delay_s_;
    std::array<bool, 4> axes_;
    std::array<std::ptrdiff_t, 4> next_{-1, -1, -1, -1};  // per axis: the first command not yet in force (-1: not looked up)
    std::array<int, 4> same_as_{-1, -1, -1, -1};  // per axis: an earlier looked-up axis of the same delay, or -1
  };

 private:
  // The live commands are cmds_[head_], cmds_[head_ + 1], ...: trimming moves head_ on, and the
  // dead front goes once it is the larger part. Contiguous, so that a search is a plain binary
  // search (a deque's blocks cost each probe an indirection).
  std::vector<Command> cmds_;
  std::size_t head_ = 0;
  const Command& cmd(std::size_t i) const { return cmds_[head_ + i]; }
  // Index (among the live ones) of the first command not in force at t; size() if none.
  std::size_t after(double t) const;
};

}  // namespace colibri
