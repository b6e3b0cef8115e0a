// What identification's parts share inside the library: the three groups of model (3) fitted
// apart, the window fitter's interface, the delayed-command walk.
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <string_view>
#include <vector>

#include "colibri/ident/identify.hpp"

namespace colibri::ident {

double median(std::vector<double> v);

/// Whether one of a row's events (joined by "; ") begins with `prefix`: the flight runtime's
/// "hover:" and "resume:" bound the stretches its safety flew in the firmware's hover.
bool runtime_event(std::string_view events, std::string_view prefix);

// The command of `axis` in force at each of a segment's samples shifted back by `shift_s` (s),
// read along the log's timeline by one walk.
void delayed_commands(const Segment& s, double shift_s, int axis, std::vector<double>& out);

/// Throws InputError naming a row without commands, or (unless opt.force) a log whose times step
/// by less than half their period (arrival times, not a sampling clock).
void check_commands_and_clock(const std::vector<FlightLog>& logs, const IdentOptions& opt);
/// Throws InputError naming an axis the segments do not excite.
/// Per axis (u_vx, u_vy, u_z, u_yaw), why its command does not excite it over the segments, the
/// whole sentence of the error ("ident: axis u_z is not excited ..."); empty: it is excited.
std::array<std::string, 4> excitation_problems(const std::vector<Segment>& segs, const IdentOptions& opt);

enum class Group { kHorizontal, kZ, kYaw };
/// Whether group g is fitted by prediction error with a noise model (z and yaw, with `disturbance`).
inline bool noise_modelled(Group g, const IdentOptions& opt) { return opt.disturbance && g != Group::kHorizontal; }
// Windows the delay search fits (the whole logs when they hold fewer): 30 windows of 2 s are a
// minute of flight, enough to place a delay within a few samples; the choice is then checked
// on many more.
inline constexpr std::size_t kSearchWindows = 30;
// Logs that hold fewer plain windows than this are cut into windows kOverlap times as many,
// overlapping (window_fitter.cpp).
inline constexpr std::size_t kOverlapBelow = 30;
inline constexpr std::size_t kOverlap = 3;
// Up to this many samples of delay, the search tries every one.
inline constexpr int kEveryDelayUpTo = 24;
inline constexpr int kParams[3] = {4, 2, 2};
// Free initial state per window that Ceres sees (horizontal: velocity; z, yaw: rate), and the
// per-window terms that enter the residuals linearly and additively, eliminated in closed form
// inside each evaluation (variable projection: the same minimum and the same marginal covariance
// of k, with narrower Jets): horizontal, a body-frame velocity offset; z, the start height; yaw,
// the start heading and a drift rate.
inline constexpr int kStates[3] = {2, 1, 1};
inline constexpr int kEliminated[3] = {2, 1, 2};
inline constexpr int kFirstK[3] = {0, 4, 6};
// The constants' bounds in the fit (K > 0 for every gain and damping of model (2)).
inline constexpr double kKLower = 1e-4, kKUpper = 1e3;

struct Fit {
  std::array<double, 4> k{};
  double cost = 0.0;
  std::array<double, 2> axis_cost{};  // the cost's share of each axis (horizontal: body x, y)
  std::array<double, 16> cov{};  // row-major covariance of k (size kParams^2)
  bool cov_ok = false;
  std::size_t residuals = 0;
};

// Multiple-shooting fits of one group's constants over windows cut from the segments
// (window_fitter.cpp). `lanes`: which of the group's axes are fitted (the horizontal pair: body x,
// body y); the other's constants are held where each solve's k0 puts them.
class GroupFitter {
 public:
  GroupFitter(Group g, const std::vector<Segment>& segs, const IdentOptions& opt, double period, std::size_t n_win,
              std::array<bool, 2> lanes = {true, true});
  ~GroupFitter();
  GroupFitter(const GroupFitter&) = delete;
  GroupFitter& operator=(const GroupFitter&) = delete;
  std::size_t windows() const;
  // One Ceres solve with the given delays (samples) over every `stride`-th window, from constants
  // k0 and each window's last initial state. With `covariance`, also the constants' covariance.
  Fit solve(const std::array<int, 2>& delay, const std::array<double, 4>& k0, std::size_t stride, int max_iter, bool covariance);
  // Robust weights from the residuals of the last fit at `delay` over all windows.
  void reweight(const Fit& f, const std::array<int, 2>& delay);

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

/// The delays (samples, per axis of the group: the horizontal pair, or z or yaw twice) at which
/// the group fits best, searched from constants k0 up to max_delay samples for the lanes searched;
/// a lane not searched stays at its `held` delay. f is left as the fit at those delays over the
/// checking windows (delay_search.cpp).
std::array<int, 2> search_delays(GroupFitter& fitter, Group g, const std::array<double, 4>& k0, int max_delay, Fit& f,
                                 std::array<bool, 2> searched = {true, true}, std::array<int, 2> held = {0, 0});

}  // namespace colibri::ident
