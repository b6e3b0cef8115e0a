// Free-run simulation of an identified model and its figures (identify.hpp).
#include <algorithm>
#include <cmath>
#include <numeric>

#include "colibri/core/angles.hpp"
#include "colibri/core/model.hpp"
#include "detail.hpp"

namespace colibri::ident {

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

ModelParams IdentResult::model_with_sigma() const {
  ModelParams m = model;
  ModelGains<double> sg;
  for (int i = 0; i < 8; ++i) sg(i) = sigma_K[static_cast<std::size_t>(i)];
  m.sigma_K = sg;
  return m;
}

std::vector<std::pair<std::string, double>> meta_figures(const IdentResult& r, const std::optional<Figures>& vf) {
  std::vector<std::pair<std::string, double>> out;
  static const char* ch[4] = {"vx", "vy", "z", "yaw"};
  for (std::size_t a = 0; a < 4; ++a) {
    out.emplace_back(std::string("fit_pct_train_") + ch[a], r.train[a].nrmse_fit_pct);
    if (vf) out.emplace_back(std::string("fit_pct_validate_") + ch[a], (*vf)[a].nrmse_fit_pct);
    if (r.train[a].has_10s) out.emplace_back(std::string("fit10s_pct_train_") + ch[a], r.train[a].fit_10s_pct);
    if (vf && (*vf)[a].has_10s) out.emplace_back(std::string("fit10s_pct_validate_") + ch[a], (*vf)[a].fit_10s_pct);
  }
  return out;
}

}  // namespace colibri::ident

