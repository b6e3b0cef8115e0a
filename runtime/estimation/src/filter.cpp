// The paper's Kalman filter with gating, late-fix fusion and model-based prediction (filter.hpp).
#include "colibri/estimation/filter.hpp"

#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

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
  // The extra states: each disturbance adds to its rate's derivative (1, in every block that holds
  // it), the bias and the offset decay (-1/tau, 0 when off), the disturbances walk (or, z's with
  // a time constant, decay too).
  double bias_bias = 0, offset_offset = 0, dist_z_dist_z = 0;
};

// -1/tau of a Gauss-Markov state that is on, else 0.
double decay(double std, double tau) { return std > 0.0 ? -1.0 / tau : 0.0; }
// The vertical disturbance's: 0 while it walks.
double dist_z_decay(const FilterParams& f) {
  return f.disturbance_z_time > 0.0 ? decay(f.disturbance_z, f.disturbance_z_time) : 0.0;
}

void add_extra(Jacobian& a, const FilterParams& f) {
  a.bias_bias = decay(f.velocity_bias, f.velocity_bias_time);
  a.offset_offset = decay(f.altitude_offset, f.altitude_offset_time);
  a.dist_z_dist_z = dist_z_decay(f);
}

Jacobian sparse_jacobian(const Vec8& x, const Vec4& u, const ModelGains<double>& k) {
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

// The covariance's blocks. z and zdot meet no other state: model (3)'s z row is K5 u_z - K6 zdot
// alone, Q is per axis, and no measurement's noise couples z to another channel (R's z row is
// diagonal). A P that starts block-diagonal in {x, y, psi, xdot, ydot, psidot} and {z, zdot} stays
// so through every prediction and update, and the filter's products then run over a 6x6 and a 2x2
// block: about half the arithmetic of the whole 8x8, which a late fix's replay repeats 20 times.
// The extra states keep the split: the velocity bias and the horizontal disturbance meet only the
// planar block's rates and the velocity rows, the vertical disturbance and the altitude offset only
// z's. A filter with none of them runs the blocks of eq. (5) alone, the arithmetic of before; one
// with the disturbances alone (what the controller cancels) runs blocks of those alone, whose
// navdata rows stay selections.
template <int N>
struct Block {
  std::array<int, N> states;             // the block's state indices, ascending
  std::array<int, kFilterStates> at;     // each state's place in the block, -1 when not in it
};
constexpr Block<8> kWhole{{kX, kY, kZ, kPsi, kXDot, kYDot, kZDot, kPsiDot}, {0, 1, 2, 3, 4, 5, 6, 7, -1, -1, -1, -1, -1, -1, -1}};
constexpr Block<kFilterStates> kWholeExtra{{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14},
                                           {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14}};
constexpr Block<6> kPlanar{{kX, kY, kPsi, kXDot, kYDot, kPsiDot}, {0, 1, -1, 2, 3, 4, -1, 5, -1, -1, -1, -1, -1, -1, -1}};
constexpr Block<11> kPlanarExtra{{kX, kY, kPsi, kXDot, kYDot, kPsiDot, kBiasVx, kBiasVy, kDistX, kDistY, kYawOffset},
                                 {0, 1, -1, 2, 3, 4, -1, 5, 6, 7, 8, 9, -1, -1, 10}};
constexpr Block<2> kVertical{{kZ, kZDot}, {-1, -1, 0, -1, -1, -1, 1, -1, -1, -1, -1, -1, -1, -1, -1}};
constexpr Block<4> kVerticalExtra{{kZ, kZDot, kDistZ, kAltOffset}, {-1, -1, 0, -1, -1, -1, 1, -1, -1, -1, -1, -1, 2, 3, -1}};
constexpr Block<8> kPlanarDist{{kX, kY, kPsi, kXDot, kYDot, kPsiDot, kDistX, kDistY}, {0, 1, -1, 2, 3, 4, -1, 5, -1, -1, 6, 7, -1, -1, -1}};
constexpr Block<3> kVerticalDist{{kZ, kZDot, kDistZ}, {-1, -1, 0, -1, -1, -1, 1, -1, -1, -1, -1, -1, 2, -1, -1}};

// The planar and the vertical block a filter runs (which extra states it holds).
template <int NP, const Block<NP>& BP, int NV, const Block<NV>& BV, int NW, const Block<NW>& BW>
struct Layout {
  static constexpr int np = NP, nv = NV, nw = NW;
  static constexpr const Block<NP>& planar = BP;
  static constexpr const Block<NV>& vertical = BV;
  static constexpr const Block<NW>& whole = BW;
  /// Every navdata row selects one state: no bias, altitude offset or heading offset in the blocks.
  static constexpr bool selection = BP.at[kBiasVx] < 0 && BP.at[kYawOffset] < 0 && BV.at[kAltOffset] < 0;
};
// The layout of the states that are on; `disturbances_only`: no extra state but the disturbances.
template <class Fn>
decltype(auto) with_layout(bool planar_extra, bool vertical_extra, bool disturbances_only, Fn&& fn) {
  if (disturbances_only && planar_extra && vertical_extra)
    return fn(Layout<8, kPlanarDist, 3, kVerticalDist, kFilterStates, kWholeExtra>{});
  if (disturbances_only && planar_extra) return fn(Layout<8, kPlanarDist, 2, kVertical, kFilterStates, kWholeExtra>{});
  if (disturbances_only && vertical_extra) return fn(Layout<6, kPlanar, 3, kVerticalDist, kFilterStates, kWholeExtra>{});
  if (planar_extra && vertical_extra) return fn(Layout<11, kPlanarExtra, 4, kVerticalExtra, kFilterStates, kWholeExtra>{});
  if (planar_extra) return fn(Layout<11, kPlanarExtra, 2, kVertical, kFilterStates, kWholeExtra>{});
  if (vertical_extra) return fn(Layout<6, kPlanar, 4, kVerticalExtra, kFilterStates, kWholeExtra>{});
  return fn(Layout<6, kPlanar, 2, kVertical, 8, kWhole>{});
}
// The layout of the states f holds, or of those a measurement m was made for.
template <class Fn>
decltype(auto) with_layout(const FilterParams& f, Fn&& fn) {
  return with_layout(f.planar_states(), f.vertical_states(), f.disturbances_only(), std::forward<Fn>(fn));
}
template <class Fn>
decltype(auto) with_layout(const NavMeasurement& m, Fn&& fn) {
  return with_layout(m.planar_states, m.vertical_states, m.disturbances_only(), std::forward<Fn>(fn));
}

// Whether P has no covariance between the planar and the vertical block, so that each can be
// predicted and updated on its own.
template <class L>
bool separable(const MatF& p) {
  for (int i : L::planar.states)
    for (int j : L::vertical.states)
      if (p(i, j) != 0.0 || p(j, i) != 0.0) return false;
  return true;
}

template <int N>
using BlockMat = Eigen::Matrix<double, N, N>;
template <int N>
using RowBlockMat = Eigen::Matrix<double, N, N, Eigen::RowMajor>;

template <int N, const Block<N>& B, typename Out>
void gather(const MatF& p, Out& out) {
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) out(i, j) = p(B.states[i], B.states[j]);
}
template <int N, const Block<N>& B, typename In>
void scatter(const In& in, MatF& p) {
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) p(B.states[i], B.states[j]) = in(i, j);
}

// A m over a block, row by row over A's non-zeros (a dense product costs several times as much);
// row-major so that each row is contiguous. A block holds every state its rows of A read.
template <int N, const Block<N>& B>
RowBlockMat<N> times_jacobian(const Jacobian& a, const RowBlockMat<N>& m) {
  constexpr const std::array<int, kFilterStates>& at = B.at;
  RowBlockMat<N> out;
  for (int i = 0; i < 4; ++i)  // d(position)/d(rate) = I
    if (at[i] >= 0) out.row(at[i]) = m.row(at[i + 4]);
  if constexpr (at[kXDot] >= 0) {
    out.row(at[kXDot]) = a.xd_psi * m.row(at[kPsi]) + a.xd_xd * m.row(at[kXDot]) + a.xd_yd * m.row(at[kYDot]);
    out.row(at[kYDot]) = a.yd_psi * m.row(at[kPsi]) + a.yd_xd * m.row(at[kXDot]) + a.yd_yd * m.row(at[kYDot]);
  }
  if constexpr (at[kZDot] >= 0) out.row(at[kZDot]) = a.zd_zd * m.row(at[kZDot]);
  if constexpr (at[kPsiDot] >= 0) out.row(at[kPsiDot]) = a.psid_psid * m.row(at[kPsiDot]);
  if constexpr (at[kDistX] >= 0) {
    out.row(at[kXDot]) += m.row(at[kDistX]);
    out.row(at[kYDot]) += m.row(at[kDistY]);
    out.row(at[kDistX]).setZero();
    out.row(at[kDistY]).setZero();
  }
  if constexpr (at[kBiasVx] >= 0) {
    out.row(at[kBiasVx]) = a.bias_bias * m.row(at[kBiasVx]);
    out.row(at[kBiasVy]) = a.bias_bias * m.row(at[kBiasVy]);
  }
  if constexpr (at[kYawOffset] >= 0) out.row(at[kYawOffset]).setZero();
  if constexpr (at[kDistZ] >= 0) {
    out.row(at[kZDot]) += m.row(at[kDistZ]);
    out.row(at[kDistZ]) = a.dist_z_dist_z * m.row(at[kDistZ]);
  }
  if constexpr (at[kAltOffset] >= 0) out.row(at[kAltOffset]) = a.offset_offset * m.row(at[kAltOffset]);
  return out;
}

// A block of F P F^T + Q over dt, F = I + G with G = A dt + A^2 dt^2 / 2 (the second-order
// transition; exact for eq. (6), where A^2 = 0): F P F^T = P + G P + (G P)^T + G (G P)^T, P
// symmetric. Q from the white-noise-acceleration densities per axis, plus the position walk.
template <int N, const Block<N>& B>
void propagate(const MatF& p_in, const Jacobian& a, double dt, const FilterParams& f, MatF& p_out) {
  constexpr const std::array<int, kFilterStates>& at = B.at;
  RowBlockMat<N> q = RowBlockMat<N>::Zero();
  for (int i = 0; i < 4; ++i) {
    if (at[i] < 0) continue;
    const double q2 = f.process_accel(i) * f.process_accel(i);
    q(at[i], at[i]) = q2 * dt * dt * dt / 3.0;
    q(at[i], at[i + 4]) = q(at[i + 4], at[i]) = q2 * dt * dt / 2.0;
    q(at[i + 4], at[i + 4]) = q2 * dt;
  }
  for (int i : {kX, kY})
    if (at[i] >= 0) q(at[i], at[i]) += f.position_walk * f.position_walk * dt;
  // The extra states: a Gauss-Markov state's 2 sigma^2 dt / tau, a walk's q^2 dt (0 when off).
  if constexpr (at[kBiasVx] >= 0) {
    const double qb = f.velocity_bias > 0.0 ? 2.0 * f.velocity_bias * f.velocity_bias * dt / f.velocity_bias_time : 0.0;
    q(at[kBiasVx], at[kBiasVx]) = q(at[kBiasVy], at[kBiasVy]) = qb;
  }
  if constexpr (at[kDistX] >= 0) q(at[kDistX], at[kDistX]) = q(at[kDistY], at[kDistY]) = f.disturbance_xy * f.disturbance_xy * dt;
  if constexpr (at[kYawOffset] >= 0)
    q(at[kYawOffset], at[kYawOffset]) = f.heading_offset > 0.0 ? f.yaw_bias_walk * f.yaw_bias_walk * dt : 0.0;
  if constexpr (at[kDistZ] >= 0) q(at[kDistZ], at[kDistZ]) = f.disturbance_z * f.disturbance_z * dt;
  if constexpr (at[kAltOffset] >= 0)
    q(at[kAltOffset], at[kAltOffset]) =
        f.altitude_offset > 0.0 ? 2.0 * f.altitude_offset * f.altitude_offset * dt / f.altitude_offset_time : 0.0;
  const auto times_g = [&](const RowBlockMat<N>& m) -> RowBlockMat<N> {
    const RowBlockMat<N> am = times_jacobian<N, B>(a, m);
    return dt * am + (0.5 * dt * dt) * times_jacobian<N, B>(a, am);
  };
  RowBlockMat<N> p0;
  gather<N, B>(p_in, p0);
  const RowBlockMat<N> gp = times_g(p0);
  const RowBlockMat<N> pgt = gp.transpose();
  const RowBlockMat<N> p1 = p0 + gp + pgt + times_g(pgt) + q;
  scatter<N, B>(RowBlockMat<N>(0.5 * (p1 + p1.transpose())), p_out);
}

// x + K nu and the Joseph form (I - K H) P (I - K H)^T + K R K^T of a block's update, given H P,
// S^-1 and `a_ht`, which makes A H^T from A = (I - K H) P. Coefficient-based products: at these
// sizes Eigen's blocked matrix product spends most of its time packing.
template <int N, const Block<N>& B, int M, typename AHt>
void apply_gain(const BlockMat<N>& p, const Eigen::Matrix<double, M, N>& hp, const Eigen::Matrix<double, M, M>& s_inv,
                const Eigen::Matrix<double, M, 1>& nu, const Eigen::Matrix<double, M, M>& r, const AHt& a_ht,
                FilterState& out) {
  const Eigen::Matrix<double, N, M> k = hp.transpose().lazyProduct(s_inv);  // P H^T S^-1 (P symmetric)
  const Eigen::Matrix<double, N, 1> dx = k.lazyProduct(nu);
  for (int i = 0; i < N; ++i) out.x(B.states[i]) += dx(i);
  const BlockMat<N> a = p - k.lazyProduct(hp);  // (I - K H) P
  const Eigen::Matrix<double, N, M> ah_kr = a_ht(a) - k.lazyProduct(r);  // A H^T - K R
  const BlockMat<N> pn = a - ah_kr.lazyProduct(k.transpose());
  scatter<N, B>(BlockMat<N>(0.5 * (pn + pn.transpose())), out.P);
}

// The part of a measurement update that falls in one block: M of its states, idx (block-local; H
// has one 1 per row, at column idx[i]: every row of eqs. (8) and (10) is such a selection), their
// innovation nu and noise r. The products exploit the selection (H P is M rows of P, A H^T is M
// columns of A).
template <int N, const Block<N>& B, int M>
struct BlockUpdate {
  std::array<int, M> idx;
  Eigen::Matrix<double, M, 1> nu;
  Eigen::Matrix<double, M, M> r;
  BlockMat<N> p;                  // the block of P
  Eigen::Matrix<double, M, N> hp;  // H P
  Eigen::Matrix<double, M, M> s;  // H P H^T + R
  Eigen::Matrix<double, M, M> s_inv;

  // `states`: the measured state indices.
  BlockUpdate(const MatF& p_full, const std::array<int, M>& states, const Eigen::Matrix<double, M, 1>& nu_,
              const Eigen::Matrix<double, M, M>& r_)
      : nu(nu_), r(r_) {
    for (int i = 0; i < M; ++i) idx[i] = B.at[states[i]];
    gather<N, B>(p_full, p);
    for (int i = 0; i < M; ++i) hp.row(i) = p.row(idx[i]);
    s = r;
    for (int j = 0; j < M; ++j) s.col(j) += hp.col(idx[j]);
    // S is at most 4x4 and symmetric positive definite (R > 0): Eigen's closed-form fixed-size
    // inverse is exact enough and several times cheaper than a factorization's triangular solves.
    s_inv = s.inverse();
  }
  double nis() const { return nu.dot(s_inv * nu); }
  void apply(FilterState& out) const {
    apply_gain<N, B, M>(p, hp, s_inv, nu, r, [&](const BlockMat<N>& a) {
      Eigen::Matrix<double, N, M> ah;
      for (int i = 0; i < M; ++i) ah.col(i) = a.col(idx[i]);
      return ah;
    }, out);
  }
};

// The same with H's rows sums of a few states: the extra states make the navdata rows sums
// (velocity plus the rotated bias, height plus the offset). `h_full`: H's rows over every state;
// the block's columns are used, each row over its non-zeros alone (3 or 4 of the planar block's
// 11 columns: a dense H P costs three times as much).
template <int N, const Block<N>& B, int M>
struct DenseBlockUpdate {
  Eigen::Matrix<double, M, N> h;
  std::array<std::array<int, N>, M> nz{};  // per row, the block columns where H is not zero
  std::array<int, M> nnz{};
  Eigen::Matrix<double, M, 1> nu;
  Eigen::Matrix<double, M, M> r;
  BlockMat<N> p;
  Eigen::Matrix<double, M, N> hp;
  Eigen::Matrix<double, M, M> s;
  Eigen::Matrix<double, M, M> s_inv;

  DenseBlockUpdate(const MatF& p_full, const Eigen::Matrix<double, M, kFilterStates>& h_full,
                   const Eigen::Matrix<double, M, 1>& nu_, const Eigen::Matrix<double, M, M>& r_)
      : nu(nu_), r(r_) {
    for (int j = 0; j < N; ++j) h.col(j) = h_full.col(B.states[j]);
    for (int i = 0; i < M; ++i)
      for (int j = 0; j < N; ++j)
        if (h(i, j) != 0.0) nz[i][nnz[i]++] = j;
    gather<N, B>(p_full, p);
    for (int i = 0; i < M; ++i) hp.row(i) = rows_of(p, i);
    s = r;
    for (int i = 0; i < M; ++i)
      for (int j = 0; j < M; ++j)
        for (int k = 0; k < nnz[j]; ++k) s(i, j) += hp(i, nz[j][k]) * h(j, nz[j][k]);
    s_inv = s.inverse();
  }
  // Row i of H m (m symmetric: also column i of m H^T).
  Eigen::Matrix<double, 1, N> rows_of(const BlockMat<N>& m, int i) const {
    Eigen::Matrix<double, 1, N> out = h(i, nz[i][0]) * m.row(nz[i][0]);
    for (int k = 1; k < nnz[i]; ++k) out += h(i, nz[i][k]) * m.row(nz[i][k]);
    return out;
  }
  double nis() const { return nu.dot(s_inv * nu); }
  void apply(FilterState& out) const {
    apply_gain<N, B, M>(p, hp, s_inv, nu, r, [&](const BlockMat<N>& a) -> Eigen::Matrix<double, N, M> {
      Eigen::Matrix<double, N, M> ah;
      for (int i = 0; i < M; ++i) {
        ah.col(i) = h(i, nz[i][0]) * a.col(nz[i][0]);
        for (int k = 1; k < nnz[i]; ++k) ah.col(i) += h(i, nz[i][k]) * a.col(nz[i][k]);
      }
      return ah;
    }, out);
  }
};

// An update's figures without its state: the in-place updates return them.
struct UpdateFigures {
  double nis = 0.0, vertical_nis = 0.0, log_det_s = 0.0;
  int dof = 0;
  bool accepted = true;
};
// Applies the update's parts (one per block, their S together block-diagonal) to s, in place: NIS
// and log det S add over the parts. With gate_chi2 > 0 an update whose NIS exceeds it is not
// applied. The flight's navdata cycle then copies no 15x15 P (each part holds its own block of P,
// taken before any is applied).
template <typename... Parts>
UpdateFigures update_in_place(FilterState& s, double gate_chi2, bool figures, const Parts&... parts) {
  UpdateFigures out;
  out.dof = (0 + ... + static_cast<int>(parts.nu.size()));
  if (figures || gate_chi2 > 0.0) out.nis = (0.0 + ... + parts.nis());
  if (figures) out.log_det_s = std::log((1.0 * ... * parts.s.determinant()));
  if (gate_chi2 > 0.0 && !(out.nis <= gate_chi2)) {
    out.accepted = false;
    return out;
  }
  (parts.apply(s), ...);
  s.x(kPsi) = wrap_angle(s.x(kPsi));
  return out;
}
// A copy of s updated by `in_place` (FilterState& -> UpdateFigures), with its figures: one copy of s.
template <class Fn>
UpdateResult updated_copy(const FilterState& s, Fn&& in_place) {
  UpdateResult out{s};
  const UpdateFigures f = in_place(out.s);
  out.nis = f.nis;
  out.vertical_nis = f.vertical_nis;
  out.log_det_s = f.log_det_s;
  out.dof = f.dof;
  out.accepted = f.accepted;
  return out;
}
template <typename... Parts>
UpdateResult update(const FilterState& s, double gate_chi2, bool figures, const Parts&... parts) {
  return updated_copy(s, [&](FilterState& x) { return update_in_place(x, gate_chi2, figures, parts...); });
}

// The state x predicted dt > 0 ahead (psi wrapped), and in `a` the Jacobian at x (all zero for
// eq. (6) but the extra states').
VecF predicted_state(const VecF& x, double dt, const FilterParams& f, const PredictionModel& m, const Vec4& u_delayed,
                     Jacobian& a) {
  VecF out = x;
  const Vec8 x8 = x.head<8>();
  const bool dist_xy = f.disturbance_xy > 0.0, dist_z = f.disturbance_z > 0.0;
  // A decaying d_z pushes the rate by its mean over the step (F's second-order term).
  const double d_z_mean = x(kDistZ) * (1.0 + 0.5 * dt * dist_z_decay(f));
  if (m.model) {
    // Model (3), the same step function the simulator's linear plant flies. A disturbance d enters
    // it as the air that gives it (disturbance_input).
    const ModelGains<double>& k = m.model->K;
    Vec2 wind_w = Vec2::Zero();
    Vec4 u = u_delayed;
    if (dist_xy || dist_z) {
      const DisturbanceInput d = disturbance_input(x(kPsi), Vec2(x(kDistX), x(kDistY)), d_z_mean, k);
      if (dist_xy) wind_w = d.wind_w;
      if (dist_z) u(2) += d.u_z;
    }
    out.head<8>() = model_step<double>(x8, u, m.discretizations.get(k, dt), wind_w);
    a = sparse_jacobian(x8, u_delayed, k);
  } else {
    // Eq. (6): constant velocity (plus the disturbances' accelerations).
    for (int i = 0; i < 4; ++i) out(i) += dt * x(i + 4);
    if (dist_xy)
      for (int i : {0, 1}) {
        out(i) += 0.5 * dt * dt * x(kDistX + i);
        out(i + 4) += dt * x(kDistX + i);
      }
    if (dist_z) {
      out(kZ) += 0.5 * dt * dt * x(kDistZ);
      out(kZDot) += dt * d_z_mean;
    }
  }
  add_extra(a, f);
  // The Gauss-Markov states decay by the same second-order transition as their covariance.
  const auto step = [dt](double k) { return 1.0 + k * dt + 0.5 * k * k * dt * dt; };
  if (f.velocity_bias > 0.0) out.segment<2>(kBiasVx) *= step(a.bias_bias);
  if (f.altitude_offset > 0.0) out(kAltOffset) *= step(a.offset_offset);
  if (dist_z) out(kDistZ) *= step(a.dist_z_dist_z);
  out(kPsi) = wrap_angle(out(kPsi));
  return out;
}

// The innovation of eq. (8)'s rows z, psi (wrapped), xdot, ydot.
Vec4 navdata_innovation(const VecF& x, const NavMeasurement& m) {
  return Vec4(m.z(0) - x(kZ), wrap_angle(m.z(1) - x(kPsi)), m.z(2) - x(kXDot), m.z(3) - x(kYDot));
}

// With extra states: the rows of eq. (8) as they are then, h(x) = [z + offset, psi, v_w + R(psi)
// b_b], their H over every state, and the innovation z - h(x).
struct ExtraNavRows {
  Eigen::Matrix<double, 4, kFilterStates> h = Eigen::Matrix<double, 4, kFilterStates>::Zero();
  Vec4 nu = Vec4::Zero();
};
ExtraNavRows extra_navdata_rows(const VecF& x, const NavMeasurement& m) {
  ExtraNavRows out;
  out.nu = navdata_innovation(x, m);
  out.h(0, kZ) = out.h(1, kPsi) = out.h(2, kXDot) = out.h(3, kYDot) = 1.0;
  if (m.altitude_offset) {
    out.h(0, kAltOffset) = 1.0;
    out.nu(0) -= x(kAltOffset);
  }
  if (m.yaw_offset) {
    out.h(1, kYawOffset) = 1.0;
    out.nu(1) = wrap_angle(out.nu(1) - x(kYawOffset));
  }
  if (m.velocity_bias) {
    const double c = std::cos(x(kPsi)), sn = std::sin(x(kPsi)), bx = x(kBiasVx), by = x(kBiasVy);
    out.nu(2) -= c * bx - sn * by;
    out.nu(3) -= sn * bx + c * by;
    out.h(2, kBiasVx) = c;
    out.h(2, kBiasVy) = -sn;
    out.h(3, kBiasVx) = sn;
    out.h(3, kBiasVy) = c;
    out.h(2, kPsi) = -sn * bx - c * by;  // d R(psi) b / d psi
    out.h(3, kPsi) = c * bx - sn * by;
  }
  return out;
}

// The planar block's part of the navdata update: eq. (8)'s rows psi, xdot, ydot of the innovation
// nu (all four rows) and of m's noise. With extra states, `rows` (extra_navdata_rows) gives them.
template <class L>
auto planar_navdata_part(const MatF& p, const Vec4& nu, const NavMeasurement& m, const ExtraNavRows* rows) {
  if constexpr (L::selection) {
    return BlockUpdate<L::np, L::planar, 3>(p, {kPsi, kXDot, kYDot}, nu.tail<3>(), m.r.bottomRightCorner<3, 3>());
  } else {
    return DenseBlockUpdate<L::np, L::planar, 3>(p, rows->h.bottomRows<3>(), rows->nu.tail<3>(),
                                                 m.r.bottomRightCorner<3, 3>());
  }
}

// One navdata cycle (predict to t under u, fuse m) on the planar block of s alone, in place; the
// vertical block of s is left as it is, stale. A late fix's replay needs no more when P is
// separable and m's z row uncoupled (navdata_measurement's always is): the fix moves no vertical
// state or covariance, so the stored estimates' vertical blocks stay right.
template <class L>
void planar_cycle(FilterState& s, double t, const FilterParams& f, const PredictionModel& pm, const Vec4& u,
                  const NavMeasurement& m) {
  const double dt = t - s.t;
  if (dt > 0.0) {
    Jacobian a;
    const VecF x = predicted_state(s.x, dt, f, pm, u, a);
    for (int i : L::planar.states) s.x(i) = x(i);
    propagate<L::np, L::planar>(s.P, a, dt, f, s.P);  // reads the block before it writes it
    s.t = t;
  }
  if constexpr (L::selection) {
    planar_navdata_part<L>(s.P, navdata_innovation(s.x, m), m, nullptr).apply(s);
  } else {
    const ExtraNavRows rows = extra_navdata_rows(s.x, m);
    planar_navdata_part<L>(s.P, rows.nu, m, &rows).apply(s);
  }
  s.x(kPsi) = wrap_angle(s.x(kPsi));
}

// Copies the planar block's states and covariance from `from` into `to`.
template <class L>
void copy_planar(const FilterState& from, FilterState& to) {
  for (int i : L::planar.states) {
    to.x(i) = from.x(i);
    for (int j : L::planar.states) to.P(i, j) = from.P(i, j);
  }
}

// predict(), in place: each block's propagate reads its block before it writes it, and the
// blocks do not overlap.
void predict_in_place(FilterState& s, double t, const FilterParams& f, const PredictionModel& m, const Vec4& u_delayed) {
  const double dt = t - s.t;
  if (!(dt > 0.0)) return;
  Jacobian a;
  const VecF x = predicted_state(s.x, dt, f, m, u_delayed, a);
  with_layout(f, [&](auto l) {
    using L = decltype(l);
    // Separable, the covariance between the blocks is zero and stays so; the states of neither
    // block (extra states that are off) keep theirs.
    if (separable<L>(s.P)) {
      propagate<L::np, L::planar>(s.P, a, dt, f, s.P);
      propagate<L::nv, L::vertical>(s.P, a, dt, f, s.P);
    } else {
      propagate<L::nw, L::whole>(s.P, a, dt, f, s.P);
    }
  });
  s.x = x;
  s.t = t;
}

}  // namespace

FilterState predict(const FilterState& s, double t, const FilterParams& f, const PredictionModel& m,
                    const Vec4& u_delayed) {
  FilterState out = s;
  predict_in_place(out, t, f, m, u_delayed);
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
  m.planar_states = f.planar_states();
  m.vertical_states = f.vertical_states();
  m.velocity_bias = f.velocity_bias > 0.0;
  m.altitude_offset = f.altitude_offset > 0.0;
  m.yaw_offset = f.heading_offset > 0.0;
  return m;
}

namespace {

// update_navdata, in place (the parts are made from s.P before any is applied).
UpdateFigures update_navdata_in_place(FilterState& s, const NavMeasurement& m, bool figures) {
  return with_layout(m, [&](auto l) {
    using L = decltype(l);
    // The rows of eq. (8): z in the vertical block, psi and the velocities in the planar one, when
    // nothing couples them.
    const bool r_separable = m.r.block<1, 3>(0, 1).isZero(0.0) && m.r.block<3, 1>(1, 0).isZero(0.0);
    if constexpr (L::selection) {
      const Vec4 nu = navdata_innovation(s.x, m);
      if (r_separable && separable<L>(s.P)) {
        const BlockUpdate<L::nv, L::vertical, 1> v(s.P, {kZ}, nu.head<1>(), m.r.topLeftCorner<1, 1>());
        UpdateFigures out = update_in_place(s, 0.0, figures, v, planar_navdata_part<L>(s.P, nu, m, nullptr));
        if (figures) out.vertical_nis = v.nis();
        return out;
      }
      UpdateFigures out = update_in_place(s, 0.0, figures, BlockUpdate<L::nw, L::whole, 4>(s.P, {kZ, kPsi, kXDot, kYDot}, nu, m.r));
      out.vertical_nis = std::numeric_limits<double>::quiet_NaN();
      return out;
    } else {
      const ExtraNavRows rows = extra_navdata_rows(s.x, m);
      if (r_separable && separable<L>(s.P)) {
        const DenseBlockUpdate<L::nv, L::vertical, 1> v(s.P, rows.h.topRows<1>(), rows.nu.head<1>(),
                                                        m.r.topLeftCorner<1, 1>());
        UpdateFigures out = update_in_place(s, 0.0, figures, v, planar_navdata_part<L>(s.P, rows.nu, m, &rows));
        if (figures) out.vertical_nis = v.nis();
        return out;
      }
      UpdateFigures out = update_in_place(s, 0.0, figures, DenseBlockUpdate<L::nw, L::whole, 4>(s.P, rows.h, rows.nu, m.r));
      out.vertical_nis = std::numeric_limits<double>::quiet_NaN();
      return out;
    }
  });
}

}  // namespace

UpdateResult update_navdata(const FilterState& s, const NavMeasurement& m, bool figures) {
  return updated_copy(s, [&](FilterState& x) { return update_navdata_in_place(x, m, figures); });
}

UpdateResult update_navdata(const FilterState& s, const NavSample& nav, const FilterParams& f) {
  return update_navdata(s, navdata_measurement(nav, f));
}

UpdateResult update_fix(const FilterState& s, const VisualFix& fix, const FilterParams& f, double gate_chi2) {
  // Rows 1-2 of eq. (10), in the planar block.
  const Vec2 nu(fix.x_w - s.x(kX), fix.y_w - s.x(kY));
  const Eigen::Matrix2d r = Eigen::Vector2d(f.meas_vis_x * f.meas_vis_x, f.meas_vis_y * f.meas_vis_y).asDiagonal();
  return with_layout(f, [&](auto l) {
    using L = decltype(l);
    if (separable<L>(s.P)) return update(s, gate_chi2, true, BlockUpdate<L::np, L::planar, 2>(s.P, {kX, kY}, nu, r));
    return update(s, gate_chi2, true, BlockUpdate<L::nw, L::whole, 2>(s.P, {kX, kY}, nu, r));
  });
}

NormalizedError normalized_error(const FilterState& s, const Vec8& truth) {
  Vec8 e = s.eq5() - truth;
  e(kPsi) = wrap_angle(e(kPsi));
  const Mat8 p = s.eq5_covariance();
  return {e.dot(p.ldlt().solve(e)), e.cwiseAbs2().cwiseQuotient(p.diagonal())};
}

Mat8 model_jacobian(const Vec8& x, const Vec4& u, const ModelGains<double>& k) {
  const Jacobian a = sparse_jacobian(x, u, k);
  Mat8 j = Mat8::Zero();
  for (int i = 0; i < 4; ++i) j(i, i + 4) = 1.0;  // d(position)/d(rate)
  j(kXDot, kPsi) = a.xd_psi;
  j(kXDot, kXDot) = a.xd_xd;
  j(kXDot, kYDot) = a.xd_yd;
  j(kYDot, kPsi) = a.yd_psi;
  j(kYDot, kXDot) = a.yd_xd;
  j(kYDot, kYDot) = a.yd_yd;
  j(kZDot, kZDot) = a.zd_zd;
  j(kPsiDot, kPsiDot) = a.psid_psid;
  return j;
}

Vec8 start_std() { return (Vec8() << 0.3, 0.3, 0.05, 0.05, 0.1, 0.1, 0.1, 0.1).finished(); }

Eigen::Matrix<double, kFilterStates - 8, 1> extra_start_std(const FilterParams& f) {
  constexpr double kDisturbance = 0.2;  // m/s^2: a 0.4 m/s wind's drag on the paper's drone
  Eigen::Matrix<double, kFilterStates - 8, 1> out;
  out << f.velocity_bias, f.velocity_bias, f.disturbance_xy > 0.0 ? kDisturbance : 0.0,
      f.disturbance_xy > 0.0 ? kDisturbance : 0.0, f.disturbance_z > 0.0 ? kDisturbance : 0.0, f.altitude_offset,
      f.heading_offset;
  return out;
}

UpdateResult update_heading(const FilterState& s, const HeadingMeasurement& h, const FilterParams& f) {
  return with_layout(f, [&](auto l) {
    using L = decltype(l);
    if constexpr (L::planar.at[kYawOffset] < 0) {  // no heading offset state: nothing to fuse
      UpdateResult none;
      none.s = s;
      none.accepted = false;
      return none;
    } else {
      const Eigen::Matrix<double, 1, 1> nu(wrap_angle(h.z - s.x(kYawOffset))), r(h.r);
      const double gate = h.gate_sigma * h.gate_sigma;
      if (separable<L>(s.P)) return update(s, gate, true, BlockUpdate<L::np, L::planar, 1>(s.P, {kYawOffset}, nu, r));
      return update(s, gate, true, BlockUpdate<L::nw, L::whole, 1>(s.P, {kYawOffset}, nu, r));
    }
  });
}

void FilterOptions::validate() const {
  if (gate && !(gate_chi2 > 0.0)) throw InputError("filter options: gate_chi2 must be > 0, got " + std::to_string(gate_chi2));
  if (!(history_s >= 0.0)) throw InputError("filter options: history_s must be >= 0, got " + std::to_string(history_s));
  if (gate_reset_after < 1) throw InputError("filter options: gate_reset_after must be >= 1");
}

KalmanFilter::KalmanFilter(const FilterParams& f, const FilterOptions& o, std::optional<ModelParams> model)
    : f_(f), opt_(o), model_(std::move(model)) {
  opt_.validate();
  throw_if_invalid(f.validate(), "filter");
  if (opt_.model_prediction && model_) pm_.model = &*model_;
}

void KalmanFilter::reset(double t, const Vec8& x0, const Vec8& p0_std) {
  last_fix_t_.reset();
  s_.t = t;
  s_.x.setZero();
  s_.x.head<8>() = x0;
  s_.x(kPsi) = wrap_angle(s_.x(kPsi));
  VecF sd;
  sd << p0_std, extra_start_std(f_);
  s_.P = sd.cwiseProduct(sd).asDiagonal();
  if (f_.heading_offset > 0.0) {
    // x0's yaw is the navdata's, whose offset is the state: the true heading is that yaw less it.
    const double b2 = f_.heading_offset * f_.heading_offset;
    s_.P(kPsi, kPsi) += b2;
    s_.P(kPsi, kYawOffset) = s_.P(kYawOffset, kPsi) = -b2;
  }
  history_.clear();
}

void KalmanFilter::add_navdata(const NavSample& nav, const Vec4& u_delayed) {
  const NavMeasurement m = navdata_measurement(nav, f_);
  if (opt_.late_fusion) {
    Entry& e = history_.append();
    e.before = s_;
    e.nav = nav;
    e.m = m;
    e.u = u_delayed;
    while (!history_.empty() && nav.t - history_.front().nav.t > opt_.history_s) history_.pop_front();
  }
  // In place: a cycle copies no 15x15 P but the history's (tune gains flies millions of them).
  predict_in_place(s_, nav.t, f_, pm_, u_delayed);
  const UpdateFigures r = update_navdata_in_place(s_, m, true);
  nav_nis_ = r.nis;
  nav_vertical_nis_ = r.vertical_nis;
  nav_logdet_ = r.log_det_s;
  ++stats_.navdata;
}

bool KalmanFilter::add_fix(const VisualFix& fix, const std::optional<HeadingMeasurement>& heading) {
  const bool accepted = fuse_fix(fix, f_.heading_offset > 0.0 ? heading : std::nullopt);
  if (accepted && !(last_fix_t_ && *last_fix_t_ >= fix.t_capture)) last_fix_t_ = fix.t_capture;
  return accepted;
}

UpdateResult KalmanFilter::with_heading(UpdateResult r, const std::optional<HeadingMeasurement>& heading) {
  // The image's heading, fused where its fix was (the same capture time), so that a later late
  // fix's replay keeps it.
  if (!heading || !r.accepted) return r;
  const UpdateResult h = update_heading(r.s, *heading, f_);
  if (h.accepted) r.s = h.s;
  else ++stats_.headings_rejected;
  return r;
}

bool KalmanFilter::fuse_fix(const VisualFix& fix, const std::optional<HeadingMeasurement>& heading) {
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
    const UpdateResult r = with_heading(
        update_fix(predict(s_, std::max(s_.t, fix.t_capture), f_, pm_, history_.empty() ? Vec4::Zero() : history_.back().u), fix, f_, gate),
        heading);
    fix_nis_ = r.nis;
    fix_logdet_ = r.log_det_s;
    if (!r.accepted) return reject(fix);
    s_ = r.s;
    rejected_in_a_row_ = 0;
    return true;
  }
  // Back to the estimate before sample k, forward to the capture time, update, then replay.
  const Entry& e = history_[k];
  const UpdateResult r = with_heading(update_fix(predict(e.before, fix.t_capture, f_, pm_, e.u), fix, f_, gate), heading);
  fix_nis_ = r.nis;
  fix_logdet_ = r.log_det_s;
  if (!r.accepted) return reject(fix);
  rejected_in_a_row_ = 0;
  // The planar block alone (planar_cycle). The filter's P is always separable: reset() makes it
  // diagonal, and every prediction and update keeps it so; the stored measurements come from
  // navdata_measurement.
  with_layout(f_, [&](auto l) {
    using L = decltype(l);
    FilterState s = r.s;
    assert(separable<L>(s.P));
    for (std::size_t j = k; j < history_.size(); ++j) {
      copy_planar<L>(s, history_[j].before);
      planar_cycle<L>(s, history_[j].nav.t, f_, pm_, history_[j].u, history_[j].m);
    }
    copy_planar<L>(s, s_);
  });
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
