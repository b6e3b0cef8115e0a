// The paper's Kalman filter with gating, late-fix fusion and model-based prediction (filter.hpp).
#include "colibri/estimation/filter.hpp"

#include <array>
#include <cmath>
#include <string>

#include <Eigen/Dense>

#include "colibri/core/angles.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/model.hpp"

namespace colibri::estimation {

namespace {

// Jacobian A = d f / d x of model (3)'s derivative at (x, u) (model.hpp's model_derivative, still
// air). Of its 64 entries only 12 can be non-zero: d(position)/d(rate) = I, and the rows of the
// rates below (the velocity block couples the axes through the heading when K2 != K4). The
// constant-velocity model (6) is the same with every one of these zero.
struct Jacobian {
  double xd_psi = 0, xd_xd = 0, xd_yd = 0;  // row xdot: columns psi, xdot, ydot
  double yd_psi = 0, yd_xd = 0, yd_yd = 0;  // row ydot
  double zd_zd = 0, psid_psid = 0;
};

Jacobian model_jacobian(const Vec8& x, const Vec4& u, const ModelGains<double>& k) {
  const double c = std::cos(x(kPsi)), s = std::sin(x(kPsi));
  const double vxb = c * x(kXDot) + s * x(kYDot), vyb = -s * x(kXDot) + c * x(kYDot);
  const double axb = k(0) * u(0) - k(1) * vxb, ayb = k(2) * u(1) - k(3) * vyb;
  const double axw = c * axb - s * ayb, ayw = s * axb + c * ayb;
  Jacobian a;
  a.xd_xd = -k(1) * c * c - k(3) * s * s;
  a.xd_yd = (k(3) - k(1)) * c * s;
  a.yd_xd = (k(3) - k(1)) * c * s;
  a.yd_yd = -k(1) * s * s - k(3) * c * c;
  // d v_b / d psi = [vyb, -vxb]
  a.xd_psi = -ayw - c * k(1) * vyb - s * k(3) * vxb;
  a.yd_psi = axw - s * k(1) * vyb + c * k(3) * vxb;
  a.zd_zd = -k(5);
  a.psid_psid = -k(7);
  return a;
}

// A m, row by row over A's non-zeros (a dense 8x8 product costs several times as much); row-major
// so that each row is contiguous.
using RowMat8 = Eigen::Matrix<double, 8, 8, Eigen::RowMajor>;
RowMat8 times_jacobian(const Jacobian& a, const RowMat8& m) {
  RowMat8 out;
  out.topRows<4>() = m.bottomRows<4>();
  out.row(kXDot) = a.xd_psi * m.row(kPsi) + a.xd_xd * m.row(kXDot) + a.xd_yd * m.row(kYDot);
  out.row(kYDot) = a.yd_psi * m.row(kPsi) + a.yd_xd * m.row(kXDot) + a.yd_yd * m.row(kYDot);
  out.row(kZDot) = a.zd_zd * m.row(kZDot);
  out.row(kPsiDot) = a.psid_psid * m.row(kPsiDot);
  return out;
}

// Joseph-form update for a measurement of the states idx (H has one 1 per row, at column idx[i]:
// every row of eqs. (8) and (10) is such a selection); nu is the innovation. The products exploit
// that selection (H P is M rows of P, (I - K H) A is A - K times M rows of A) and are coefficient-
// based: at these sizes Eigen's blocked matrix product spends most of its time packing.
template <int M>
UpdateResult joseph_update(const FilterState& s, const std::array<int, M>& idx, const Eigen::Matrix<double, M, 1>& nu,
                           const Eigen::Matrix<double, M, M>& r, double gate_chi2, bool figures = true) {
  UpdateResult out;
  out.s = s;
  out.dof = M;
  Eigen::Matrix<double, M, 8> hp;  // H P
  for (int i = 0; i < M; ++i) hp.row(i) = s.P.row(idx[i]);
  Eigen::Matrix<double, M, M> S = r;  // H P H^T + R
  for (int j = 0; j < M; ++j) S.col(j) += hp.col(idx[j]);
  // S is at most 4x4 and symmetric positive definite (R > 0): Eigen's closed-form fixed-size
  // inverse is exact enough and several times cheaper than a factorization's triangular solves.
  const Eigen::Matrix<double, M, M> s_inv = S.inverse();
  if (figures || gate_chi2 > 0.0) out.nis = nu.dot(s_inv * nu);
  if (figures) out.log_det_s = std::log(S.determinant());
  if (gate_chi2 > 0.0 && !(out.nis <= gate_chi2)) {
    out.accepted = false;
    return out;
  }
  const Eigen::Matrix<double, 8, M> K = hp.transpose().lazyProduct(s_inv);  // P H^T S^-1 (P symmetric)
  out.s.x = s.x + K.lazyProduct(nu);
  out.s.x(kPsi) = wrap_angle(out.s.x(kPsi));
  // (I - K H) P (I - K H)^T + K R K^T
  Mat8 a = s.P - K.lazyProduct(hp);  // (I - K H) P
  Eigen::Matrix<double, 8, M> ah;    // A H^T: the columns idx of A
  for (int i = 0; i < M; ++i) ah.col(i) = a.col(idx[i]);
  const Eigen::Matrix<double, 8, M> ah_kr = ah - K.lazyProduct(r);  // A H^T - K R
  out.s.P = a - ah_kr.lazyProduct(K.transpose());
  out.s.P = 0.5 * (out.s.P + out.s.P.transpose());
  return out;
}

}  // namespace

FilterState predict(const FilterState& s, double t, const FilterParams& f, const PredictionModel& m,
                    const Vec4& u_delayed) {
  const double dt = t - s.t;
  if (!(dt > 0.0)) return s;
  FilterState out;
  out.t = t;
  Jacobian a;
  if (m.model) {
    // Model (3), the same step function the simulator's linear plant flies.
    if (dt != m.cached_dt || m.model != m.cached_for) {
      m.cached = model_discretization<double>(m.model->K, dt);
      m.cached_dt = dt;
      m.cached_for = m.model;
    }
    out.x = model_step<double>(s.x, u_delayed, m.cached, Vec2::Zero());
    a = model_jacobian(s.x, u_delayed, m.model->K);
  } else {
    // Eq. (6): constant velocity.
    out.x = s.x;
    for (int i = 0; i < 4; ++i) out.x(i) += dt * s.x(i + 4);
  }
  out.x(kPsi) = wrap_angle(out.x(kPsi));
  // White-noise acceleration per axis (x, y, z, yaw).
  Mat8 Q = Mat8::Zero();
  for (int i = 0; i < 4; ++i) {
    const double q2 = f.process_accel(i) * f.process_accel(i);
    Q(i, i) = q2 * dt * dt * dt / 3.0;
    Q(i, i + 4) = Q(i + 4, i) = q2 * dt * dt / 2.0;
    Q(i + 4, i + 4) = q2 * dt;
  }
  Q(kX, kX) += f.position_walk * f.position_walk * dt;
  Q(kY, kY) += f.position_walk * f.position_walk * dt;
  // F = I + G with G = A dt + A^2 dt^2 / 2 (the second-order transition; exact for eq. (6), where
  // A^2 = 0). F P F^T = P + G P + (G P)^T + G (G P)^T, P symmetric.
  const auto times_g = [&](const RowMat8& p) -> RowMat8 {
    const RowMat8 am = times_jacobian(a, p);
    return dt * am + (0.5 * dt * dt) * times_jacobian(a, am);
  };
  const RowMat8 p0 = s.P;
  const RowMat8 gp = times_g(p0);
  const RowMat8 pgt = gp.transpose();
  out.P = p0 + gp + pgt + times_g(pgt) + Q;
  out.P = 0.5 * (out.P + out.P.transpose());
  return out;
}

NavMeasurement navdata_measurement(const NavSample& nav, const FilterParams& f) {
  NavMeasurement m;
  const Vec2 v_w = rotate_yaw(nav.yaw, Vec2(nav.vx_b, nav.vy_b));  // eq. (7)
  m.z << nav.z, nav.yaw, v_w(0), v_w(1);
  m.r(0, 0) = f.meas_z * f.meas_z;
  m.r(1, 1) = f.meas_yaw * f.meas_yaw;
  // Body-frame velocity noise seen in the world frame: R(psi) diag(sx^2, sy^2) R(psi)^T.
  const double c = std::cos(nav.yaw), sn = std::sin(nav.yaw);
  Eigen::Matrix2d rot;
  rot << c, -sn, sn, c;
  const Eigen::Matrix2d rb = Eigen::Vector2d(f.meas_vx * f.meas_vx, f.meas_vy * f.meas_vy).asDiagonal();
  m.r.block<2, 2>(2, 2) = rot * rb * rot.transpose();
  return m;
}

UpdateResult update_navdata(const FilterState& s, const NavMeasurement& m, bool figures) {
  const std::array<int, 4> h{kZ, kPsi, kXDot, kYDot};  // the rows of eq. (8)
  const Vec4 nu(m.z(0) - s.x(kZ), wrap_angle(m.z(1) - s.x(kPsi)), m.z(2) - s.x(kXDot), m.z(3) - s.x(kYDot));
  return joseph_update<4>(s, h, nu, m.r, 0.0, figures);
}

UpdateResult update_navdata(const FilterState& s, const NavSample& nav, const FilterParams& f) {
  return update_navdata(s, navdata_measurement(nav, f));
}

UpdateResult update_fix(const FilterState& s, const VisualFix& fix, const FilterParams& f, double gate_chi2) {
  const std::array<int, 2> h{kX, kY};  // rows 1-2 of eq. (10)
  const Vec2 nu(fix.x_w - s.x(kX), fix.y_w - s.x(kY));
  const Eigen::Matrix2d r = Eigen::Vector2d(f.meas_vis_x * f.meas_vis_x, f.meas_vis_y * f.meas_vis_y).asDiagonal();
  return joseph_update<2>(s, h, nu, r, gate_chi2);
}

Vec8 start_std() { return (Vec8() << 0.3, 0.3, 0.05, 0.05, 0.1, 0.1, 0.1, 0.1).finished(); }

void FilterOptions::validate() const {
  if (gate && !(gate_chi2 > 0.0)) throw InputError("filter options: gate_chi2 must be > 0, got " + std::to_string(gate_chi2));
  if (!(history_s >= 0.0)) throw InputError("filter options: history_s must be >= 0, got " + std::to_string(history_s));
  if (gate_reset_after < 1) throw InputError("filter options: gate_reset_after must be >= 1");
}

KalmanFilter::KalmanFilter(const FilterParams& f, const FilterOptions& o, std::optional<ModelParams> model)
    : f_(f), opt_(o), model_(std::move(model)) {
  opt_.validate();
  const double sd[] = {f.meas_z, f.meas_yaw, f.meas_vx, f.meas_vy, f.meas_vis_x, f.meas_vis_y};
  for (double v : sd)
    if (!(v > 0.0)) throw InputError("filter: every measurement standard deviation must be > 0");
  for (int i = 0; i < 4; ++i)
    if (!(f.process_accel(i) > 0.0)) throw InputError("filter: process_accel must be > 0 on every axis");
  if (!(f.position_walk >= 0.0)) throw InputError("filter: position_walk must be >= 0");
  if (opt_.model_prediction && model_) pm_.model = &*model_;
}

void KalmanFilter::reset(double t, const Vec8& x0, const Vec8& p0_std) {
  s_.t = t;
  s_.x = x0;
  s_.x(kPsi) = wrap_angle(s_.x(kPsi));
  s_.P = p0_std.cwiseProduct(p0_std).asDiagonal();
  history_.clear();
}

void KalmanFilter::add_navdata(const NavSample& nav, const Vec4& u_delayed) {
  const NavMeasurement m = navdata_measurement(nav, f_);
  if (opt_.late_fusion) {
    history_.push_back({s_, nav, m, u_delayed});
    while (!history_.empty() && nav.t - history_.front().nav.t > opt_.history_s) history_.pop_front();
  }
  const UpdateResult r = update_navdata(predict(s_, nav.t, f_, pm_, u_delayed), m);
  s_ = r.s;
  nav_nis_ = r.nis;
  nav_logdet_ = r.log_det_s;
  ++stats_.navdata;
}

bool KalmanFilter::add_fix(const VisualFix& fix) {
  ++stats_.fixes;
  const double gate = opt_.gate ? opt_.gate_chi2 : 0.0;
  // Oldest stored sample after the capture: everything from it on is replayed.
  std::size_t k = history_.size();
  if (opt_.late_fusion && !history_.empty() && fix.t_capture < s_.t) {
    if (fix.t_capture < history_.front().before.t) {
      ++stats_.fixes_too_late;
    } else {
      k = 0;
      while (k < history_.size() && history_[k].nav.t <= fix.t_capture) ++k;
    }
  }
  if (k == history_.size()) {
    // As if captured now (the paper's way, or a fix from the future of the last navdata).
    const UpdateResult r = update_fix(predict(s_, std::max(s_.t, fix.t_capture), f_, pm_, history_.empty() ? Vec4::Zero() : history_.back().u), fix, f_, gate);
    fix_nis_ = r.nis;
    fix_logdet_ = r.log_det_s;
    if (!r.accepted) return reject(fix);
    s_ = r.s;
    rejected_in_a_row_ = 0;
    return true;
  }
  // Back to the estimate before sample k, forward to the capture time, update, then replay.
  const Entry& e = history_[k];
  const UpdateResult r = update_fix(predict(e.before, fix.t_capture, f_, pm_, e.u), fix, f_, gate);
  fix_nis_ = r.nis;
  fix_logdet_ = r.log_det_s;
  if (!r.accepted) return reject(fix);
  rejected_in_a_row_ = 0;
  FilterState s = r.s;
  for (std::size_t j = k; j < history_.size(); ++j) {
    history_[j].before = s;
    s = update_navdata(predict(s, history_[j].nav.t, f_, pm_, history_[j].u), history_[j].m, false).s;
  }
  s_ = s;
  return true;
}

bool KalmanFilter::reject(const VisualFix& fix) {
  ++stats_.fixes_rejected;
  if (!opt_.gate || ++rejected_in_a_row_ < opt_.gate_reset_after) return false;
  // Lost, not misled: widen the position covariance by the innovation and fuse the fix now.
  rejected_in_a_row_ = 0;
  ++stats_.gate_resets;
  const double ex = fix.x_w - s_.x(kX), ey = fix.y_w - s_.x(kY);
  s_.P(kX, kX) += ex * ex;
  s_.P(kY, kY) += ey * ey;
  s_ = update_fix(s_, fix, f_, 0.0).s;
  history_.clear();  // the stored estimates are the lost ones
  return true;
}

double KalmanFilter::position_std() const { return std::sqrt(std::max(s_.P(kX, kX), s_.P(kY, kY))); }

}  // namespace colibri::estimation
