// Hover statistics and first-order pulse fits.
#include "colibri/calibration/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "colibri/core/angles.hpp"
#include "colibri/core/command_history.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/model.hpp"
#include "colibri/core/odometry.hpp"

namespace colibri::calibration {
namespace {

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

double stddev(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return v.size() < 2 ? 0.0 : std::sqrt(s / static_cast<double>(v.size() - 1));
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// Centred moving average of y(t) over +-half (the window shrinks at the ends).
std::vector<double> moving_average(const std::vector<double>& t, const std::vector<double>& y, double half) {
  std::vector<double> out(y.size());
  std::size_t lo = 0, hi = 0;
  double sum = 0.0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    while (hi < y.size() && t[hi] <= t[i] + half) sum += y[hi++];
    while (t[lo] < t[i] - half) sum -= y[lo++];
    out[i] = sum / static_cast<double>(hi - lo);
  }
  return out;
}

Vec2 truth_body_velocity(const LogRow& r) { return rotate_yaw<double>(-r.gt(kPsi), r.gt.segment<2>(kXDot)); }

}  // namespace

std::pair<double, double> hover_span(const FlightLog& log) {
  std::vector<double> airborne;
  for (const LogRow& r : log.rows)
    if (r.has_gt && r.gt(kZ) > 0.3) airborne.push_back(r.gt(kZ));
  if (!log.groups.gt || airborne.size() < 10) throw InputError(log.source + ": no hover with ground truth (gt_z over 0.3 m)");
  const double h = median(airborne);
  double first = std::numeric_limits<double>::quiet_NaN(), last = first;
  for (const LogRow& r : log.rows) {
    if (!r.has_gt || std::abs(r.gt(kZ) - h) > 0.15) continue;
    if (std::isnan(first)) first = r.t;
    last = r.t;
  }
  const double t0 = first + 2.0;
  if (!(last - t0 >= 10.0))
    throw InputError(log.source + ": under 10 s of steady hover (true height within 0.15 m of " + std::to_string(h) + " m)");
  return {t0, last};
}

HoverStats hover_statistics(const FlightLog& log) {
  HoverStats s;
  std::tie(s.t0, s.t1) = hover_span(log);
  std::vector<const LogRow*> rows;
  for (const LogRow& r : log.rows)
    if (r.has_gt && r.t >= s.t0 && r.t <= s.t1) rows.push_back(&r);
  std::vector<double> t, z, psi;
  for (const LogRow* r : rows) t.push_back(r->t), z.push_back(r->gt(kZ)), psi.push_back(r->gt(kPsi));
  psi = unwrap_angles(std::move(psi));
  s.z_std = stddev(z);
  const std::vector<double> slow = moving_average(t, z, 1.0);
  std::vector<double> fast(z.size());
  for (std::size_t i = 0; i < z.size(); ++i) fast[i] = z[i] - slow[i];
  s.z_slow_std = stddev(slow);
  s.z_fast_std = stddev(fast);
  // The sonar's error without its echoes: more than 0.1 m off the median error is an outlier.
  std::vector<double> err, sonar_err;
  for (const LogRow* r : rows) err.push_back(r->nav.z - r->gt(kZ));
  const double med = median(err);
  for (double e : err)
    if (std::abs(e - med) <= 0.1) sonar_err.push_back(e);
  s.sonar_error_std = stddev(sonar_err);
  // Quiet rows: the heading turns under 0.3 rad in the second around them (no commanded turn).
  std::vector<double> turn(rows.size());
  std::vector<bool> quiet(rows.size());
  {
    std::size_t lo = 0, hi = 0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      while (t[lo] < t[i] - 0.5) ++lo;
      while (hi + 1 < rows.size() && t[hi + 1] <= t[i] + 0.5) ++hi;
      turn[i] = psi[hi] - psi[lo];
      quiet[i] = std::abs(turn[i]) < 0.3 && t[i] - t.front() >= 0.5 && t.back() - t[i] >= 0.5;
    }
  }
  std::vector<double> quiet_turn;
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (quiet[i]) quiet_turn.push_back(turn[i]);
  s.heading_turn_std = stddev(quiet_turn);
  // The frame turn that best maps the truth's body velocity onto the reported one.
  double cross = 0.0, dot = 0.0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (!quiet[i]) continue;
    const Vec2 g = truth_body_velocity(*rows[i]), n(rows[i]->nav.vx_b, rows[i]->nav.vy_b);
    cross += g(0) * n(1) - g(1) * n(0);
    dot += g.dot(n);
  }
  s.velocity_frame_yaw = std::atan2(cross, dot);
  std::vector<double> ex, ey;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (!quiet[i]) continue;
    const Vec2 g = rotate_yaw<double>(s.velocity_frame_yaw, truth_body_velocity(*rows[i]));
    ex.push_back(rows[i]->nav.vx_b - g(0));
    ey.push_back(rows[i]->nav.vy_b - g(1));
  }
  s.velocity_error_std = std::sqrt(0.5 * (stddev(ex) * stddev(ex) + stddev(ey) * stddev(ey)));
  // Dead reckoning over the longest quiet stretch, on the true heading.
  std::size_t best_a = 0, best_b = 0;
  for (std::size_t a = 0; a < rows.size();) {
    if (!quiet[a]) {
      ++a;
      continue;
    }
    std::size_t b = a;
    while (b + 1 < rows.size() && quiet[b + 1]) ++b;
    if (t[b] - t[a] > t[best_b] - t[best_a]) best_a = a, best_b = b;
    a = b + 1;
  }
  s.quiet_s = t[best_b] - t[best_a];
  // A rate per minute from a few seconds says little: under 20 s, none.
  if (s.quiet_s < 20.0) return s;
  DeadReckoner dr;
  Vec2 start_dr = Vec2::Zero();
  for (std::size_t i = best_a; i <= best_b; ++i) {
    NavSample n = rows[i]->nav;
    n.yaw = wrap_angle(rows[i]->gt(kPsi) - s.velocity_frame_yaw);
    const Vec2 p = dr.add(n);
    if (i == best_a) start_dr = p;
  }
  const Vec2 moved_truth = rows[best_b]->gt.head<2>() - rows[best_a]->gt.head<2>();
  s.dead_reckoning_per_min = ((dr.position() - start_dr) - moved_truth).norm() * 60.0 / s.quiet_s;
  return s;
}

int pulsed_axis(const FlightLog& log) {
  std::array<bool, 4> used{};
  for (const LogRow& r : log.rows)
    for (int a = 0; a < 4; ++a) used[static_cast<std::size_t>(a)] = used[static_cast<std::size_t>(a)] || (r.has_u && r.u(a) != 0.0);
  int axis = -1, n = 0;
  for (int a = 0; a < 4; ++a)
    if (used[static_cast<std::size_t>(a)]) axis = a, ++n;
  if (n != 1)
    throw InputError(log.source + ": a pulse run pulses one command channel; this log " +
                     (n == 0 ? std::string("has no command") : "commands " + std::to_string(n) + " channels"));
  return axis;
}

PulseFit fit_pulse(const FlightLog& log, int axis) {
  std::vector<double> t, v;
  CommandHistory commands;
  double first_command = std::numeric_limits<double>::infinity();
  for (const LogRow& r : log.rows) {
    if (r.has_u) commands.push(r.t, r.u), first_command = std::min(first_command, r.t);
    if (!r.has_gt) continue;
    t.push_back(r.t);
    v.push_back(axis < 2 ? truth_body_velocity(r)(axis) : r.gt(axis == 2 ? kZDot : kPsiDot));
  }
  if (t.size() < 20) throw InputError(log.source + ": too few rows with ground truth for a pulse fit");
  // The unit-gain response on a 5 ms grid, read at the samples' times.
  constexpr double h = 0.005;
  const auto steps = static_cast<std::size_t>(std::ceil((t.back() - t.front()) / h)) + 1;
  std::vector<std::size_t> at(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) at[i] = static_cast<std::size_t>(std::lround((t[i] - t.front()) / h));
  const double v0 = v.front(), vm = mean(v);
  double scale = 0.0;
  for (double x : v) scale += (x - vm) * (x - vm);
  PulseFit best;
  best.axis = axis;
  double best_sse = std::numeric_limits<double>::infinity();
  std::vector<double> x(steps), free(steps);
  for (int di = 0; di <= 80; ++di) {
    const double delay = 0.01 * di;
    std::vector<double> u(steps);
    // Before the log's first command, that command is taken as in force (as identification does).
    for (std::size_t k = 0; k < steps; ++k)
      u[k] = commands.at(std::max(first_command, t.front() + static_cast<double>(k) * h - delay))(axis);
    for (int ti = 0; ti <= 60; ++ti) {
      const double tau = 0.05 * std::pow(600.0, ti / 60.0);  // 0.05 to 30 s
      const AxisDiscretization<double> q = axis_discretization<double>(1.0 / tau, h);
      AxisStep<double> unit{0.0, 0.0}, rest{0.0, v0};
      for (std::size_t k = 0; k < steps; ++k) {
        x[k] = unit.v;
        free[k] = rest.v;
        unit = axis_step<double, double>(0.0, unit.v, u[k], tau, q);
        rest = axis_step<double, double>(0.0, rest.v, 0.0, tau, q);
      }
      double sxx = 0.0, sxy = 0.0;
      for (std::size_t i = 0; i < t.size(); ++i) sxx += x[at[i]] * x[at[i]], sxy += x[at[i]] * (v[i] - free[at[i]]);
      if (sxx <= 0.0) continue;
      const double gain = sxy / sxx;  // acceleration per unit command (x is the response to k = 1)
      double sse = 0.0;
      for (std::size_t i = 0; i < t.size(); ++i) {
        const double e = v[i] - free[at[i]] - gain * x[at[i]];
        sse += e * e;
      }
      if (sse < best_sse) {
        best_sse = sse;
        best.steady_gain = gain;
        best.tau_s = tau;
        best.delay_s = delay;
      }
    }
  }
  best.accel_gain = best.steady_gain;
  best.steady_gain *= best.tau_s;
  best.fit_pct = 100.0 * (1.0 - std::sqrt(best_sse / scale));
  return best;
}

}  // namespace colibri::calibration
