// Output-error identification of model (2)/(3) with multiple shooting, fitted by Ceres with
// automatic differentiation through core/model.hpp's step functions (docs/ident.md).
#include "colibri/ident/identify.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <sstream>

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
}

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

std::size_t CommandTimeline::at(double time) const {
  const auto it = std::upper_bound(t.begin(), t.end(), time + 1e-9);
  return it == t.begin() ? 0 : static_cast<std::size_t>(it - t.begin() - 1);
}

std::vector<Segment> make_segments(const std::vector<FlightLog>& logs, double max_gap_s, double gap_factor,
                                   std::size_t min_samples) {
  std::vector<Segment> out;
  for (const auto& log : logs) {
    if (log.rows.size() < 2) continue;
    std::vector<double> dts;
    for (std::size_t i = 1; i < log.rows.size(); ++i) dts.push_back(log.rows[i].t - log.rows[i - 1].t);
    const double gap = max_gap_s > 0.0 ? max_gap_s : gap_factor * median(dts);
    auto timeline = std::make_shared<CommandTimeline>();
    for (const auto& r : log.rows) {
      timeline->t.push_back(r.t);
      timeline->u.push_back(r.u);
    }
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
constexpr int kParams[3] = {4, 2, 2};
constexpr int kFirstK[3] = {0, 4, 6};

// A multiple-shooting window: samples i0 .. i0 + n - 1 of one segment.
struct Window {
  const Segment* seg;
  std::size_t seg_index;  // position of seg in the fitter's segments (for its weights)
  std::size_t i0;
  std::size_t n;
};

// Residuals of one window for one group, templated for Ceres' automatic differentiation.
// `k` holds the group's constants, `x0` the window's free initial state.
template <Group G>
struct WindowCost {
  Window w;
  // Row (in the log's command timeline) of the delayed command in force at each sample of the
  // window: [u_vx, u_vy] for the horizontal group, [the group's axis, unused] otherwise.
  std::array<std::vector<std::uint32_t>, 2> cmd;
  const std::vector<double>* weight;  // per-sample robust weights (IRLS), one vector per segment sample
  double inv_sigma;

  template <class T>
  bool operator()(const T* k, const T* x0, T* r) const {
    const Segment& s = *w.seg;
    auto u_at = [&](std::size_t i, int axis, int which) {
      return T(s.commands->u[cmd[static_cast<std::size_t>(which)][i - w.i0]](axis));
    };
    if constexpr (G == Group::kHorizontal) {
      ModelGains<T> kk = ModelGains<T>::Constant(T(1.0));
      for (int i = 0; i < 4; ++i) kk(i) = k[i];
      Eigen::Matrix<T, 2, 1> v(x0[0], x0[1]);
      const Eigen::Matrix<T, 2, 1> still = Eigen::Matrix<T, 2, 1>::Zero();
      for (std::size_t j = 0; j < w.n; ++j) {
        const std::size_t i = w.i0 + j;
        const T sw = T(std::sqrt((*weight)[i]) * inv_sigma);
        // Reported body velocities carry a slowly wandering bias: within a window a constant
        // body-frame offset x0[2], x0[3] (m/s), seen in the world frame through the reported yaw.
        const double c = std::cos(s.yaw[i]), sn = std::sin(s.yaw[i]);
        const T bx = T(c) * x0[2] - T(sn) * x0[3];
        const T by = T(sn) * x0[2] + T(c) * x0[3];
        r[2 * j] = (v(0) + bx - T(s.v_w[i](0))) * sw;
        r[2 * j + 1] = (v(1) + by - T(s.v_w[i](1))) * sw;
        if (j + 1 == w.n) break;
        const T dt = T(s.t[i + 1] - s.t[i]);
        const T psi_mid = T(0.5 * (s.yaw[i] + s.yaw[i + 1]));
        const auto h = horizontal_step<T>(v, psi_mid, u_at(i, 0, 0), u_at(i, 1, 1), kk, dt, still);
        v = Eigen::Matrix<T, 2, 1>(h(2), h(3));
      }
    } else {
      constexpr int axis = G == Group::kZ ? 2 : 3;
      const std::vector<double>& y = G == Group::kZ ? s.z : s.yaw;
      T p = x0[0], v = x0[1];
      for (std::size_t j = 0; j < w.n; ++j) {
        const std::size_t i = w.i0 + j;
        // Reported yaw drifts (a random walk): within a window that is a ramp, x0[2] rad/s.
        T drift = T(0.0);
        if constexpr (G == Group::kYaw) drift = x0[2] * T(s.t[i] - s.t[w.i0]);
        r[j] = (p + drift - T(y[i])) * T(std::sqrt((*weight)[i]) * inv_sigma);
        if (j + 1 == w.n) break;
        const AxisStep<T> a = axis_step<T>(p, v, u_at(i, axis, 0), k[0], k[1], T(s.t[i + 1] - s.t[i]));
        p = a.p;
        v = a.v;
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
  std::vector<std::array<double, 4>> x0;  // per window: initial state and sensor-bias terms
  std::array<double, 16> cov{};  // row-major covariance of k (size kParams^2)
  bool cov_ok = false;
  std::size_t residuals = 0;
};

class GroupFitter {
 public:
  GroupFitter(Group g, const std::vector<Segment>& segs, const IdentOptions& opt, double period, std::size_t n_win)
      : g_(g), opt_(opt), sigma_(noise_level(segs, g)), period_(period) {
    // Windows of n_win samples cut from each segment; a remainder of at least a quarter window is
    // a shorter window of its own.
    const std::size_t min_len = std::max<std::size_t>(10, n_win / 4);
    std::size_t longest = 0;
    for (std::size_t si = 0; si < segs.size(); ++si) {
      const Segment& s = segs[si];
      weights_.emplace_back(s.t.size(), 1.0);
      longest = std::max(longest, s.t.size());
      for (std::size_t i0 = 0; i0 + min_len <= s.t.size(); i0 += n_win)
        windows_.push_back({&s, si, i0, std::min(n_win, s.t.size() - i0)});
    }
    ones_.assign(longest, 1.0);
  }
  std::size_t windows() const { return windows_.size(); }

  // One Ceres solve with the given delays over every `stride`-th window.
  Fit solve(const std::array<int, 2>& delay, const std::array<double, 4>& k0, std::size_t stride, int max_iter,
            bool covariance) {
    Fit f;
    f.k = k0;
    const int np = kParams[static_cast<int>(g_)];
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    std::vector<const Window*> used;
    for (std::size_t i = 0; i < windows_.size(); i += stride) used.push_back(&windows_[i]);
    f.x0.resize(used.size());
    for (std::size_t wi = 0; wi < used.size(); ++wi) {
      const Window& w = *used[wi];
      const Segment& s = *w.seg;
      auto& x0 = f.x0[wi];
      if (g_ == Group::kHorizontal) x0 = {s.v_w[w.i0](0), s.v_w[w.i0](1), 0.0, 0.0};
      else if (g_ == Group::kZ) x0 = {s.z[w.i0], slope(s, s.z, w.i0, 20), 0.0, 0.0};
      else x0 = {s.yaw[w.i0], slope(s, s.yaw, w.i0, 20), 0.0, 0.0};
      ceres::CostFunction* cf = make_cost(w, delay, &weights_[w.seg_index]);
      problem.AddResidualBlock(cf, nullptr, f.k.data(), x0.data());
      f.residuals += w.n * (g_ == Group::kHorizontal ? 2 : 1);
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
    so.function_tolerance = 1e-8;
    ceres::Solver::Summary sum;
    ceres::Solve(so, &problem, &sum);
    f.cost = sum.final_cost;
    if (covariance) {
      ceres::Covariance::Options co;
      co.num_threads = 1;
      ceres::Covariance cov(co);
      std::vector<std::pair<const double*, const double*>> blocks = {{f.k.data(), f.k.data()}};
      if (cov.Compute(blocks, &problem)) {
        cov.GetCovarianceBlock(f.k.data(), f.k.data(), f.cov.data());
        const double per_window = g_ == Group::kHorizontal ? 4.0 : g_ == Group::kYaw ? 3.0 : 2.0;
        const double dof = std::max(1.0, static_cast<double>(f.residuals) - np - per_window * static_cast<double>(used.size()));
        const double s2 = 2.0 * f.cost / dof;
        for (double& c : f.cov) c *= s2;
        f.cov_ok = true;
      }
    }
    return f;
  }

  // Robust weights from the residuals of a fit over all windows (iteratively reweighted least squares).
  void reweight(const Fit& f, const std::array<int, 2>& delay) {
    if (opt_.loss == Loss::kNone) return;
    for (std::size_t wi = 0; wi < windows_.size(); ++wi) {
      const Window& w = windows_[wi];
      const int nr = static_cast<int>(w.n) * (g_ == Group::kHorizontal ? 2 : 1);
      std::vector<double> r(static_cast<std::size_t>(nr));
      std::unique_ptr<ceres::CostFunction> cf(make_cost(w, delay, &ones_));
      const double* params[2] = {f.k.data(), f.x0[wi].data()};
      cf->Evaluate(params, r.data(), nullptr);
      for (std::size_t j = 0; j < w.n; ++j) {
        double e = std::abs(r[j]);
        if (g_ == Group::kHorizontal) e = std::hypot(r[2 * j], r[2 * j + 1]);
        const double c = opt_.loss_scale;
        double wgt = 1.0;
        if (opt_.loss == Loss::kHuber) wgt = e <= c ? 1.0 : c / e;
        else if (opt_.loss == Loss::kCauchy) wgt = 1.0 / (1.0 + (e / c) * (e / c));
        weights_[w.seg_index][w.i0 + j] = wgt;
      }
    }
  }


 private:
  ceres::CostFunction* make_cost(const Window& w, const std::array<int, 2>& delay, const std::vector<double>* weight) const {
    const int nr = static_cast<int>(w.n) * (g_ == Group::kHorizontal ? 2 : 1);
    std::array<std::vector<std::uint32_t>, 2> cmd;
    for (std::size_t which = 0; which < 2; ++which) {
      cmd[which].resize(w.n);
      for (std::size_t j = 0; j < w.n; ++j)
        cmd[which][j] = static_cast<std::uint32_t>(w.seg->commands->at(w.seg->t[w.i0 + j] - delay[which] * period_));
    }
    switch (g_) {
      case Group::kHorizontal:
        return new ceres::AutoDiffCostFunction<WindowCost<Group::kHorizontal>, ceres::DYNAMIC, 4, 4>(
            new WindowCost<Group::kHorizontal>{w, std::move(cmd), weight, 1.0 / sigma_}, nr);
      case Group::kZ:
        return new ceres::AutoDiffCostFunction<WindowCost<Group::kZ>, ceres::DYNAMIC, 2, 2>(
            new WindowCost<Group::kZ>{w, std::move(cmd), weight, 1.0 / sigma_}, nr);
      default:
        return new ceres::AutoDiffCostFunction<WindowCost<Group::kYaw>, ceres::DYNAMIC, 2, 3>(
            new WindowCost<Group::kYaw>{w, std::move(cmd), weight, 1.0 / sigma_}, nr);
    }
  }

  Group g_;
  const IdentOptions& opt_;
  double sigma_;
  double period_;
  std::vector<std::vector<double>> weights_;
  std::vector<Window> windows_;
  std::vector<double> ones_;  // unit weights, as long as the longest segment
};

void check_excitation(const std::vector<FlightLog>& logs, const IdentOptions& opt) {
  static const char* names[4] = {"u_vx", "u_vy", "u_z", "u_yaw"};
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
  const ModelParams nominal = *default_params().model;

  for (Group g : {Group::kHorizontal, Group::kZ, Group::kYaw}) {
    GroupFitter fitter(g, segs, opt, period, n_win);
    if (fitter.windows() < 3)
      throw InputError("ident: the logs hold fewer than 3 windows of " + std::to_string(opt.window_s) + " s without gaps");
    res.windows = fitter.windows();
    const int gi = static_cast<int>(g);
    std::array<double, 4> k0{};
    for (int i = 0; i < kParams[gi]; ++i) k0[static_cast<std::size_t>(i)] = nominal.K(kFirstK[gi] + i);
    // Delay search on a subset of windows: every 4 samples, then every sample around the best;
    // for the horizontal pair first a common delay, then each axis alone.
    const std::size_t stride = std::max<std::size_t>(1, fitter.windows() / 60);
    auto cost_at = [&](std::array<int, 2> d) { return fitter.solve(d, k0, stride, 15, false).cost; };
    auto search = [&](auto make, int lo, int hi, int step) {
      int best = lo;
      double best_cost = 1e300;
      for (int d = lo; d <= hi; d += step) {
        const double c = cost_at(make(d));
        if (c < best_cost) best_cost = c, best = d;
      }
      return best;
    };
    auto common = [](int d) { return std::array<int, 2>{d, d}; };
    int d = search(common, 0, max_delay, 4);
    d = search(common, std::max(0, d - 3), std::min(max_delay, d + 3), 1);
    std::array<int, 2> delay{d, d};
    if (g == Group::kHorizontal) {
      // Each axis alone over the whole range, the other held at its current best.
      for (int axis = 0; axis < 2; ++axis) {
        auto one = [&](int x) {
          std::array<int, 2> dd = delay;
          dd[static_cast<std::size_t>(axis)] = x;
          return dd;
        };
        int b = search(one, 0, max_delay, 4);
        delay[static_cast<std::size_t>(axis)] = search(one, std::max(0, b - 3), std::min(max_delay, b + 3), 1);
      }
    }
    // The subset's choice checked on all windows against its neighbours, one sample either side
    // (per axis for the horizontal pair).
    Fit f = fitter.solve(delay, k0, 1, 50, false);
    for (std::size_t axis = 0; axis < (g == Group::kHorizontal ? 2u : 1u); ++axis) {
      for (int step : {-1, 1}) {
        for (;;) {
          std::array<int, 2> dd = delay;
          dd[axis] += step;
          if (g != Group::kHorizontal) dd[1] = dd[0];
          if (dd[axis] < 0 || dd[axis] > max_delay) break;
          Fit trial = fitter.solve(dd, f.k, 1, 50, false);
          if (trial.cost >= f.cost) break;
          f = trial;
          delay = dd;
        }
      }
    }
    // Robust reweighting (two passes), then the covariance.
    if (opt.loss == Loss::kNone) f = fitter.solve(delay, f.k, 1, 50, true);
    for (int pass = 0; pass < 2 && opt.loss != Loss::kNone; ++pass) {
      fitter.reweight(f, delay);
      f = fitter.solve(delay, f.k, 1, 50, pass == 1);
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

// The command of `axis` in force at sample i's time minus the axis's delay (s).
double u_delayed(const Segment& s, std::size_t i, int axis, const ModelParams& m) {
  return s.commands->u[s.commands->at(s.t[i] - m.delay_s(axis))](axis);
}

// Simulates samples i0 .. i1 - 1 from the measured state at i0 into `out` (same indices).
void simulate_range(const Segment& s, const ModelParams& m, std::size_t i0, std::size_t i1,
                    Simulated& out) {
  Vec2 v = s.v_w[i0];
  double z = s.z[i0], zd = slope(s, s.z, i0, 20);
  double y = s.yaw[i0], r = slope(s, s.yaw, i0, 20);
  const ModelGains<double>& k = m.K;
  for (std::size_t i = i0; i < i1; ++i) {
    out.v_b[i] = rotate_yaw<double>(-s.yaw[i], v);
    out.z[i] = z;
    out.yaw[i] = y;
    if (i + 1 == i1) break;
    const double dt = s.t[i + 1] - s.t[i];
    const auto h = horizontal_step<double>(v, 0.5 * (s.yaw[i] + s.yaw[i + 1]), u_delayed(s, i, 0, m),
                                           u_delayed(s, i, 1, m), k, dt, Vec2::Zero());
    v = Vec2(h(2), h(3));
    const auto az = axis_step<double>(z, zd, u_delayed(s, i, 2, m), k(4), k(5), dt);
    z = az.p, zd = az.v;
    const auto ay = axis_step<double>(y, r, u_delayed(s, i, 3, m), k(6), k(7), dt);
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
  if (!s.t.empty()) simulate_range(s, m, 0, s.t.size(), out);
  return out;
}

Figures evaluate(const std::vector<Segment>& segments, const ModelParams& m) {
  std::array<Acc, 4> free_run, restarted;
  for (const auto& s : segments) {
    const Simulated sim = simulate_segment(s, m);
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
      simulate_range(s, m, i0, i1, w);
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
      f[a].vaf_10s_pct = restarted[a].figures().second;
      f[a].has_vaf_10s = true;
    }
  }
  return f;
}

}  // namespace colibri::ident
