// Filter tuning over logs with NLopt (filter_tuning.hpp).
#include "colibri/tuning/filter_tuning.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "colibri/core/angles.hpp"
#include "colibri/core/error.hpp"
#include "nlopt_search.hpp"

namespace colibri::tuning {

namespace {

// The tuned values as pointers into FilterParams, in filter_tuning_values() order.
std::array<double*, kTunedValues> fields(FilterParams& f) {
  return {&f.process_accel(0), &f.process_accel(1), &f.process_accel(2), &f.process_accel(3), &f.position_walk,
          &f.meas_z,           &f.meas_yaw,         &f.meas_vx,          &f.meas_vy,          &f.meas_vis_x,
          &f.meas_vis_y,       &f.velocity_bias,    &f.disturbance_xy,   &f.disturbance_z,    &f.altitude_offset};
}

// The extra states' values (filter_tuning_values() from here on): a state the file has off stays
// off, and is neither searched nor bounded in meta.
constexpr std::size_t kFirstState = 11;

}  // namespace

const std::array<TunedValue, kTunedValues>& filter_tuning_values() {
  static const std::array<TunedValue, kTunedValues> v = {{{"process_accel.x", 0.01, 30.0},
                                                {"process_accel.y", 0.01, 30.0},
                                                {"process_accel.z", 0.01, 30.0},
                                                {"process_accel.yaw", 0.01, 30.0},
                                                {"position_walk", 1e-4, 1.0},
                                                {"measurement.z", 1e-3, 1.0},
                                                {"measurement.yaw", 1e-4, 0.5},
                                                {"measurement.vx", 1e-3, 1.0},
                                                {"measurement.vy", 1e-3, 1.0},
                                                {"measurement.vis_x", 1e-3, 1.0},
                                                {"measurement.vis_y", 1e-3, 1.0},
                                                {"states.velocity_bias", 1e-4, 0.3},
                                                {"states.disturbance_xy", 1e-3, 3.0},
                                                {"states.disturbance_z", 1e-3, 3.0},
                                                {"states.altitude_offset", 1e-4, 0.3}}};
  return v;
}

Objective parse_objective(const std::string& s) {
  if (s == "truth") return Objective::kTruth;
  if (s == "nll") return Objective::kNll;
  throw InputError("--objective: unknown objective \"" + s + "\" (expected truth or nll)");
}

void FilterTuningOptions::validate() const {
  derivative_free_algorithm(algorithm);
  if (max_evaluations < 1) throw InputError("tune filter: max_evaluations must be >= 1");
  if (!(relative_tolerance > 0)) throw InputError("tune filter: relative_tolerance must be > 0");
  if (!(consistency_weight >= 0) || !std::isfinite(consistency_weight))
    throw InputError("tune filter: --consistency-weight must be a finite number >= 0, got " + std::to_string(consistency_weight));
  if (!(state_weight >= 0) || !std::isfinite(state_weight))
    throw InputError("tune filter: --state-weight must be a finite number >= 0, got " + std::to_string(state_weight));
}

ReplayFigures replay(const std::vector<FlightLog>& logs, const Params& p, const estimation::EstimatorOptions& fo) {
  const ModelParams& model = require_section(p.model, p, "model", "filter replay");
  const FilterParams& fp = require_section(p.filter, p, "filter", "filter replay");
  ReplayFigures out;
  out.has_truth = !logs.empty();
  for (const auto& l : logs) out.has_truth = out.has_truth && l.groups.gt;
  ConsistencyAccumulator nav{4}, fix{2}, nees{8}, nav_z{1}, nav_planar{3};
  double se_pos = 0, se_z = 0, se_yaw = 0, sum_z = 0, sum_yaw = 0, se_vel = 0, se_nav_vel = 0, se_nav_z = 0, sum_nav_z = 0, nll = 0;
  std::size_t n = 0, updates = 0;
  Vec8 ratio = Vec8::Zero();
  const double log2pi = std::log(2.0 * std::numbers::pi);
  for (const FlightLog& log : logs) {
    if (log.rows.empty()) continue;
    // The runtime's own estimation stage, driven as fly() drives it: each fix's mark heading (the
    // `vis_yaw` column) into the heading offset before the fix, as the flight loop does. A log
    // without them (older logs, imports, geometric fixes) leaves the offset at zero, the navdata
    // yaw as reported.
    estimation::EstimatorOptions o = fo;
    // Without the commands (an imported navdata-only capture) the model has nothing to predict
    // from: the paper's constant-velocity prediction instead.
    if (std::any_of(log.rows.begin(), log.rows.end(), [](const LogRow& r) { return !r.has_u; })) o.filter.model_prediction = false;
    estimation::Estimator est(fp, o, model);
    const estimation::KalmanFilter& kf = est.filter();
    const LogRow& r0 = log.rows.front();
    // Where the flight started: its first estimate (the take-off spot), else the origin.
    est.start(r0.nav, r0.has_est ? Vec2(r0.est(0), r0.est(1)) : Vec2::Zero());
    for (const LogRow& r : log.rows) {
      if (r.has_vis) {
        if (r.vis_yaw) est.add_mark_heading(r.vis.t_capture, est.attitude_at(r.vis.t_capture).yaw, *r.vis_yaw);
        est.add_fix(r.vis);
        fix.add(kf.last_fix_nis());
        // Gated fixes count too: otherwise a tiny visual noise, which gates every fix out, would
        // look likely.
        nll += 0.5 * (kf.last_fix_nis() + kf.last_fix_log_det_s() + 2 * log2pi);
        ++updates;
      }
      est.add_navdata(r.nav);
      est.sent(r.t, r.u);
      nav.add(kf.last_navdata_nis());
      nav_z.add(kf.last_navdata_vertical_nis());
      nav_planar.add(kf.last_navdata_nis() - kf.last_navdata_vertical_nis());
      nll += 0.5 * (kf.last_navdata_nis() + kf.last_navdata_log_det_s() + 4 * log2pi);
      ++updates;
      if (r.has_gt) {
        const Vec8 x = kf.state().eq5();
        Vec8 e = x - r.gt;
        e(kPsi) = wrap_angle(e(kPsi));
        se_pos += e.head<2>().squaredNorm();
        se_z += e(kZ) * e(kZ);
        se_yaw += e(kPsi) * e(kPsi);
        sum_yaw += e(kPsi);
        sum_z += e(kZ);
        const double e_nav_z = r.nav.z - r.gt(kZ);
        sum_nav_z += e_nav_z;
        se_nav_z += e_nav_z * e_nav_z;
        const Vec2 v_true_b = rotate_yaw<double>(-r.gt(kPsi), Vec2(r.gt(kXDot), r.gt(kYDot)));
        se_vel += (rotate_yaw<double>(-x(kPsi), Vec2(x(kXDot), x(kYDot))) - v_true_b).squaredNorm();
        se_nav_vel += (Vec2(r.nav.vx_b, r.nav.vy_b) - v_true_b).squaredNorm();
        const estimation::NormalizedError ne = estimation::normalized_error(kf.state(), r.gt);
        nees.add(ne.nees);
        ratio += ne.per_state;
        ++n;
      }
    }
  }
  if (n > 0) {
    const double dn = static_cast<double>(n);
    auto rms = [&](double se) { return std::sqrt(se / dn); };
    // sqrt(mean(e^2) - mean(e)^2): the RMSE less the error's mean
    auto unbiased = [&](double se, double sum) { return std::sqrt(std::max(0.0, se / dn - (sum / dn) * (sum / dn))); };
    out.position_rmse = rms(se_pos);
    out.z_rmse = rms(se_z);
    out.yaw_rmse = rms(se_yaw);
    out.yaw_rmse_unbiased = unbiased(se_yaw, sum_yaw);
    out.z_rmse_unbiased = unbiased(se_z, sum_z);
    out.navdata_z_rmse_unbiased = unbiased(se_nav_z, sum_nav_z);
    out.velocity_rmse = rms(se_vel);
    out.navdata_velocity_rmse = rms(se_nav_vel);
    out.navdata_z_rmse = rms(se_nav_z);
    out.state_error_ratio = ratio / dn;
  }
  out.has_fixes = fix.get().n > 0;
  out.nll = updates ? nll / static_cast<double>(updates) : 0.0;
  out.nav_nis = nav.get();
  out.fix_nis = fix.get();
  out.nees = nees.get();
  out.nav_z_nis = nav_z.get();
  out.nav_planar_nis = nav_planar.get();
  return out;
}

double planar_consistency_penalty(const ReplayFigures& r) {
  if (r.nav_planar_nis.n == 0 || r.fix_nis.n == 0 || !(r.nav_planar_nis.mean > 0) || !(r.fix_nis.mean > 0)) return 0.0;
  // The planar scale puts the navdata's planar rows at their 3 dof; the fixes then sit at 2 / rho.
  const double rho = (r.nav_planar_nis.mean / r.nav_planar_nis.dof) / (r.fix_nis.mean / r.fix_nis.dof);
  const double slack = kPlanarRatioSlack * std::log(r.fix_nis.mean_hi / r.fix_nis.dof);
  const double d = std::abs(std::log(rho)) - slack;
  return d > 0.0 ? d * d : 0.0;
}

double state_consistency_penalty(const ReplayFigures& r) {
  if (!r.has_truth || r.nees.n == 0) return 0.0;
  double sum = 0.0;
  for (int i = 0; i < 8; ++i) {
    const double l = std::log(std::max(r.state_error_ratio(i), 1e-12));
    sum += l * l;
  }
  return sum / 8.0;
}

double cost(const ReplayFigures& r, Objective o, double consistency_weight, double state_weight) {
  if (o == Objective::kNll) return r.nll;
  const double states = state_weight > 0.0 ? state_weight * state_consistency_penalty(r) : 0.0;
  if (!r.has_fixes) return 1.0 * r.velocity_rmse + r.z_rmse_unbiased + 1.0 * r.yaw_rmse_unbiased + states;  // m/s at 1 s, m, rad at 1 m/rad
  return r.position_rmse + r.z_rmse + 1.0 * r.yaw_rmse  // m, m, rad at 1 m/rad
         + consistency_weight * planar_consistency_penalty(r) + states;
}

BlockScales consistency_scales(const ReplayFigures& r) {
  BlockScales s;
  if (r.nav_z_nis.n > 0 && r.nav_z_nis.mean > 0) s.vertical = r.nav_z_nis.mean / r.nav_z_nis.dof;
  if (r.nav_planar_nis.n > 0 && r.nav_planar_nis.mean > 0) s.planar = r.nav_planar_nis.mean / r.nav_planar_nis.dof;
  return s;
}

FilterParams scaled(FilterParams f, const BlockScales& s) {
  const double v = std::sqrt(s.vertical), h = std::sqrt(s.planar);  // on standard deviations
  f.process_accel(2) *= v;
  f.meas_z *= v;
  f.disturbance_z *= v;
  f.altitude_offset *= v;
  // The heading offset state's walk and the mark heading's noise are not scaled: no calibrated
  // NIS sees the headings, and scaled with the planar block they gate out true ones (the eight
  // then diverged, docs/tuning.md). With that state on, a scale is then not exactly neutral.
  for (int a : {0, 1, 3}) f.process_accel(a) *= h;
  for (double* sd : {&f.position_walk, &f.meas_yaw, &f.meas_vx, &f.meas_vy, &f.meas_vis_x, &f.meas_vis_y, &f.velocity_bias,
                     &f.disturbance_xy})
    *sd *= h;
  return f;
}

FilterTuningResult tune_filter(const std::vector<FlightLog>& logs, const Params& p, const FilterTuningOptions& o) {
  o.validate();
  const FilterParams& start = require_section(p.filter, p, "filter", "tune filter");
  require_section(p.model, p, "model", "tune filter");
  if (logs.empty()) throw InputError("tune filter: no logs");
  throw_if_invalid(start.validate(), p.source + ": filter");
  if (o.objective == Objective::kTruth)
    for (const auto& l : logs)
      if (!l.groups.gt) throw InputError(l.source + ": the truth objective needs gt_* columns (use --objective nll)");
  const auto& vals = filter_tuning_values();
  FilterTuningResult res;
  // Without a visual fix in the logs, nothing observes the fixes' deviations or the position's
  // walk (only a fix measures position): they keep their values.
  bool any_fix = false;
  for (const auto& l : logs)
    for (const LogRow& r : l.rows) any_fix = any_fix || r.has_vis;
  std::vector<std::size_t> free;  // indices into vals of the values searched
  FilterParams f0 = start;
  const auto start_values = fields(f0);
  for (std::size_t i = 0; i < vals.size(); ++i) {
    const std::string name = vals[i].name;
    if (i >= kFirstState && *start_values[i] == 0.0) continue;  // off, and stays so
    if (!any_fix && (name == "position_walk" || name.rfind("measurement.vis_", 0) == 0 || name == "states.velocity_bias"))
      res.held.push_back(name);
    else
      free.push_back(i);
  }
  std::vector<double> x(free.size()), lo(free.size()), hi(free.size());
  auto ptr = fields(f0);
  for (std::size_t j = 0; j < free.size(); ++j) {
    lo[j] = std::log(vals[free[j]].lo);
    hi[j] = std::log(vals[free[j]].hi);
    x[j] = std::clamp(std::log(*ptr[free[j]]), lo[j], hi[j]);
  }
  auto held_back = [&](FilterParams& f) {  // the held values, as they started
    auto fp = fields(f);
    auto sp = fields(f0);
    for (std::size_t i = 0; i < vals.size(); ++i)
      if (std::find(free.begin(), free.end(), i) == free.end()) *fp[i] = *sp[i];
  };
  auto candidate = [&](const std::vector<double>& v) {
    FilterParams f = start;
    auto fp = fields(f);
    for (std::size_t j = 0; j < v.size(); ++j) *fp[free[j]] = std::exp(v[j]);
    return f;
  };
  const estimation::EstimatorOptions fo;
  Params q = p;
  auto run = [&](const FilterParams& f) {
    q.filter = f;
    ++res.replays;
    return replay(logs, q, fo);
  };
  // With the truth objective the scales follow from each replay's innovations (consistency_scales):
  // a candidate is its ratios, flown at the scales its own innovations give, so that the fixes'
  // gate, which does not scale, sees it as it will fly. A scale moves the estimates only through
  // the gate and the start's covariance, which it leaves as it was: each pass nears the fixed point.
  auto calibrate = [&](FilterParams& f, ReplayFigures& r, int passes) {
    for (int i = 0; i < passes && o.objective == Objective::kTruth; ++i) {
      f = scaled(f, consistency_scales(r));
      held_back(f);
      r = run(f);
    }
  };
  auto eval = [&](const std::vector<double>& v) {
    FilterParams f = candidate(v);
    ++res.evaluations;
    ReplayFigures r = run(f);
    calibrate(f, r, 1);
    const double c = cost(r, o.objective, o.consistency_weight, o.state_weight);
    return std::isfinite(c) ? c : 1e30;
  };
  res.before = replay(logs, p, fo);
  res.cost_before = cost(res.before, o.objective, o.consistency_weight, o.state_weight);
  nlopt::opt opt(derivative_free_algorithm(o.algorithm), static_cast<unsigned>(x.size()));
  opt.set_lower_bounds(lo);
  opt.set_upper_bounds(hi);
  opt.set_maxeval(o.max_evaluations);
  opt.set_xtol_rel(o.relative_tolerance);
  minimize(opt, x, eval);
  FilterParams tuned = candidate(x);
  res.after = run(tuned);
  calibrate(tuned, res.after, kCalibrationPasses);
  res.tuned = tuned;
  res.cost_after = cost(res.after, o.objective, o.consistency_weight, o.state_weight);
  return res;
}

Validation validate_filter(const std::vector<FlightLog>& logs, const Params& p, const FilterTuningResult& r) {
  Params tuned = p;
  tuned.filter = r.tuned;
  return {replay(logs, p, estimation::EstimatorOptions{}), replay(logs, tuned, estimation::EstimatorOptions{})};
}

std::vector<std::pair<std::string, double>> meta_figures(const FilterTuningResult& r, const FilterTuningOptions& o,
                                                         const std::optional<Validation>& held_out) {
  auto f = tuning_figures(r.evaluations, r.cost_before, r.cost_after);
  if (o.objective == Objective::kTruth) f.emplace_back("consistency_weight", o.consistency_weight);
  if (o.objective == Objective::kTruth && o.state_weight > 0.0) f.emplace_back("state_weight", o.state_weight);
  f.emplace_back("navdata_nis_mean_after", r.after.nav_nis.mean);
  f.emplace_back("fix_nis_mean_after", r.after.fix_nis.mean);
  auto rmses = [&](const std::string& prefix, const ReplayFigures& before, const ReplayFigures& after) {
    if (!before.has_truth) return;
    f.emplace_back(prefix + "z_rmse_before", before.z_rmse);
    f.emplace_back(prefix + "z_rmse_after", after.z_rmse);
    f.emplace_back(prefix + "z_error_std_before", before.z_rmse_unbiased);
    f.emplace_back(prefix + "z_error_std_after", after.z_rmse_unbiased);
    f.emplace_back(prefix + "velocity_rmse_before", before.velocity_rmse);
    f.emplace_back(prefix + "velocity_rmse_after", after.velocity_rmse);
    f.emplace_back(prefix + "navdata_z_rmse", before.navdata_z_rmse);
    f.emplace_back(prefix + "navdata_z_error_std", before.navdata_z_rmse_unbiased);
    f.emplace_back(prefix + "navdata_velocity_rmse", before.navdata_velocity_rmse);
  };
  rmses("", r.before, r.after);
  if (held_out) rmses("validate_", held_out->before, held_out->after);
  FilterParams tuned = r.tuned;
  const auto values = fields(tuned);
  for (std::size_t i = 0; i < kTunedValues; ++i) {
    if (i >= kFirstState && *values[i] == 0.0) continue;
    const TunedValue& v = filter_tuning_values()[i];
    f.emplace_back(std::string("bound_lo_") + v.name, v.lo);
    f.emplace_back(std::string("bound_hi_") + v.name, v.hi);
  }
  return f;
}

}  // namespace colibri::tuning
