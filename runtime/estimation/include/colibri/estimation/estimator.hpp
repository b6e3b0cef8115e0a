// The estimation stage of the flight loop (paper Fig. 7): the Kalman filter as a flight drives
// it. The flight loop and the filter tuning's log replay both drive this one class, so the filter
// that tuning tunes runs the runtime's own cycle.
#pragma once

#include <deque>
#include <optional>
#include <utility>

#include "colibri/core/command_history.hpp"
#include "colibri/core/params.hpp"
#include "colibri/core/types.hpp"
#include "colibri/estimation/filter.hpp"
#include "colibri/estimation/heading_bias.hpp"

namespace colibri::estimation {

struct EstimatorOptions {
  FilterOptions filter;
  /// Correct the navdata yaw by its offset estimated from the mark's heading (HeadingBias) before
  /// the navdata update and the vision's world transform. Off: navdata yaw as reported (the paper).
  bool heading_bias = true;
  void validate() const { filter.validate(); }  ///< throws InputError naming the bad field
};

/// What the estimator keeps, each a window of time: its sizes bound its memory.
struct EstimatorQueues {
  std::size_t filter_history = 0;  ///< navdata cycles kept for late fixes (FilterOptions::history_s)
  std::size_t commands = 0;        ///< commands kept for the delayed inputs
  std::size_t attitudes = 0;       ///< navdata samples kept for the attitude at capture times (1 s)
};

/// The filter, the navdata yaw's heading offset, the commands sent (what the model-based
/// prediction is driven by, each axis at its input delay), the attitude at each image's capture
/// time, and the start-up from the first navdata sample.
class Estimator {
 public:
  /// Throws InputError on a bad filter section (KalmanFilter, HeadingBias).
  Estimator(const FilterParams& fp, const EstimatorOptions& o, const ModelParams& model);

  /// Whether the first navdata sample has come.
  bool started() const { return started_; }
  /// Starts the filter at nav.t: horizontally at p_start_w (m, world; the take-off spot, no fix
  /// yet), at the navdata's height and yaw, moving at its body velocity rotated into the world
  /// frame, with estimation::start_std().
  void start(const NavSample& nav, const Vec2& p_start_w);
  /// One cycle's navdata sample (after start()): kept for the attitude at capture times, its yaw
  /// corrected by the heading offset, and fused under the commands acting on the vehicle now.
  void add_navdata(const NavSample& nav);
  /// The command u sent at time t (s), in force until the next.
  void sent(double t, const Vec4& u);

  /// The newest navdata sample taken at or before t_capture (s), for the camera's attitude; the
  /// newest of all when every kept one (1 s) is later, a zero sample before the first.
  NavSample attitude_at(double t_capture) const;
  /// The navdata yaw corrected by the heading offset (as reported with the option off), rad.
  double corrected_yaw(double nav_yaw) const;
  /// rad: the navdata yaw's offset estimated now (the filter's state when it holds one).
  double heading_offset() const;
  /// The mark's heading (rad, world) seen in an image taken at t_capture, with the navdata yaw
  /// (rad) of that time: fused into the heading offset (with the option on). With the filter's
  /// heading offset state, it is fused with the fix of the same image, the next add_fix; the
  /// scalar estimator gives the state its start (the median of the first headings).
  void add_mark_heading(double t_capture, double nav_yaw, double mark_yaw);
  /// A visual fix, at its capture time with late fusion. Returns whether the gate accepted it.
  bool add_fix(const VisualFix& fix);

  const FilterState& state() const { return filter_.state(); }
  const KalmanFilter& filter() const { return filter_; }
  const HeadingBias& heading() const { return heading_; }
  const CommandHistory& commands() const { return sent_; }
  const EstimatorOptions& options() const { return opt_; }
  EstimatorQueues queues() const { return {filter_.history_size(), sent_.size(), recent_.size()}; }

 private:
  EstimatorOptions opt_;
  FilterParams filter_params_;
  Vec4 delay_s_;
  KalmanFilter filter_;
  HeadingBias heading_;
  CommandHistory sent_;
  std::deque<NavSample> recent_;  // the last second of navdata, for attitudes at capture times
  bool started_ = false;
  bool offset_state_ = false;  // the filter holds the heading offset (FilterParams::heading_offset)
  std::optional<std::pair<double, HeadingMeasurement>> pending_;  // an image's heading, for its fix
};

}  // namespace colibri::estimation
