// Identification of model (2)/(3): K1..K8 and per-axis input delays from logged flights, by output
// error with multiple shooting, fitted with Ceres over the same step functions the simulator flies
// (docs/ident.md).
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "colibri/core/command_history.hpp"
#include "colibri/core/flight_log.hpp"
#include "colibri/core/params.hpp"

namespace colibri::ident {

enum class Loss { kNone, kHuber, kCauchy };
/// Parses none, huber or cauchy; throws InputError naming the flag otherwise.
Loss parse_loss(const std::string& name);

struct IdentOptions {
  double window_s = 2.0;       ///< s, multiple-shooting window (0.5 to 2 s)
  double delay_max_s = 0.3;    ///< s, delays are searched over [0, delay_max_s] at the sample period
  Loss loss = Loss::kHuber;    ///< robust loss on each sample's normalized residual
  double loss_scale = 3.0;     ///< in standard deviations of the channel's noise
  double min_command_std = 0.02;  ///< excitation check: std of the command over all logs
  double min_level_step = 0.05;   ///< excitation check: a move of the command to a new level, at least this
  int min_level_changes = 4;      ///< excitation check: such moves over all logs (a pulse is two)
  double gap_factor = 1.5;     ///< fitting: a step longer than gap_factor x the median period is a gap,
  double gap_min_s = 0.2;      ///< s, and on a jittered clock (over 1 % of steps that long) also longer than this
  /// The logs start from a hover: no command before a log's first row (a pulse test's first
  /// pulse is its first row). Otherwise the first row's command is taken as already in force.
  bool from_hover = false;
  double eval_gap_s = 0.5;     ///< figures and plots: the free run steps across gaps up to this long
  Vec8 k_start = paper_model().K;  ///< where the fit of K1..K8 starts (the paper's values)
  /// Fit logs whose times look like arrival times (steps under half the period), which are
  /// otherwise refused; the caller also writes what refusal_reasons would refuse.
  bool force = false;
  /// z and yaw by prediction error: the output error seen through a noise model fitted with the
  /// constants (docs/ident.md), over their own windows and segments (noise_cut). For the air's
  /// wander inside the firmware's loops, and for closed-loop flights whose commands answer it.
  bool disturbance = false;
  double noise_window_s = 4.0;  ///< s, the z and yaw windows with `disturbance` (horizontal: window_s)
  /// The axes to identify (u_vx, u_vy, u_z, u_yaw): each must be excited. None: every axis the logs
  /// excite, the others skipped with a warning. Skipped axes keep `keep`'s constants and delays (vx
  /// and vy are one fit of eq. (3)'s horizontal pair, one of them then held at `keep`'s).
  std::optional<std::array<bool, 4>> axes;
  ModelParams keep = *default_params().model;
  void validate() const;       ///< throws InputError naming the bad option
};

/// "vx,vy,z,yaw" (any of them, at least one) into IdentOptions::axes; else InputError.
std::array<bool, 4> parse_axes(const std::string& list);

/// One uninterrupted stretch of a log (no gap longer than asked for inside).
struct Segment {
  std::string source;          ///< log file it comes from
  /// The whole log's commands; before its first row, that row's command is taken as in force.
  std::shared_ptr<const CommandHistory> commands;
  std::vector<double> t;       ///< s
  std::vector<Vec4> u;         ///< command in force from t
  std::vector<Vec2> v_b;       ///< m/s, reported body-frame velocity
  std::vector<Vec2> v_w;       ///< m/s, the same rotated by the reported yaw (eq. (7))
  std::vector<double> z;       ///< m
  std::vector<double> yaw;     ///< rad, unwrapped
};

/// How logs are cut into segments.
struct SegmentCut {
  double max_gap_s = 0.0;        ///< s, a step longer is a gap; 0: gap_factor and min_gap_s decide
  double gap_factor = 1.5;       ///< a step longer than this many median periods is a gap,
  double min_gap_s = 0.0;        ///< s, and on a jittered clock (over 1 % of steps that long) longer than this
  int lost_max = 0;              ///< packets lost in a row (the link group's sequence) that end no segment
  std::size_t min_samples = 10;  ///< shorter segments are dropped
  bool from_hover = false;       ///< before a log's first row, no command (else its first row's)
};
/// The cut the fit uses, and the one its figures and plots use (across gaps up to eval_gap_s).
SegmentCut fit_cut(const IdentOptions& opt);
/// The cut of z and yaw with `disturbance`: fit_cut, with one lost sample (a step of up to 2.5
/// periods, one packet lost) stepped over rather than ending a segment. The noise model's filter
/// starts afresh in every segment, and at 200 Hz a link loses a packet about once a second.
SegmentCut noise_cut(const IdentOptions& opt);
SegmentCut figures_cut(const IdentOptions& opt);

/// Cuts logs into segments at gaps, where packets were lost (the link group's sequence numbers),
/// and around rows whose drone is not airborne (its state: take-off, landing, landed).
std::vector<Segment> make_segments(const std::vector<FlightLog>& logs, const SegmentCut& cut);

/// Fit figures of one channel on a set of flights.
struct ChannelFigures {
  double nrmse_fit_pct = 0.0;  ///< 100 (1 - |y - y_hat| / |y - mean(y)|), free run over each segment
  double vaf_pct = 0.0;        ///< 100 (1 - var(y - y_hat) / var(y)), same free run
  /// z and yaw only (both integrate): the same figures of a simulation restarted from the
  /// measured state every 10 s.
  double fit_10s_pct = 0.0;
  double vaf_10s_pct = 0.0;
  bool has_10s = false;
};

/// Channels in order vx, vy (body frame), z, yaw.
using Figures = std::array<ChannelFigures, 4>;

/// A segment a fit used: its log and its stretch of time.
struct SegmentUse {
  std::string source;
  double t0 = 0.0, t1 = 0.0;  ///< s
  std::size_t samples = 0;
};

struct IdentResult {
  ModelParams model;                     ///< K1..K8 and delays
  std::array<double, 8> sigma_K{};       ///< one-sigma uncertainty of each K, from Ceres' covariance (kept axes: keep's)
  Figures train;                         ///< figures on the training flights
  std::vector<std::string> warnings;     ///< ill-conditioning and similar, one line each
  std::size_t samples = 0;               ///< samples used
  std::size_t windows = 0;               ///< multiple-shooting windows per axis
  std::size_t noise_windows = 0;         ///< with `disturbance`: z's and yaw's windows (0 without)
  std::vector<SegmentUse> segments;      ///< what the fit used
  /// Why the fit is not to be trusted, found while fitting: a constant left at its start value
  /// with no covariance, or stopped at the fit's bound (refusal_reasons adds the figures').
  std::vector<std::string> doubts;
  /// Per axis (vx, vy, z, yaw): identified here, or skipped (its constants and delay are the
  /// options' `keep`).
  std::array<bool, 4> identified{true, true, true, true};
  /// model with sigma_K set: what a parameter file's `model` section records.
  ModelParams model_with_sigma() const;
};

/// Fits the model to the logs. Throws InputError when an axis is not excited (naming it and what is
/// missing) or the logs hold too little data.
IdentResult identify(const std::vector<FlightLog>& logs, const IdentOptions& opt);

/// Why a model is not to be written: the fit's doubts, and a negative fit % of any axis on the
/// training logs or on the validation logs (the model explains less than their mean). Empty: fine.
std::vector<std::string> refusal_reasons(const IdentResult& r, const std::optional<Figures>& validation);

/// Free-run simulation of the identified model driven by a segment's commands, from its first
/// measured state: body-frame vx, vy, z and unwrapped yaw per sample (for figures and plots).
struct Simulated {
  std::vector<Vec2> v_b;
  std::vector<double> z;
  std::vector<double> yaw;
};
Simulated simulate_segment(const Segment& s, const ModelParams& m);

/// Figures of a model on flights (for `--validate`); segments as made with eval_gap_s.
Figures evaluate(const std::vector<Segment>& segments, const ModelParams& m);

/// The figures a parameter file's `meta` records of an identification: fit_pct_train_<axis>,
/// fit_pct_validate_<axis> and the 10 s fits, per axis vx, vy, z, yaw.
std::vector<std::pair<std::string, double>> meta_figures(const IdentResult& r, const std::optional<Figures>& validation);

}  // namespace colibri::ident
