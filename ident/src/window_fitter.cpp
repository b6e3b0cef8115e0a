// The multiple-shooting window fitter of one group, with Ceres (detail.hpp).
#include <ceres/ceres.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <cstdint>
#include <tuple>

#include "colibri/core/angles.hpp"
#include "colibri/core/model.hpp"
#include "detail.hpp"

namespace colibri::ident {

namespace {

// One segment's data in the form the residuals read, computed once per group: everything that
// does not depend on the parameters is plain doubles, so that under autodiff only the
// parameters' arithmetic is paid for.
struct SegmentData {
  std::vector<double> dt;            // s, step i to i + 1
  std::vector<double> y0, y1;        // measurement: body vx, vy (m/s), or z (m) / unwrapped yaw (rad)
  std::vector<double> c_yaw, s_yaw;  // reported heading at each sample (horizontal)
  std::vector<double> c_mid, s_mid;  // heading at mid-step (horizontal)
  std::vector<double> sw;            // sqrt(robust weight) / channel sigma, per sample
  std::array<std::vector<double>, 2> u;  // delayed commands in force at the start of step i, refilled per delay
  std::array<int, 2> u_delay{-1, -1};    // samples of delay u was filled for
  // Steps inside which a delayed command changes (a low-rate log's delay is no whole number of
  // its steps), flown piece by piece: step i's pieces are pieces[piece_at[i] .. piece_at[i + 1]).
  struct Piece {
    double dt;       // s
    double u[2];     // the commands in force over it
  };
  std::vector<std::uint32_t> piece_at;
  std::vector<Piece> pieces;
};

// A multiple-shooting window: samples i0 .. i0 + n - 1 of one segment.
struct Window {
  std::size_t seg;  // index into the fitter's segments
  std::size_t i0;
  std::size_t n;
};

// z or yaw of model (2) over a window's samples, from position 0 and rate v0 (m/s or rad/s),
// driven by the delayed commands: the positions at each sample into p (n of them).
template <class T>
void axis_free_run(const SegmentData& d, std::size_t i0, std::size_t n, const T* k, const T& v0, T* p_out) {
  const double* dt = d.dt.data() + i0;
  const double* u0 = d.u[0].data() + i0;
  const T g = k[0] / k[1];
  const AxisDiscretization<T> q0 = axis_discretization<T>(k[1], T(dt[0]));
  T p = T(0.0), v = v0;
  for (std::size_t j = 0; j < n; ++j) {
    p_out[j] = p;
    if (j + 1 == n) break;
    if (d.piece_at[i0 + j] != d.piece_at[i0 + j + 1]) {
      for (std::uint32_t q = d.piece_at[i0 + j]; q < d.piece_at[i0 + j + 1]; ++q) {
        const SegmentData::Piece& pc = d.pieces[q];
        const AxisStep<T> a = axis_step<T, double>(p, v, pc.u[0], g, axis_discretization<T>(k[1], T(pc.dt)));
        p = a.p;
        v = a.v;
      }
      continue;
    }
    const AxisStep<T> a = dt[j] == dt[0] ? axis_step<T, double>(p, v, u0[j], g, q0)
                                         : axis_step<T, double>(p, v, u0[j], g, axis_discretization<T>(k[1], T(dt[j])));
    p = a.p;
    v = a.v;
  }
}

// What a window's residuals read: its samples i0 .. i0 + n - 1 of one segment's data.
struct WindowSamples {
  const SegmentData* d;
  std::size_t i0, n;
  double t0;           // s, the window's first time stamp
  const double* t;     // s, the segment's time stamps
  double unit_weight;  // when > 0: every sample weighs this (reweighting reads raw residuals)
  double weight(std::size_t j) const { return unit_weight > 0.0 ? unit_weight : d->sw[i0 + j]; }
};

// Residuals of one window for one group, templated for Ceres' automatic differentiation.
// `k` holds the group's constants, `x0` the window's free initial state.
template <Group G>
struct WindowCost : WindowSamples {

  // Flattened: GCC otherwise leaves the Jets' small Eigen loops as calls (measured 2x slower).
  template <class T>
  [[gnu::flatten]] bool operator()(const T* k, const T* x0, T* r) const {
    const double* dt = d->dt.data() + i0;
    const double* y0 = d->y0.data() + i0;
    const double* u0 = d->u[0].data() + i0;
    const double dt0 = dt[0];
    if constexpr (G == Group::kHorizontal) {
      const double* y1 = d->y1.data() + i0;
      const double* u1 = d->u[1].data() + i0;
      const T gx = k[0] / k[1], gy = k[2] / k[3];
      const AxisDiscretization<T> qx0 = axis_discretization<T>(k[1], T(dt0));
      const AxisDiscretization<T> qy0 = axis_discretization<T>(k[3], T(dt0));
      const Eigen::Matrix<T, 2, 1> still = Eigen::Matrix<T, 2, 1>::Zero();
      Eigen::Matrix<T, 2, 1> v(x0[0], x0[1]);  // world frame, m/s
      double sw2 = 0.0;
      T swr[2] = {T(0.0), T(0.0)};
      for (std::size_t j = 0; j < n; ++j) {
        const std::size_t i = i0 + j;
        // Residual in the body frame (its norm is the world frame's): the model's velocity turned
        // by the reported heading, plus the reported velocities' slowly wandering bias, within a
        // window a constant body-frame offset, eliminated below.
        const double c = d->c_yaw[i], sn = d->s_yaw[i], w = weight(j);
        r[2 * j] = (c * v(0) + sn * v(1) - y0[j]) * w;
        r[2 * j + 1] = (-sn * v(0) + c * v(1) - y1[j]) * w;
        sw2 += w * w;
        swr[0] += w * r[2 * j];
        swr[1] += w * r[2 * j + 1];
        if (j + 1 == n) break;
        const double cm = d->c_mid[i], sm = d->s_mid[i];
        if (d->piece_at[i] != d->piece_at[i + 1]) {
          for (std::uint32_t q = d->piece_at[i]; q < d->piece_at[i + 1]; ++q) {
            const SegmentData::Piece& pc = d->pieces[q];
            const Eigen::Matrix<T, 4, 1> h = horizontal_step<T, double, double>(
                v, cm, sm, pc.u[0], pc.u[1], gx, gy, axis_discretization<T>(k[1], T(pc.dt)), axis_discretization<T>(k[3], T(pc.dt)), still);
            v = Eigen::Matrix<T, 2, 1>(h(2), h(3));
          }
          continue;
        }
        const Eigen::Matrix<T, 4, 1> h =
            dt[j] == dt0 ? horizontal_step<T, double, double>(v, cm, sm, u0[j], u1[j], gx, gy, qx0, qy0, still)
                         : horizontal_step<T, double, double>(v, cm, sm, u0[j], u1[j], gx, gy,
                                                              axis_discretization<T>(k[1], T(dt[j])),
                                                              axis_discretization<T>(k[3], T(dt[j])), still);
        v = Eigen::Matrix<T, 2, 1>(h(2), h(3));
      }
      // The offset b minimizing sum w^2 (e + b)^2 is -sum w r / sum w^2 (r = w e).
      const T bx = -swr[0] / sw2, by = -swr[1] / sw2;
      for (std::size_t j = 0; j < n; ++j) {
        const double w = weight(j);
        r[2 * j] += w * bx;
        r[2 * j + 1] += w * by;
      }
    } else {
      axis_free_run(*d, i0, n, k, x0[0], r);  // r holds the positions until turned into residuals
      // Weighted sums for the eliminated terms: start value a (z, yaw) and drift rate b (yaw).
      double s0 = 0.0, s1 = 0.0, s2 = 0.0;
      T sr = T(0.0), str = T(0.0);
      for (std::size_t j = 0; j < n; ++j) {
        const double w = weight(j), tau = t[i0 + j] - t0;
        r[j] = (r[j] - y0[j]) * w;
        s0 += w * w;
        s1 += w * w * tau;
        s2 += w * w * tau * tau;
        sr += w * r[j];
        str += w * tau * r[j];
      }
      if constexpr (G == Group::kYaw) {
        // Reported yaw drifts (a random walk): within a window a ramp a + b tau, by weighted
        // least squares: [s0 s1; s1 s2] [a; b] = -[sum w r; sum w tau r].
        const double det = s0 * s2 - s1 * s1;
        const T a = -(s2 * sr - s1 * str) / det, b = -(s0 * str - s1 * sr) / det;
        for (std::size_t j = 0; j < n; ++j) r[j] += weight(j) * (a + b * (t[i0 + j] - t0));
      } else {
        const T a = -sr / s0;
        for (std::size_t j = 0; j < n; ++j) r[j] += weight(j) * a;
      }
    }
    return true;
  }
};

// Prediction error of z or yaw over one window (IdentOptions::disturbance): the output error of
// model (2) seen through an ARMA(2, 2) noise model, e = A(q) / C(q) (y - y_model), with
// A = 1 + a1 q^-1 + a2 q^-2 and C = 1 + c1 q^-1 + c2 q^-2 (per sample) fitted with the constants:
// a Box-Jenkins structure, whose noise model shares no pole with the plant, so that the wander
// cannot bend K to its own spectrum. e is white where both hold, and then commands that answer the
// wander (a closed-loop flight's) do not bias K. At a = c = 0 it is WindowCost's output error;
// the start value (and yaw's drift) are eliminated through the same filter.
template <Group G>
struct NoiseModelCost : WindowSamples {

  template <class T>
  [[gnu::flatten]] bool operator()(const T* k, const T* x0, const T* arma, T* r) const {
    constexpr int kCols = G == Group::kYaw ? 2 : 1;  // start value; yaw also its drift
    const double* y = d->y0.data() + i0;
    using std::abs;
    // 1 / C must be stable, both roots of z^2 + c1 z + c2 inside the unit circle (the Schur-Cohn
    // conditions); a step outside fails, and Ceres rejects it.
    if (!(abs(arma[3]) < 1.0 && abs(arma[2]) < 1.0 + arma[3])) return false;
    axis_free_run(*d, i0, n, k, x0[0], r);
    // Filters the output error and the eliminated terms' columns (1, tau) in one pass.
    std::array<std::array<T, 2>, kCols + 1> in{}, out{};  // per series: the last two inputs, outputs
    // Reused across evaluations (one per thread and Jet type): Ceres evaluates each window many
    // times, and the filtered series are a window's length.
    thread_local std::vector<std::array<T, kCols + 1>> f;
    f.resize(n);
    for (std::size_t j = 0; j < n; ++j) {
      const double tau = t[i0 + j] - t0;
      const T x[3] = {r[j] - y[j], T(1.0), T(tau)};
      for (int c = 0; c <= kCols; ++c) {
        const T e = x[c] + arma[0] * in[c][0] + arma[1] * in[c][1] - arma[2] * out[c][0] - arma[3] * out[c][1];
        in[c] = {x[c], in[c][0]};
        out[c] = {e, out[c][0]};
        f[j][c] = e * weight(j);
      }
    }
    // The eliminated terms by weighted least squares on the filtered columns.
    Eigen::Matrix<T, kCols, kCols> m = Eigen::Matrix<T, kCols, kCols>::Zero();
    Eigen::Matrix<T, kCols, 1> b = Eigen::Matrix<T, kCols, 1>::Zero();
    for (std::size_t j = 0; j < n; ++j)
      for (int c = 0; c < kCols; ++c) {
        b(c) -= f[j][c + 1] * f[j][0];
        for (int e = 0; e < kCols; ++e) m(c, e) += f[j][c + 1] * f[j][e + 1];
      }
    const Eigen::Matrix<T, kCols, 1> sol = m.inverse() * b;
    for (std::size_t j = 0; j < n; ++j) {
      r[j] = f[j][0];
      for (int c = 0; c < kCols; ++c) r[j] += sol(c) * f[j][c + 1];
    }
    return true;
  }
};

// Slope of y over samples i0 .. i0 + m - 1 by least squares (an initial derivative estimate).
double slope(const Segment& s, const std::vector<double>& y, std::size_t i0, std::size_t m) {
  m = std::min(m, s.t.size() - i0);
  double st = 0, sy = 0, stt = 0, sty = 0;
  for (std::size_t i = i0; i < i0 + m; ++i) {
    const double t = s.t[i] - s.t[i0];
    st += t;
    sy += y[i];
    stt += t * t;
    sty += t * y[i];
  }
  const double n = static_cast<double>(m);
  const double den = n * stt - st * st;
  return den > 0 ? (n * sty - st * sy) / den : 0.0;
}

// Robust noise level of a channel: MAD of first differences over sqrt(2).
double noise_level(const std::vector<Segment>& segs, Group g) {
  std::vector<double> d;
  for (const auto& s : segs)
    for (std::size_t i = 1; i < s.t.size(); ++i) {
      if (g == Group::kHorizontal) d.push_back(s.v_w[i](0) - s.v_w[i - 1](0));
      else if (g == Group::kZ) d.push_back(s.z[i] - s.z[i - 1]);
      else d.push_back(s.yaw[i] - s.yaw[i - 1]);
    }
  const double m = median(d);
  for (double& x : d) x = std::abs(x - m);
  return std::max(1e-6, 1.4826 * median(d) / std::sqrt(2.0));
}

}  // namespace

class GroupFitter::Impl {
 public:
  Impl(Group g, const std::vector<Segment>& segs, const IdentOptions& opt, double period, std::size_t n_win,
       std::array<bool, 2> lanes)
      : g_(g), opt_(opt), segs_(segs), sigma_(noise_level(segs, g)), period_(period),
        noise_model_(noise_modelled(g, opt)) {
    // The constants held: the horizontal pair's lane not fitted (K1, K2 for body x; K3, K4 for y).
    if (g_ == Group::kHorizontal)
      for (int lane = 0; lane < 2; ++lane)
        if (!lanes[static_cast<std::size_t>(lane)]) {
          held_.push_back(2 * lane);
          held_.push_back(2 * lane + 1);
        }
    // Windows of n_win samples cut from each segment; a remainder of at least a quarter window is
    // a shorter window of its own. Few windows (short runs, pulse tests) start a third of a window
    // apart instead, overlapping: otherwise the fit hangs on where the windows fall against the
    // command's edges (a 12 s pulse run's K1 moved from 4.4 to 6.3 with a 0.7 s shift).
    const std::size_t min_len = std::max<std::size_t>(10, n_win / 4);
    std::size_t plain = 0;
    for (const Segment& s : segs)
      for (std::size_t i0 = 0; i0 + min_len <= s.t.size(); i0 += n_win) ++plain;
    overlap_ = plain < kOverlapBelow ? kOverlap : 1;
    const std::size_t step = std::max<std::size_t>(1, n_win / overlap_);
    for (std::size_t si = 0; si < segs.size(); ++si) {
      const Segment& s = segs[si];
      data_.push_back(segment_data(s));
      if (opt_.loss != Loss::kNone) prefilter_weights(data_.back());
      for (std::size_t i0 = 0; i0 + min_len <= s.t.size(); i0 += step) {
        windows_.push_back({si, i0, std::min(n_win, s.t.size() - i0)});
        // Each window starts from its measured state; later solves start from the last one's.
        if (g_ == Group::kHorizontal) x0_.push_back({s.v_w[i0](0), s.v_w[i0](1)});
        else if (g_ == Group::kZ) x0_.push_back({slope(s, s.z, i0, 20), 0.0});
        else x0_.push_back({slope(s, s.yaw, i0, 20), 0.0});
      }
    }
  }
  std::size_t windows() const { return windows_.size(); }

  // One Ceres solve with the given delays (samples) over every `stride`-th window, from constants
  // k0 and each window's last initial state. With `covariance`, also the constants' covariance.
  Fit solve(const std::array<int, 2>& delay, const std::array<double, 4>& k0, std::size_t stride, int max_iter,
            bool covariance) {
    set_delay(delay);
    Fit f;
    f.k = k0;
    const int np = kParams[static_cast<int>(g_)];
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    std::vector<std::size_t> used;
    for (std::size_t wi = 0; wi < windows_.size(); wi += stride) {
      used.push_back(wi);
      if (noise_model_) problem.AddResidualBlock(make_cost(windows_[wi], 0.0), nullptr, f.k.data(), x0_[wi].data(), arma_.data());
      else problem.AddResidualBlock(make_cost(windows_[wi], 0.0), nullptr, f.k.data(), x0_[wi].data());
      f.residuals += windows_[wi].n * (g_ == Group::kHorizontal ? 2 : 1);
    }
    // Loose bounds on the noise model's coefficients (a root of C outside the unit circle makes
    // the filter diverge, and the step is rejected by its cost).
    if (noise_model_)
      for (int i = 0; i < 4; ++i) {
        problem.SetParameterLowerBound(arma_.data(), i, -2.0);
        problem.SetParameterUpperBound(arma_.data(), i, 2.0);
      }
    if (!held_.empty()) problem.SetManifold(f.k.data(), new ceres::SubsetManifold(np, held_));
    for (int i = 0; i < np; ++i) {
      problem.SetParameterLowerBound(f.k.data(), i, kKLower);
      problem.SetParameterUpperBound(f.k.data(), i, kKUpper);
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.max_num_iterations = max_iter;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    // Tight where constants are reported or neighbouring delays compared, loose for ranking the
    // search's candidates.
    so.function_tolerance = stride == 1 ? 1e-8 : 1e-6;
    ceres::Solver::Summary sum;
    ceres::Solve(so, &problem, &sum);
    f.cost = sum.final_cost;
    f.axis_cost = {f.cost, 0.0};
    if (g_ == Group::kHorizontal) {
      // Residuals alternate body x, body y: split the cost between the axes for the delay search.
      std::vector<double> r;
      double unused = 0.0;
      problem.Evaluate(ceres::Problem::EvaluateOptions(), &unused, &r, nullptr, nullptr);
      f.axis_cost = {0.0, 0.0};
      for (std::size_t i = 0; i < r.size(); ++i) f.axis_cost[i % 2] += 0.5 * r[i] * r[i];
    }
    if (covariance) covariance_of_k(used, f);
    return f;
  }

  // Robust weights from the residuals of the last fit at `delay` over all windows (iteratively
  // reweighted least squares: Ceres' LossFunction would act on a whole window's block).
  void reweight(const Fit& f, const std::array<int, 2>& delay) {
    if (opt_.loss == Loss::kNone) return;
    set_delay(delay);
    std::vector<double> r;
    for (std::size_t wi = 0; wi < windows_.size(); ++wi) {
      const Window& w = windows_[wi];
      r.resize(w.n * (g_ == Group::kHorizontal ? 2 : 1));
      std::unique_ptr<ceres::CostFunction> cf(make_cost(w, 1.0 / sigma_));
      const double* params[3] = {f.k.data(), x0_[wi].data(), arma_.data()};
      cf->Evaluate(params, r.data(), nullptr);
      for (std::size_t j = 0; j < w.n; ++j) {
        const double e = g_ == Group::kHorizontal ? std::hypot(r[2 * j], r[2 * j + 1]) : std::abs(r[j]);
        data_[w.seg].sw[w.i0 + j] = std::sqrt(robust_weight(e)) / sigma_;
      }
    }
  }

 private:
  // IRLS weight of a residual of e standard deviations.
  double robust_weight(double e) const {
    const double c = opt_.loss_scale;
    if (opt_.loss == Loss::kHuber) return e <= c ? 1.0 : c / e;
    if (opt_.loss == Loss::kCauchy) return 1.0 / (1.0 + (e / c) * (e / c));
    return 1.0;
  }

  // First robust weights, before any fit, so that outliers cannot steer the delay search: each
  // sample's distance from the median of its neighbourhood (a Hampel identifier, 5 samples: runs
  // of up to two outliers are caught),
  // in standard deviations of the channel's noise. Smooth motion barely moves a running median;
  // an isolated outlier does not move it at all.
  void prefilter_weights(SegmentData& d) const {
    constexpr std::size_t kHalf = 2;
    const std::size_t n = d.y0.size();
    std::array<double, 2 * kHalf + 1> buf{};
    auto local_median = [&](const std::vector<double>& y, std::size_t i) {
      const std::size_t lo = i >= kHalf ? i - kHalf : 0, hi = std::min(n, i + kHalf + 1);
      std::size_t m = 0;
      for (std::size_t j = lo; j < hi; ++j) buf[m++] = y[j];
      const auto mid = buf.begin() + static_cast<std::ptrdiff_t>(m / 2);
      std::nth_element(buf.begin(), mid, buf.begin() + static_cast<std::ptrdiff_t>(m));
      return *mid;
    };
    for (std::size_t i = 0; i < n; ++i) {
      double e = std::abs(d.y0[i] - local_median(d.y0, i));
      if (g_ == Group::kHorizontal) e = std::hypot(e, d.y1[i] - local_median(d.y1, i));
      d.sw[i] = std::sqrt(robust_weight(e / sigma_)) / sigma_;
    }
  }

  SegmentData segment_data(const Segment& s) const {
    SegmentData d;
    const std::size_t n = s.t.size();
    d.sw.assign(n, 1.0 / sigma_);
    for (std::size_t i = 0; i < n; ++i) {
      d.dt.push_back(i + 1 < n ? s.t[i + 1] - s.t[i] : 0.0);
      if (g_ == Group::kHorizontal) {
        d.y0.push_back(s.v_b[i](0));
        d.y1.push_back(s.v_b[i](1));
        d.c_yaw.push_back(std::cos(s.yaw[i]));
        d.s_yaw.push_back(std::sin(s.yaw[i]));
        const double psi_mid = i + 1 < n ? 0.5 * (s.yaw[i] + s.yaw[i + 1]) : s.yaw[i];
        d.c_mid.push_back(std::cos(psi_mid));
        d.s_mid.push_back(std::sin(psi_mid));
      } else {
        d.y0.push_back(g_ == Group::kZ ? s.z[i] : s.yaw[i]);
      }
    }
    return d;
  }

  // Fills every segment's delayed commands for `delay` (samples), and the pieces of the steps
  // inside which one changes.
  void set_delay(const std::array<int, 2>& delay) {
    const int first_axis = g_ == Group::kHorizontal ? 0 : g_ == Group::kZ ? 2 : 3;
    const std::size_t lanes = g_ == Group::kHorizontal ? 2 : 1;
    for (std::size_t si = 0; si < segs_.size(); ++si) {
      SegmentData& d = data_[si];
      bool changed = false;
      for (std::size_t lane = 0; lane < lanes; ++lane) {
        if (d.u_delay[lane] == delay[lane]) continue;
        delayed_commands(segs_[si], delay[lane] * period_, first_axis + static_cast<int>(lane), d.u[lane]);
        d.u_delay[lane] = delay[lane];
        changed = true;
      }
      if (changed) cut_pieces(segs_[si], d, delay, first_axis, lanes);
    }
  }

  // The changes of each lane's delayed command strictly inside each step, as pieces of the step.
  void cut_pieces(const Segment& s, SegmentData& d, const std::array<int, 2>& delay, int first_axis, std::size_t lanes) const {
    const std::size_t n = s.t.size();
    d.piece_at.assign(n + 1, 0);
    d.pieces.clear();
    struct Change {
      double t;  // s, when it comes into force on the vehicle
      std::size_t lane;
      double u;
    };
    std::vector<Change> changes;
    std::vector<Command> inside;
    std::array<std::size_t, 2> cursor{};  // per lane, along the commands as the steps go on
    for (std::size_t i = 0; i + 1 < n; ++i) {
      d.piece_at[i] = static_cast<std::uint32_t>(d.pieces.size());
      changes.clear();
      for (std::size_t lane = 0; lane < lanes; ++lane) {
        const double shift = delay[lane] * period_;
        s.commands->between(s.t[i] - shift, s.t[i + 1] - shift, inside, cursor[lane]);
        for (const Command& c : inside) changes.push_back({c.t + shift, lane, c.u(first_axis + static_cast<int>(lane))});
      }
      if (changes.empty()) continue;
      std::stable_sort(changes.begin(), changes.end(), [](const Change& a, const Change& b) { return a.t < b.t; });
      double from = s.t[i];
      SegmentData::Piece cur{0.0, {d.u[0][i], lanes > 1 ? d.u[1][i] : 0.0}};
      for (const Change& c : changes) {
        if (c.t > from) {
          cur.dt = c.t - from;
          d.pieces.push_back(cur);
          from = c.t;
        }
        cur.u[c.lane] = c.u;
      }
      cur.dt = s.t[i + 1] - from;
      d.pieces.push_back(cur);
    }
    d.piece_at[n - 1] = d.piece_at[n] = static_cast<std::uint32_t>(d.pieces.size());
  }

  ceres::CostFunction* make_cost(const Window& w, double unit_weight) const {
    const int nr = static_cast<int>(w.n) * (g_ == Group::kHorizontal ? 2 : 1);
    const Segment& s = segs_[w.seg];
    const SegmentData* d = &data_[w.seg];
    if (noise_model_) {
      if (g_ == Group::kZ)
        return new ceres::AutoDiffCostFunction<NoiseModelCost<Group::kZ>, ceres::DYNAMIC, 2, 1, 4>(
            new NoiseModelCost<Group::kZ>{{d, w.i0, w.n, s.t[w.i0], s.t.data(), unit_weight}}, nr);
      return new ceres::AutoDiffCostFunction<NoiseModelCost<Group::kYaw>, ceres::DYNAMIC, 2, 1, 4>(
          new NoiseModelCost<Group::kYaw>{{d, w.i0, w.n, s.t[w.i0], s.t.data(), unit_weight}}, nr);
    }
    switch (g_) {
      case Group::kHorizontal:
        return new ceres::AutoDiffCostFunction<WindowCost<Group::kHorizontal>, ceres::DYNAMIC, 4, 2>(
            new WindowCost<Group::kHorizontal>{{d, w.i0, w.n, s.t[w.i0], s.t.data(), unit_weight}}, nr);
      case Group::kZ:
        return new ceres::AutoDiffCostFunction<WindowCost<Group::kZ>, ceres::DYNAMIC, 2, 1>(
            new WindowCost<Group::kZ>{{d, w.i0, w.n, s.t[w.i0], s.t.data(), unit_weight}}, nr);
      default:
        return new ceres::AutoDiffCostFunction<WindowCost<Group::kYaw>, ceres::DYNAMIC, 2, 1>(
            new WindowCost<Group::kYaw>{{d, w.i0, w.n, s.t[w.i0], s.t.data(), unit_weight}}, nr);
    }
  }

  // The constants' marginal covariance at the fit: the windows' initial states eliminated from the
  // Gauss-Newton information by their Schur complement, window by window (the information is
  // block-arrowhead), then scaled by the residual variance. This is what ceres::Covariance
  // computes for the k block, without its sparse QR of the whole Jacobian (0.7 s on 10 minutes).
  void covariance_of_k(const std::vector<std::size_t>& used, Fit& f) const {
    const int np = kParams[static_cast<int>(g_)];
    // Per window: the free initial state. Shared: the constants fitted (a held one has no
    // covariance: zero) and the noise model's coefficients, marginalized below.
    const int nx = kStates[static_cast<int>(g_)];
    const int ng = noise_model_ ? 4 : 0;
    std::vector<int> free;
    for (int i = 0; i < np; ++i)
      if (std::find(held_.begin(), held_.end(), i) == held_.end()) free.push_back(i);
    const int nf = static_cast<int>(free.size());
    Eigen::MatrixXd info = Eigen::MatrixXd::Zero(nf + ng, nf + ng);
    std::vector<double> r, jk, jx, jg;
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    for (std::size_t wi : used) {
      const Window& w = windows_[wi];
      const int nr = static_cast<int>(w.n) * (g_ == Group::kHorizontal ? 2 : 1);
      r.resize(static_cast<std::size_t>(nr));
      jk.resize(static_cast<std::size_t>(nr * np));
      jx.resize(static_cast<std::size_t>(nr * nx));
      jg.resize(static_cast<std::size_t>(nr * std::max(ng, 1)));
      std::unique_ptr<ceres::CostFunction> cf(make_cost(w, 0.0));
      const double* params[3] = {f.k.data(), x0_[wi].data(), arma_.data()};
      double* jac[3] = {jk.data(), jx.data(), jg.data()};
      cf->Evaluate(params, r.data(), jac);
      const Eigen::Map<const RowMajor> Jk_all(jk.data(), nr, np), Jx(jx.data(), nr, nx);
      RowMajor Js(nr, nf + ng);
      Js.leftCols(nf) = Jk_all(Eigen::all, free);
      if (ng > 0) Js.rightCols(ng) = Eigen::Map<const RowMajor>(jg.data(), nr, ng);
      const Eigen::MatrixXd Hxx = Jx.transpose() * Jx, Hxs = Jx.transpose() * Js;
      info += Js.transpose() * Js - Hxs.transpose() * Hxx.ldlt().solve(Hxs);
    }
    Eigen::FullPivLU<Eigen::MatrixXd> lu(info);
    if (!lu.isInvertible()) return;
    const Eigen::MatrixXd cov = lu.inverse().topLeftCorner(nf, nf);
    const double per_window = kStates[static_cast<int>(g_)] + kEliminated[static_cast<int>(g_)];
    const double dof = std::max(1.0, static_cast<double>(f.residuals) - nf - ng - per_window * static_cast<double>(used.size()));
    // Overlapping windows count each sample overlap_ times: the information is that much too large.
    const double s2 = 2.0 * f.cost / dof * static_cast<double>(overlap_);
    for (int i = 0; i < nf; ++i)
      for (int j = 0; j < nf; ++j)
        f.cov[static_cast<std::size_t>(free[static_cast<std::size_t>(i)] * np + free[static_cast<std::size_t>(j)])] = s2 * cov(i, j);
    f.cov_ok = true;
  }

  Group g_;
  const IdentOptions& opt_;
  const std::vector<Segment>& segs_;
  double sigma_;
  double period_;
  std::vector<SegmentData> data_;
  std::vector<Window> windows_;
  std::vector<std::array<double, 2>> x0_;  // per window: free initial state (kStates of it)
  std::vector<int> held_;                  // indices into k held constant
  std::size_t overlap_ = 1;                // windows per sample
  bool noise_model_;                       // z or yaw by prediction error (NoiseModelCost)
  // The noise model's a1, a2, c1, c2, shared by the windows; from 0, where it is output error.
  std::array<double, 4> arma_{};
};

GroupFitter::GroupFitter(Group g, const std::vector<Segment>& segs, const IdentOptions& opt, double period, std::size_t n_win,
                         std::array<bool, 2> lanes)
    : impl_(std::make_unique<Impl>(g, segs, opt, period, n_win, lanes)) {}
GroupFitter::~GroupFitter() = default;
std::size_t GroupFitter::windows() const { return impl_->windows(); }
Fit GroupFitter::solve(const std::array<int, 2>& delay, const std::array<double, 4>& k0, std::size_t stride, int max_iter,
                       bool covariance) {
  return impl_->solve(delay, k0, stride, max_iter, covariance);
}
void GroupFitter::reweight(const Fit& f, const std::array<int, 2>& delay) { impl_->reweight(f, delay); }

}  // namespace colibri::ident
