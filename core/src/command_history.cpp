// The command timeline (command_history.hpp).
#include "colibri/core/command_history.hpp"

#include <algorithm>

namespace colibri {

void CommandHistory::push(double t, const Vec4& u) {
  if (size() > 0 && cmds_.back().t >= t) cmds_.back().u = u;
  else cmds_.push_back({t, u});
}

std::size_t CommandHistory::after(double t) const {
  const auto live = cmds_.begin() + static_cast<std::ptrdiff_t>(head_);
  return static_cast<std::size_t>(std::upper_bound(live, cmds_.end(), t + kCommandTieTolerance_s, [](double v, const Command& c) { return v < c.t; }) - live);
}

Vec4 CommandHistory::at(double t) const {
  const std::size_t i = after(t);  // the times increase: the one in force is the one before
  return i == 0 ? Vec4::Zero() : cmd(i - 1).u;
}

std::vector<Command> CommandHistory::between(double t0, double t1) const {
  std::vector<Command> out;
  std::size_t cursor = 0;
  between(t0, t1, out, cursor);
  return out;
}

void CommandHistory::between(double t0, double t1, std::vector<Command>& out, std::size_t& cursor) const {
  // The first command not in force at t0: searched for on the first call, then walked to from
  // the last call's.
  if (cursor == 0) cursor = after(t0);
  while (cursor < size() && cmd(cursor).t <= t0 + kCommandTieTolerance_s) ++cursor;
  out.clear();
  for (std::size_t i = cursor; i < size() && cmd(i).t <= t1 - kCommandTieTolerance_s; ++i) out.push_back(cmd(i));
}

Vec4 CommandHistory::delayed(double t, const Vec4& delay_s) const { return Reader(*this, delay_s).delayed(t); }

void CommandHistory::trim(double t, double keep_s) {
  // Keep the newest command older than t - keep_s: it is still in force there.
  while (size() > 1 && cmd(1).t <= t - keep_s) ++head_;
  if (head_ > 64 && 2 * head_ > cmds_.size()) {
    cmds_.erase(cmds_.begin(), cmds_.begin() + static_cast<std::ptrdiff_t>(head_));
    head_ = 0;
  }
}

CommandHistory::Reader::Reader(const CommandHistory& h, const Vec4& delay_s, std::array<bool, 4> axes)
    : h_(h), delay_s_(delay_s), axes_(axes) {
  // An axis with the same delay as an earlier looked-up one (z and yaw, usually) reads the
  // command that one found: the same time, the same command.
  for (std::size_t a = 0; a < 4; ++a)
    for (std::size_t b = 0; b < a && same_as_[a] < 0; ++b)
      if (axes_[a] && axes_[b] && delay_s_(static_cast<int>(b)) == delay_s_(static_cast<int>(a)))
        same_as_[a] = static_cast<int>(b);
}

Vec4 CommandHistory::Reader::delayed(double t) {
  const auto n = static_cast<std::ptrdiff_t>(h_.size());
  Vec4 u = Vec4::Zero();
  for (int a = 0; a < 4; ++a) {
    const auto k = static_cast<std::size_t>(a);
    if (!axes_[k]) continue;
    std::ptrdiff_t& i = next_[k];
    if (same_as_[k] >= 0) {
      i = next_[static_cast<std::size_t>(same_as_[k])];
    } else {
      const double ta = t - delay_s_(a);
      if (i < 0) i = static_cast<std::ptrdiff_t>(h_.after(ta));  // the first lookup searches
      while (i < n && h_.cmd(static_cast<std::size_t>(i)).t <= ta + kCommandTieTolerance_s) ++i;
    }
    u(a) = i == 0 ? 0.0 : h_.cmd(static_cast<std::size_t>(i - 1)).u(a);
  }
  return u;
}

}  // namespace colibri
