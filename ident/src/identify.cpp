// Output-error identification of model (2)/(3) with multiple shooting, fitted by Ceres with
// automatic differentiation through core/model.hpp's step functions (docs/ident.md).
#include "colibri/ident/identify.hpp"

#include <ceres/ceres.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <sstream>
#include <tuple>

#include "colibri/core/angles.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/model.hpp"

namespace colibri::ident {

Loss parse_loss(const std::string& name) {
  if (name == "none") return Loss::kNone;
  if (name == "huber") return Loss::kHuber;
  if (name == "cauchy") return Loss::kCauchy;
  throw InputError("--loss: unknown loss \"" + name + "\" (expected none, huber or cauchy)");
}

void IdentOptions::validate() const {
  if (!(window_s >= 0.2 && window_s <= 10.0)) throw InputError("--window: must be in [0.2, 10] s");
  if (!(delay_max_s >= 0.0 && delay_max_s <= 1.0)) throw InputError("--delay-max: must be in [0, 1] s");
  if (!(loss_scale > 0.0)) throw InputError("--loss-scale: must be > 0");
  for (int i = 0; i < 8; ++i)
    if (!(k_start(i) > 0.0 && k_start(i) < 1e3))
      throw InputError("ident: starting value of K" + std::to_string(i + 1) + " must be in (0, 1000)");
}

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

namespace {

// The command of `axis` in force at each of a segment's samples shifted back by `shift_s` (s),
// read along the log's timeline by one walk.
void delayed_commands(const Segment& s, double shift_s, int axis, std::vector<double>& out) {
  out.resize(s.t.size());
  std::array<bool, 4> axes{};
  axes[static_cast<std::size_t>(axis)] = true;
  CommandHistory::Reader commands(*s.commands, Vec4::Constant(shift_s), axes);
  for (std::size_t i = 0; i < s.t.size(); ++i) out[i] = commands.delayed(s.t[i])(axis);
}

}  // namespace

std::vector<Segment> make_segments(const std::vector<FlightLog>& logs, double max_gap_s, double gap_factor,
                                   std::size_t min_samples) {
  std::vector<Segment> out;
  for (const auto& log : logs) {
    if (log.rows.size() < 2) continue;
    std::vector<double> dts;
    for (std::size_t i = 1; i < log.rows.size(); ++i) dts.push_back(log.rows[i].t - log.rows[i - 1].t);
    const double gap = max_gap_s > 0.0 ? max_gap_s : gap_factor * median(dts);
    auto timeline = std::make_shared<CommandHistory>();
    timeline->push(std::numeric_limits<double>::lowest(), log.rows.front().u);
    for (const auto& r : log.rows) timeline->push(r.t, r.u);
    Segment seg;
    double yaw_prev = 0.0, yaw_unwrapped = 0.0;
    auto flush = [&] {
      if (seg.t.size() >= min_samples) out.push_back(std::move(seg));
      seg = Segment{};
    };
    for (std::size_t i = 0; i < log.rows.size(); ++i) {
      const auto& r = log.rows[i];
      if (!seg.t.empty() && r.t - seg.t.back() > gap) flush();
      if (seg.t.empty()) {
        seg.source = log.source;
        seg.commands = timeline;
        yaw_unwrapped = r.nav.yaw;
      } else {
        yaw_unwrapped += wrap_angle(r.nav.yaw - yaw_prev);
      }
      yaw_prev = r.nav.yaw;
      seg.t.push_back(r.t);
      seg.u.push_back(r.u);
      seg.v_b.emplace_back(r.nav.vx_b, r.nav.vy_b);
      seg.v_w.push_back(rotate_yaw<double>(r.nav.yaw, Vec2(r.nav.vx_b, r.nav.vy_b)));
      seg.z.push_back(r.nav.z);
      seg.yaw.push_back(yaw_unwrapped);
    }
    flush();
  }
  return out;
}

namespace {

enum class Group { kHorizontal, kZ, kYaw };
// Windows the delay search fits (the whole logs when they hold fewer): 30 windows of 2 s are a
// minute of flight, enough to place a delay within a few samples; the choice is then checked
// on many more.
constexpr std::size_t kSearchWindows = 30;
constexpr int kParams[3] = {4, 2, 2};
// Free initial state per window that Ceres sees (horizontal: velocity; z, yaw: rate), and the
// per-window terms that enter the residuals linearly and additively, eliminated in closed form
// inside each evaluation (variable projection: the same minimum and the same marginal covariance
// of k, with narrower Jets): horizontal, a body-frame velocity offset; z, the start height; yaw,
// the start heading and a drift rate.
constexpr int kStates[3] = {2, 1, 1};
constexpr int kEliminated[3] = {2, 1, 2};
constexpr int kFirstK[3] = {0, 4, 6};

// One segment's data in the form the residuals read, computed once per group: everything that
// does not depend on the parameters is plain doubles, so that under autodiff only the
// parameters' arithmetic is paid for.
struct SegmentData {
  std::vector<double> dt;            // s, step i to i + 1
  std::vector<double> y0, y1;        // measurement: body vx, vy (m/s), or z (m) / unwrapped yaw (rad)
  std::vector<double> c_yaw, s_yaw;  // reported heading at each sample (horizontal)
  std::vector<double> c_mid, s_mid;  // heading at mid-step (horizontal)
  std::vector<double> sw;            // sqrt(robust weight) / channel sigma, per sample
  std::array<std::vector<double>, 2> u;  // delayed commands in force over step i, refilled per delay
  std::array<int, 2> u_delay{-1, -1};    // samples of delay u was filled for
};

// A multiple-shooting window: samples i0 .. i0 + n - 1 of one segment.
struct Window {
  std::size_t seg;  // index into the fitter's segments
  std::size_t i0;
  std::size_t n;
};

// Residuals of one window for one group, templated for Ceres' automatic differentiation.
// `k` holds the group's constants, `x0` the window's free initial state.
template <Group G>
struct WindowCost {
  const SegmentData* d;
  std::size_t i0, n;
  double t0;           // s, the window's first time stamp
  const double* t;     // s, the segment's time stamps
  double unit_weight;  // when > 0: every sample weighs this (reweighting reads raw residuals)

  // Flattened: GCC otherwise leaves the Jets' small Eigen loops as calls (measured 2x slower).
  template <class T>
  [[gnu::flatten]] bool operator()(const T* k, const T* x0, T* r) const {
    const double* dt = d->dt.data() + i0;
    const double* y0 = d->y0.data() + i0;
    const double* u0 = d->u[0].data() + i0;
    const double dt0 = dt[0];
    auto weight = [&](std::size_t j) { return unit_weight > 0.0 ? unit_weight : d->sw[i0 + j]; };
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
      const T g = k[0] / k[1];
      const AxisDiscretization<T> q0 = axis_discretization<T>(k[1], T(dt0));
      T p = T(0.0), v = x0[0];  // position from 0: the start value is eliminated below
      // Weighted sums for the eliminated terms: start value a (z, yaw) and drift rate b (yaw).
      double s0 = 0.0, s1 = 0.0, s2 = 0.0;
      T sr = T(0.0), str = T(0.0);
      for (std::size_t j = 0; j < n; ++j) {
        const double w = weight(j), tau = t[i0 + j] - t0;
        r[j] = (p - y0[j]) * w;
        s0 += w * w;
        s1 += w * w * tau;
        s2 += w * w * tau * tau;
        sr += w * r[j];
        str += w * tau * r[j];
        if (j + 1 == n) break;
        const AxisStep<T> a = dt[j] == dt0 ? axis_step<T, double>(p, v, u0[j], g, q0)
                                           : axis_step<T, double>(p, v, u0[j], g, axis_discretization<T>(k[1], T(dt[j])));
        p = a.p;
        v = a.v;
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

struct Fit {
  std::array<double, 4> k{};
  double cost = 0.0;
  std::array<double, 2> axis_cost{};  // the cost's share of each axis (horizontal: body x, y)
  std::array<double, 16> cov{};  // row-major covariance of k (size kParams^2)
  bool cov_ok = false;
  std::size_t residuals = 0;
};

class GroupFitter {
 public:
  GroupFitter(Group g, const std::vector<Segment>& segs, const IdentOptions& opt, double period, std::size_t n_win)
      : g_(g), opt_(opt), segs_(segs), sigma_(noise_level(segs, g)), period_(period) {
    // Windows of n_win samples cut from each segment; a remainder of at least a quarter window is
    // a shorter window of its own.
    const std::size_t min_len = std::max<std::size_t>(10, n_win / 4);
    for (std::size_t si = 0; si < segs.size(); ++si) {
      const Segment& s = segs[si];
      data_.push_back(segment_data(s));
      if (opt_.loss != Loss::kNone) prefilter_weights(data_.back());
      for (std::size_t i0 = 0; i0 + min_len <= s.t.size(); i0 += n_win) {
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
      problem.AddResidualBlock(make_cost(windows_[wi], 0.0), nullptr, f.k.data(), x0_[wi].data());
      f.residuals += windows_[wi].n * (g_ == Group::kHorizontal ? 2 : 1);
    }
    for (int i = 0; i < np; ++i) {
      problem.SetParameterLowerBound(f.k.data(), i, 1e-4);
      problem.SetParameterUpperBound(f.k.data(), i, 1e3);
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
      const double* params[2] = {f.k.data(), x0_[wi].data()};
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

  // Fills every segment's delayed commands for `delay` (samples).
  void set_delay(const std::array<int, 2>& delay) {
    const int first_axis = g_ == Group::kHorizontal ? 0 : g_ == Group::kZ ? 2 : 3;
    const std::size_t lanes = g_ == Group::kHorizontal ? 2 : 1;
    for (std::size_t si = 0; si < segs_.size(); ++si) {
      SegmentData& d = data_[si];
      for (std::size_t lane = 0; lane < lanes; ++lane) {
        if (d.u_delay[lane] == delay[lane]) continue;
        delayed_commands(segs_[si], delay[lane] * period_, first_axis + static_cast<int>(lane), d.u[lane]);
        d.u_delay[lane] = delay[lane];
      }
    }
  }

  ceres::CostFunction* make_cost(const Window& w, double unit_weight) const {
    const int nr = static_cast<int>(w.n) * (g_ == Group::kHorizontal ? 2 : 1);
    const Segment& s = segs_[w.seg];
    const SegmentData* d = &data_[w.seg];
    switch (g_) {
      case Group::kHorizontal:
        return new ceres::AutoDiffCostFunction<WindowCost<Group::kHorizontal>, ceres::DYNAMIC, 4, 2>(
            new WindowCost<Group::kHorizontal>{d, w.i0, w.n, s.t[w.i0], s.t.data(), unit_weight}, nr);
      case Group::kZ:
        return new ceres::AutoDiffCostFunction<WindowCost<Group::kZ>, ceres::DYNAMIC, 2, 1>(
            new WindowCost<Group::kZ>{d, w.i0, w.n, s.t[w.i0], s.t.data(), unit_weight}, nr);
      default:
        return new ceres::AutoDiffCostFunction<WindowCost<Group::kYaw>, ceres::DYNAMIC, 2, 1>(
            new WindowCost<Group::kYaw>{d, w.i0, w.n, s.t[w.i0], s.t.data(), unit_weight}, nr);
    }
  }

  // The constants' marginal covariance at the fit: the windows' initial states eliminated from the
  // Gauss-Newton information by their Schur complement, window by window (the information is
  // block-arrowhead), then scaled by the residual variance. This is what ceres::Covariance
  // computes for the k block, without its sparse QR of the whole Jacobian (0.7 s on 10 minutes).
  void covariance_of_k(const std::vector<std::size_t>& used, Fit& f) const {
    const int np = kParams[static_cast<int>(g_)];
    const int nx = kStates[static_cast<int>(g_)];
    Eigen::MatrixXd info = Eigen::MatrixXd::Zero(np, np);
    std::vector<double> r, jk, jx;
    for (std::size_t wi : used) {
      const Window& w = windows_[wi];
      const int nr = static_cast<int>(w.n) * (g_ == Group::kHorizontal ? 2 : 1);
      r.resize(static_cast<std::size_t>(nr));
      jk.resize(static_cast<std::size_t>(nr * np));
      jx.resize(static_cast<std::size_t>(nr * nx));
      std::unique_ptr<ceres::CostFunction> cf(make_cost(w, 0.0));
      const double* params[2] = {f.k.data(), x0_[wi].data()};
      double* jac[2] = {jk.data(), jx.data()};
      cf->Evaluate(params, r.data(), jac);
      using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
      const Eigen::Map<const RowMajor> Jk(jk.data(), nr, np), Jx(jx.data(), nr, nx);
      const Eigen::MatrixXd Hxx = Jx.transpose() * Jx, Hxk = Jx.transpose() * Jk;
      info += Jk.transpose() * Jk - Hxk.transpose() * Hxx.ldlt().solve(Hxk);
    }
    Eigen::FullPivLU<Eigen::MatrixXd> lu(info);
    if (!lu.isInvertible()) return;
    const Eigen::MatrixXd cov = lu.inverse();
    const double per_window = kStates[static_cast<int>(g_)] + kEliminated[static_cast<int>(g_)];
    const double dof = std::max(1.0, static_cast<double>(f.residuals) - np - per_window * static_cast<double>(used.size()));
    const double s2 = 2.0 * f.cost / dof;
    for (int i = 0; i < np; ++i)
      for (int j = 0; j < np; ++j) f.cov[static_cast<std::size_t>(i * np + j)] = s2 * cov(i, j);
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
};

void check_excitation(const std::vector<FlightLog>& logs, const IdentOptions& opt) {
  static const char* names[4] = {"u_vx", "u_vy", "u_z", "u_yaw"};
  for (const auto& log : logs)
    for (std::size_t i = 0; i < log.rows.size(); ++i)
      if (!log.rows[i].has_u)
        throw InputError(log.source + ": data row " + std::to_string(i + 1) +
                         " has no command (u_* empty): identification needs the commands that were flown; a capture "
                         "without the command port cannot be identified from");
  for (int a = 0; a < 4; ++a) {
    double s = 0, s2 = 0;
    std::size_t n = 0;
    int changes = 0;
    for (const auto& log : logs) {
      double prev = 0.0;
      for (const auto& r : log.rows) {
        const double u = r.u(a);
        s += u;
        s2 += u * u;
        ++n;
        if (u != 0.0) {
          if (prev != 0.0 && (u > 0) != (prev > 0)) ++changes;
          prev = u;
        }
      }
    }
    const double mean = n ? s / static_cast<double>(n) : 0.0;
    const double sd = n ? std::sqrt(std::max(0.0, s2 / static_cast<double>(n) - mean * mean)) : 0.0;
    const bool var_ok = sd >= opt.min_command_std, sign_ok = changes >= opt.min_sign_changes;
    if (var_ok && sign_ok) continue;
    std::ostringstream m;
    m.precision(3);
    m << "ident: axis " << names[a] << " is not excited in the given logs:";
    if (!var_ok) m << " command standard deviation " << sd << " (needs >= " << opt.min_command_std << ")";
    if (!var_ok && !sign_ok) m << " and";
    if (!sign_ok) m << " " << changes << " sign changes (needs >= " << opt.min_sign_changes << ")";
    m << "; fly with excitation on " << names[a] << " (colibri simulate excite shows one way)";
    throw InputError(m.str());
  }
}

}  // namespace

IdentResult identify(const std::vector<FlightLog>& logs, const IdentOptions& opt) {
  opt.validate();
  check_excitation(logs, opt);
  std::vector<Segment> segs = make_segments(logs, 0.0, opt.gap_factor, 10);
  std::vector<double> dts;
  for (const auto& s : segs)
    for (std::size_t i = 1; i < s.t.size(); ++i) dts.push_back(s.t[i] - s.t[i - 1]);
  if (dts.empty()) throw InputError("ident: the logs hold no stretch of navdata long enough to fit");
  const double period = median(dts);
  const std::size_t n_win = std::max<std::size_t>(5, static_cast<std::size_t>(std::lround(opt.window_s / period)));
  const int max_delay = static_cast<int>(std::floor(opt.delay_max_s / period + 1e-9));

  IdentResult res;
  for (const auto& s : segs) res.samples += s.t.size();

  for (Group g : {Group::kHorizontal, Group::kZ, Group::kYaw}) {
    GroupFitter fitter(g, segs, opt, period, n_win);
    if (fitter.windows() < 3)
      throw InputError("ident: the logs hold fewer than 3 windows of " + std::to_string(opt.window_s) + " s without gaps");
    res.windows = fitter.windows();
    const int gi = static_cast<int>(g);
    std::array<double, 4> k0{};
    for (int i = 0; i < kParams[gi]; ++i) k0[static_cast<std::size_t>(i)] = opt.k_start(kFirstK[gi] + i);
    // Delay search on a subset of windows (kSearchWindows of them, spread over the logs): a
    // common delay every 8 samples, then a bisection around each axis's best, 4, 2 and 1 samples
    // either side. The horizontal pair shares each trial but each axis keeps the delay where its
    // own share of the cost is least (the axes couple only through the heading).
    const std::size_t stride = std::max<std::size_t>(1, fitter.windows() / kSearchWindows);
    const int axes = g == Group::kHorizontal ? 2 : 1;
    std::array<int, 2> delay{0, 0};
    std::array<double, 2> best{1e300, 1e300};
    std::array<double, 4> k_best = k0;
    double best_total = 1e300;
    // Each trial starts from the constants of the best trial so far.
    auto trial = [&](const std::array<int, 2>& dd) {
      const Fit f = fitter.solve(dd, k_best, stride, 10, false);
      for (int a = 0; a < axes; ++a) {
        const auto ua = static_cast<std::size_t>(a);
        if (f.axis_cost[ua] < best[ua]) best[ua] = f.axis_cost[ua], delay[ua] = dd[ua];
      }
      if (f.cost < best_total) best_total = f.cost, k_best = f.k;
    };
    for (int d = 0; d <= max_delay; d += 8) trial({d, d});
    for (int half : {4, 2, 1}) {
      const std::array<int, 2> centre = delay;
      for (int o : {-half, half}) {
        std::array<int, 2> dd{};
        for (std::size_t a = 0; a < 2; ++a) dd[a] = std::clamp(centre[a] + o, 0, max_delay);
        if (axes == 1) dd[1] = dd[0];
        if (dd != centre) trial(dd);
      }
    }
    if (axes == 1) delay[1] = delay[0];
    // The subset's choice checked against its neighbours, one sample either side, per axis, on
    // all windows of logs up to three times the search's, on every n-th window of longer ones
    // (still at least three times as many windows as the search saw).
    const std::size_t check_stride = std::max<std::size_t>(1, fitter.windows() / (3 * kSearchWindows));
    Fit f = fitter.solve(delay, k_best, check_stride, 50, false);
    for (int step : {-1, 1}) {
      std::array<bool, 2> active{true, axes == 2};
      for (;;) {
        std::array<int, 2> dd = delay;
        for (std::size_t a = 0; a < 2; ++a) {
          if (active[a] && (dd[a] + step < 0 || dd[a] + step > max_delay)) active[a] = false;
          if (active[a]) dd[a] += step;
        }
        if (!active[0] && !active[1]) break;
        if (axes == 1) dd[1] = dd[0];
        const Fit t = fitter.solve(dd, f.k, check_stride, 50, false);
        std::array<int, 2> accepted = delay;
        for (std::size_t a = 0; a < static_cast<std::size_t>(axes); ++a) {
          if (!active[a]) continue;
          if (t.axis_cost[a] < f.axis_cost[a]) accepted[a] = dd[a];
          else active[a] = false;
        }
        if (axes == 1) accepted[1] = accepted[0];
        if (accepted == delay) break;
        delay = accepted;
        f = accepted == dd ? t : fitter.solve(delay, t.k, check_stride, 50, false);
      }
    }
    // All windows at the chosen delays; with a robust loss, reweighted from that fit (iteratively
    // reweighted least squares, one pass) and fitted again; the covariance from the last fit.
    if (opt.loss == Loss::kNone) {
      f = fitter.solve(delay, f.k, 1, 50, true);
    } else {
      f = fitter.solve(delay, f.k, 1, 50, false);
      fitter.reweight(f, delay);
      f = fitter.solve(delay, f.k, 1, 50, true);
    }
    const int np = kParams[gi];
    for (int i = 0; i < np; ++i) {
      const int ki = kFirstK[gi] + i;
      res.model.K(ki) = f.k[static_cast<std::size_t>(i)];
      res.sigma_K[static_cast<std::size_t>(ki)] =
          f.cov_ok ? std::sqrt(std::max(0.0, f.cov[static_cast<std::size_t>(i * np + i)])) : 0.0;
    }
    if (g == Group::kHorizontal) {
      res.model.delay_s(0) = delay[0] * period;
      res.model.delay_s(1) = delay[1] * period;
    } else {
      res.model.delay_s(g == Group::kZ ? 2 : 3) = delay[0] * period;
    }
    // Ill-conditioning: large relative uncertainty or a near-perfect correlation.
    if (!f.cov_ok) {
      res.warnings.push_back("covariance of the " + std::string(g == Group::kHorizontal ? "horizontal" : g == Group::kZ ? "z" : "yaw") +
                             " constants could not be computed: the fit is ill-conditioned");
    } else {
      for (int i = 0; i < np; ++i) {
        const int ki = kFirstK[gi] + i;
        const double rel = res.sigma_K[static_cast<std::size_t>(ki)] / res.model.K(ki);
        if (rel > 0.1) {
          std::ostringstream m;
          m.precision(2);
          m << "K" << ki + 1 << " is poorly determined (one sigma " << 100 * rel << " % of its value): excite that axis more";
          res.warnings.push_back(m.str());
        }
        for (int j = i + 1; j < np; ++j) {
          const double cij = f.cov[static_cast<std::size_t>(i * np + j)];
          const double rho = cij / std::sqrt(f.cov[static_cast<std::size_t>(i * np + i)] * f.cov[static_cast<std::size_t>(j * np + j)]);
          if (std::abs(rho) > 0.995) {
            std::ostringstream m;
            m.precision(4);
            m << "K" << ki + 1 << " and K" << kFirstK[gi] + j + 1 << " are correlated at " << rho
              << ": the fit cannot tell them apart";
            res.warnings.push_back(m.str());
          }
        }
      }
    }
  }
  res.train = evaluate(make_segments(logs, opt.eval_gap_s, 0.0, 10), res.model);
  return res;
}

// ---------------------------------------------------------------------------------------------
// Free-run simulation and figures

namespace {

// The delayed commands of all four axes at each sample of a segment.
std::array<std::vector<double>, 4> delayed_inputs(const Segment& s, const ModelParams& m) {
  std::array<std::vector<double>, 4> u;
  for (int a = 0; a < 4; ++a) delayed_commands(s, m.delay_s(a), a, u[static_cast<std::size_t>(a)]);
  return u;
}

// The measured value and rate of a channel at sample i: a line in time fitted to the samples
// within `half_s` either side (inside the segment; centred, the motion's curvature does not bias
// the rate), refitted without those more than three robust
// standard deviations off, so that one altitude outlier or the noise of one sample does not set
// the start of a 10 s prediction. Returns {value, rate per s}.
std::array<double, 2> measured_state(const Segment& s, const std::vector<double>& y, std::size_t i, double half_s) {
  std::size_t a = i, b = i + 1;
  while (a > 0 && s.t[i] - s.t[a - 1] <= half_s) --a;
  while (b < s.t.size() && s.t[b] - s.t[i] <= half_s) ++b;
  if (b - a < 3) return {y[i], 0.0};
  std::vector<bool> use(b - a, true);
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (int pass = 0; pass < 2; ++pass) {
    Eigen::Matrix2d ata = Eigen::Matrix2d::Zero();
    Eigen::Vector2d aty = Eigen::Vector2d::Zero();
    for (std::size_t j = a; j < b; ++j) {
      if (!use[j - a]) continue;
      const double tau = s.t[j] - s.t[i];
      const Eigen::Vector2d row(1.0, tau);
      ata += row * row.transpose();
      aty += row * y[j];
    }
    const Eigen::Vector2d next = ata.ldlt().solve(aty);
    if (!next.allFinite()) break;
    c = next;
    if (pass == 1) break;
    std::vector<double> dev;
    for (std::size_t j = a; j < b; ++j) {
      const double tau = s.t[j] - s.t[i];
      dev.push_back(std::abs(y[j] - (c(0) + c(1) * tau)));
    }
    std::vector<double> sorted = dev;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    const double limit = 3.0 * 1.4826 * sorted[sorted.size() / 2];
    for (std::size_t j = 0; j < dev.size(); ++j) use[j] = dev[j] <= limit;
  }
  return {c(0), c(1)};
}

// Simulates samples i0 .. i1 - 1 from the measured state at i0 into `out` (same indices).
void simulate_range(const Segment& s, const ModelParams& m, const std::array<std::vector<double>, 4>& u,
                    std::size_t i0, std::size_t i1, Simulated& out) {
  Vec2 v = s.v_w[i0];
  const auto [z0, zd0] = measured_state(s, s.z, i0, 0.15);
  const auto [y0, r0] = measured_state(s, s.yaw, i0, 0.15);
  double z = z0, zd = zd0, y = y0, r = r0;
  const ModelGains<double>& k = m.K;
  for (std::size_t i = i0; i < i1; ++i) {
    out.v_b[i] = rotate_yaw<double>(-s.yaw[i], v);
    out.z[i] = z;
    out.yaw[i] = y;
    if (i + 1 == i1) break;
    const double dt = s.t[i + 1] - s.t[i];
    const auto h = horizontal_step<double>(v, 0.5 * (s.yaw[i] + s.yaw[i + 1]), u[0][i], u[1][i], k, dt, Vec2::Zero());
    v = Vec2(h(2), h(3));
    const auto az = axis_step<double>(z, zd, u[2][i], k(4), k(5), dt);
    z = az.p, zd = az.v;
    const auto ay = axis_step<double>(y, r, u[3][i], k(6), k(7), dt);
    y = ay.p, r = ay.v;
  }
}

// Measured values and errors of one channel, for its figures.
struct Acc {
  std::vector<double> y, e;
  void add(double meas, double sim) {
    y.push_back(meas);
    e.push_back(meas - sim);
  }
  // NRMSE fit % and VAF % over what was added.
  std::pair<double, double> figures() const {
    if (y.empty()) return {0, 0};
    const double my = std::accumulate(y.begin(), y.end(), 0.0) / static_cast<double>(y.size());
    const double me = std::accumulate(e.begin(), e.end(), 0.0) / static_cast<double>(e.size());
    double e2 = 0, d2 = 0, ve = 0;
    for (std::size_t i = 0; i < y.size(); ++i) {
      e2 += e[i] * e[i];
      d2 += (y[i] - my) * (y[i] - my);
      ve += (e[i] - me) * (e[i] - me);
    }
    if (d2 <= 0) return {0, 0};
    return {100.0 * (1.0 - std::sqrt(e2 / d2)), 100.0 * (1.0 - ve / d2)};
  }
};

}  // namespace

Simulated simulate_segment(const Segment& s, const ModelParams& m) {
  Simulated out;
  out.v_b.resize(s.t.size());
  out.z.resize(s.t.size());
  out.yaw.resize(s.t.size());
  if (!s.t.empty()) simulate_range(s, m, delayed_inputs(s, m), 0, s.t.size(), out);
  return out;
}

Figures evaluate(const std::vector<Segment>& segments, const ModelParams& m) {
  std::array<Acc, 4> free_run, restarted;
  for (const auto& s : segments) {
    const auto u = delayed_inputs(s, m);
    Simulated sim;
    sim.v_b.resize(s.t.size());
    sim.z.resize(s.t.size());
    sim.yaw.resize(s.t.size());
    if (!s.t.empty()) simulate_range(s, m, u, 0, s.t.size(), sim);
    for (std::size_t i = 0; i < s.t.size(); ++i) {
      free_run[0].add(s.v_b[i](0), sim.v_b[i](0));
      free_run[1].add(s.v_b[i](1), sim.v_b[i](1));
      free_run[2].add(s.z[i], sim.z[i]);
      free_run[3].add(s.yaw[i], sim.yaw[i]);
    }
    // z and yaw integrate: also 10 s windows restarted from the measured state.
    Simulated w;
    w.v_b.resize(s.t.size());
    w.z.resize(s.t.size());
    w.yaw.resize(s.t.size());
    std::size_t i0 = 0;
    while (i0 < s.t.size()) {
      std::size_t i1 = i0;
      while (i1 < s.t.size() && s.t[i1] - s.t[i0] < 10.0) ++i1;
      simulate_range(s, m, u, i0, i1, w);
      i0 = i1;
    }
    for (std::size_t i = 0; i < s.t.size(); ++i) {
      restarted[2].add(s.z[i], w.z[i]);
      restarted[3].add(s.yaw[i], w.yaw[i]);
    }
  }
  Figures f;
  for (std::size_t a = 0; a < 4; ++a) {
    const auto [fit, vaf] = free_run[a].figures();
    f[a].nrmse_fit_pct = fit;
    f[a].vaf_pct = vaf;
    if (a >= 2) {
      std::tie(f[a].fit_10s_pct, f[a].vaf_10s_pct) = restarted[a].figures();
      f[a].has_10s = true;
    }
  }
  return f;
}

}  // namespace colibri::ident
