// The paper's 8-state Kalman filter (section III-A): constant-velocity prediction (6), the navdata
// update (7)-(8) every cycle and the visual update (9)-(10) when a fix arrives; beyond the paper, a
// chi-square gate on fixes, late fixes fused at their capture time, an optional model-based
// prediction with the identified K, and optional states beyond eq. (5) (docs/math.md).
#pragma once

#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include "colibri/core/model.hpp"
#include "colibri/core/params.hpp"
#include "colibri/core/ring.hpp"
#include "colibri/core/types.hpp"

namespace colibri::estimation {

using Mat8 = Eigen::Matrix<double, 8, 8>;

/// The states after eq. (5)'s eight, each on when its FilterParams value is > 0 (docs/math.md): the
/// navdata's body-velocity bias (m/s, body frame), the horizontal disturbance acceleration (m/s^2,
/// world frame: wind, drag error), the vertical one (m/s^2), the navdata altitude's offset (m)
/// and the navdata yaw's offset from the true heading (rad).
enum FilterExtraState : int { kBiasVx = 8, kBiasVy = 9, kDistX = 10, kDistY = 11, kDistZ = 12, kAltOffset = 13, kYawOffset = 14 };
inline constexpr int kFilterStates = 15;
using VecF = Eigen::Matrix<double, kFilterStates, 1>;
using MatF = Eigen::Matrix<double, kFilterStates, kFilterStates>;

/// Estimate at time t: x = [x, y, z, psi, xdot, ydot, zdot, psidot] (eq. (5), world frame; psi
/// wrapped to (-pi, pi]) then the extra states, with the covariance P. A state that is off is
/// neither read nor written: it stays as reset() left it (zero, with zero variance).
struct FilterState {
  double t = 0.0;  ///< s
  VecF x = VecF::Zero();
  MatF P = MatF::Identity();
  Vec8 eq5() const { return x.head<8>(); }
  Mat8 eq5_covariance() const { return P.topLeftCorner<8, 8>(); }
};

/// What the prediction knows of the vehicle: nothing (the paper's constant-velocity model (6), B = 0
/// in its Algorithm 1) or model (3) with the identified K driven by the commands (the B u term).
struct PredictionModel {
  const ModelParams* model = nullptr;  ///< null: constant velocity
  /// The discretizations of the last few dt predicted over: nearly every prediction spans one
  /// navdata period (a late fix's, to its capture time, a part of one), and the discretization's
  /// exponentials cost as much as the state's step.
  mutable DiscretizationCache discretizations{};
};

/// Predicts s forward to time t (t >= s.t) under the constant-velocity model (6) or, with a model,
/// under eq. (3) with the command u_delayed (the command acting on the vehicle now, delays applied).
/// Q per axis from the white-noise-acceleration densities of `f`: q^2 [dt^3/3, dt^2/2; dt^2/2, dt],
/// plus f.position_walk^2 dt on x and y; the extra states that are on add their own.
FilterState predict(const FilterState& s, double t, const FilterParams& f, const PredictionModel& m = {},
                    const Vec4& u_delayed = Vec4::Zero());

/// Outcome of one measurement update.
struct UpdateResult {
  FilterState s;
  double nis = 0.0;        ///< normalized innovation squared, nu^T S^-1 nu
  /// Navdata: the z row's share of nis when z meets no other state (the vertical block's own
  /// S), else NaN. Fixes: 0.
  double vertical_nis = 0.0;
  double log_det_s = 0.0;  ///< log det S, for the innovations' likelihood
  int dof = 0;             ///< its degrees of freedom (measurement dimension)
  bool accepted = true;    ///< false: gated out, s unchanged
};

/// Navdata update of eqs. (7)-(8): z1 = [z, psi, xdot, ydot] with the body velocities rotated into the
/// world frame by the reported yaw. R: the standard deviations of `f`, the velocity block rotated
/// with the body frame. Joseph form; yaw innovation wrapped.
UpdateResult update_navdata(const FilterState& s, const NavSample& nav, const FilterParams& f);

/// What a navdata sample measures, eqs. (7)-(8): z1 = [z, psi, xdot, ydot] (world frame) and its
/// covariance R. It depends on the sample and `f` alone, so a replay makes it once.
struct NavMeasurement {
  Vec4 z = Vec4::Zero();
  Eigen::Matrix<double, 4, 4> r = Eigen::Matrix<double, 4, 4>::Zero();
  /// Which extra states the filter holds (FilterParams::planar_states, vertical_states), and
  /// whether the velocity rows carry the bias and the altitude row the offset.
  bool planar_states = false, vertical_states = false, velocity_bias = false, altitude_offset = false;
  bool yaw_offset = false;  ///< the yaw row measures psi plus the heading offset state
  /// FilterParams::disturbances_only of the filter that made it.
  bool disturbances_only() const { return !velocity_bias && !altitude_offset && !yaw_offset; }
};
NavMeasurement navdata_measurement(const NavSample& nav, const FilterParams& f);
/// update_navdata with the measurement made; `figures` false leaves nis, vertical_nis and log_det_s at 0 (a
/// replay, which needs the state alone).
UpdateResult update_navdata(const FilterState& s, const NavMeasurement& m, bool figures = true);

/// Visual update: the x_w, y_w rows of eqs. (9)-(10) (the other rows of z2 are navdata, fused by
/// update_navdata in the same cycle; fusing them twice would count them twice). With gate_chi2 > 0
/// a fix whose NIS exceeds it is rejected and s returned unchanged.
UpdateResult update_fix(const FilterState& s, const VisualFix& fix, const FilterParams& f, double gate_chi2);

/// A measurement of the heading offset state (kYawOffset): the navdata yaw at an image's capture
/// minus the mark's heading in it (rad), its variance, and a gate in standard deviations (0: none).
struct HeadingMeasurement {
  double z = 0.0;
  double r = 0.0;
  double gate_sigma = 0.0;
};
/// Fuses it into the planar block (the filter's heading offset on, f.heading_offset > 0).
UpdateResult update_heading(const FilterState& s, const HeadingMeasurement& h, const FilterParams& f);

/// The estimate's error against a truth (eq. (5) order) in units of its own covariance: NEES
/// e^T P^-1 e over the 8 states (yaw wrapped), and each state's e_i^2 / P_ii.
struct NormalizedError {
  double nees = 0.0;
  Vec8 per_state = Vec8::Zero();
};
NormalizedError normalized_error(const FilterState& s, const Vec8& truth);

/// The Jacobian d f / d x of model (3)'s derivative (model_derivative, still air) at (x, u) with
/// which the model-based prediction propagates P, written out by hand; dense, for checking.
Mat8 model_jacobian(const Vec8& x, const Vec4& u, const ModelGains<double>& k);

/// One-sigma uncertainty a flight's estimate starts with, eq. (5) order: 0.3 m horizontally (the
/// take-off spot, before the first fix), 0.05 m and 0.05 rad (from the first navdata), 0.1 for
/// each rate.
Vec8 start_std();
/// The extra states' (kBiasVx..kYawOffset): the bias's and the offsets' stationary std, 0.2 m/s^2
/// for a disturbance, f.heading_offset for the heading; 0 for a state that is off.
Eigen::Matrix<double, kFilterStates - 8, 1> extra_start_std(const FilterParams& f);

/// The beyond-the-paper features, each switchable; defaults: all on.
struct FilterOptions {
  /// Chi-square gate on the 2-dof visual innovation (13.8: 0.1 % of consistent fixes rejected).
  double gate_chi2 = 13.8;
  bool gate = true;
  /// After this many fixes in a row gated out, the estimate has lost the mark rather than the mark
  /// being wrong: the position covariance is widened by the innovation and the next fix fused.
  int gate_reset_after = 30;
  /// Fuse a fix at its image's capture time: back to the stored estimate before it, update, then
  /// replay the navdata since. Off: fused as if captured now (the paper).
  bool late_fusion = true;
  double history_s = 0.6;  ///< s of navdata kept for replay (longer-late fixes are fused as current)
  bool model_prediction = true;  ///< use model (3) with K when a model is given
  void validate() const;  ///< throws InputError naming the bad field
};

/// Counters of one filter's life.
struct FilterStats {
  std::uint64_t navdata = 0;
  std::uint64_t fixes = 0;
  std::uint64_t fixes_rejected = 0;  ///< by the gate
  std::uint64_t fixes_too_late = 0;  ///< older than the history: fused as current
  std::uint64_t gate_resets = 0;     ///< times gate_reset_after rejections in a row reopened the gate
  std::uint64_t headings_rejected = 0;  ///< mark headings gated out (the heading offset state on)
};

/// The filter as the flight loop runs it: navdata in time order, fixes whenever they arrive.
class KalmanFilter {
 public:
  /// `model`: identified constants for the model-based prediction (ignored when the option is off
  /// or null). Throws InputError on non-positive standard deviations.
  KalmanFilter(const FilterParams& f, const FilterOptions& o, std::optional<ModelParams> model);
  // Not copyable: the prediction model points at this filter's own copy of the model constants,
  // and a copy's would point into the original.
  KalmanFilter(const KalmanFilter&) = delete;
  KalmanFilter& operator=(const KalmanFilter&) = delete;

  /// Starts from a state known to within `p0_std` (per component, eq. (5) units) at time t; the
  /// extra states at zero, within extra_start_std.
  void reset(double t, const Vec8& x0, const Vec8& p0_std);
  /// Predicts to nav.t under u_delayed (the command acting now) and applies the navdata update.
  void add_navdata(const NavSample& nav, const Vec4& u_delayed = Vec4::Zero());
  /// Fuses a fix (at its capture time when late fusion is on), and with it the heading of the
  /// same image when given (the heading offset state on). Returns whether the fix was accepted.
  bool add_fix(const VisualFix& fix, const std::optional<HeadingMeasurement>& heading = std::nullopt);

  const FilterState& state() const { return s_; }
  const FilterStats& stats() const { return stats_; }
  /// Navdata cycles kept for late fixes (FilterOptions::history_s of them).
  std::size_t history_size() const { return history_.size(); }
  const FilterOptions& options() const { return opt_; }
  /// NIS of the last navdata (4 dof) and visual (2 dof) updates, and log det S of each.
  double last_navdata_nis() const { return nav_nis_; }
  double last_navdata_vertical_nis() const { return nav_vertical_nis_; }  ///< UpdateResult::vertical_nis
  double last_fix_nis() const { return fix_nis_; }
  double last_navdata_log_det_s() const { return nav_logdet_; }
  double last_fix_log_det_s() const { return fix_logdet_; }
  /// sqrt of the larger horizontal position variance, m.
  double position_std() const;
  /// s: the capture time of the newest fix the filter took (none yet: empty). What the safety
  /// times the mark's loss by, whatever the covariance says.
  std::optional<double> last_fix_time() const { return last_fix_t_; }

 private:
  bool fuse_fix(const VisualFix& fix, const std::optional<HeadingMeasurement>& heading);
  UpdateResult with_heading(UpdateResult r, const std::optional<HeadingMeasurement>& heading);
  std::optional<double> last_fix_t_;
  struct Entry {
    FilterState before;  // estimate before this navdata sample's prediction
    NavSample nav;
    NavMeasurement m;  // what it measures, for the replays
    Vec4 u = Vec4::Zero();
  };
  FilterParams f_;
  FilterOptions opt_;
  std::optional<ModelParams> model_;
  PredictionModel pm_;
  FilterState s_;
  Ring<Entry> history_;
  FilterStats stats_;
  double nav_nis_ = 0.0, nav_vertical_nis_ = 0.0, fix_nis_ = 0.0, nav_logdet_ = 0.0, fix_logdet_ = 0.0;
  int rejected_in_a_row_ = 0;
  bool reject(const VisualFix& fix);  // counts a gated fix; true when it reopened the gate and fused it
};

}  // namespace colibri::estimation
