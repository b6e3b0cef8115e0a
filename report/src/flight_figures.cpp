// Flight figures from a log (flight_figures.hpp).
#include "colibri/report/flight_figures.hpp"

#include <algorithm>
#include <cmath>

#include "colibri/core/angles.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/odometry.hpp"

namespace colibri::report {

namespace {

struct Acc {
  std::array<double, 4> se{}, max{};
  std::size_t n = 0;
  void add(const Vec4& a, const Vec4& b) {
    for (int i = 0; i < 4; ++i) {
      const double e = i == 3 ? wrap_angle(a(i) - b(i)) : a(i) - b(i);
      se[static_cast<std::size_t>(i)] += e * e;
      max[static_cast<std::size_t>(i)] = std::max(max[static_cast<std::size_t>(i)], std::abs(e));
    }
    ++n;
  }
  std::array<ErrorFigures, 4> figures() const {
    std::array<ErrorFigures, 4> f{};
    for (std::size_t i = 0; i < 4; ++i) f[i] = {n ? std::sqrt(se[i] / static_cast<double>(n)) : 0.0, max[i]};
    return f;
  }
};

}  // namespace

FlightLog mission_rows(const FlightLog& all) {
  if (!all.groups.est) throw InputError(all.source + ": no est_* columns (a log the flight runtime wrote is needed)");
  if (!all.groups.ref) throw InputError(all.source + ": no ref_* columns (a log the flight runtime wrote is needed)");
  FlightLog out;
  out.source = all.source;
  out.groups = all.groups;
  for (const LogRow& r : all.rows)
    if (r.has_est && r.has_ref) out.rows.push_back(r);
  if (out.rows.empty()) throw InputError(all.source + ": no row with an estimate and a reference (no mission flown)");
  for (const LogEvent& e : all.events)
    if (e.t >= out.rows.front().t && e.t <= out.rows.back().t) out.events.push_back(e);
  return out;
}

FlightFigures analyse(const FlightLog& all, double skip_s) {
  const FlightLog log = mission_rows(all);
  const bool truth = log.groups.gt;
  const double t0 = log.rows.front().t;
  Acc est, gt, estimation;
  double pos_se = 0.0;
  DeadReckoner odo(truth ? Vec2(log.rows.front().gt.head<2>()) : Vec2::Zero());
  for (const LogRow& r : log.rows) {
    odo.add(r.nav);
    if (r.t < t0 + skip_s) continue;
    est.add(r.ref, r.est.head<4>());
    if (truth) {
      gt.add(r.ref, r.gt.head<4>());
      estimation.add(r.est.head<4>(), r.gt.head<4>());
      pos_se += (r.est.head<2>() - r.gt.head<2>()).squaredNorm();
    }
  }
  FlightFigures f;
  f.rows = est.n;
  if (est.n == 0) throw InputError(log.source + ": no rows after the first " + std::to_string(skip_s) + " s");
  f.tracking_est = est.figures();
  if (truth) {
    f.tracking_truth = gt.figures();
    f.estimation = estimation.figures();
    f.position_rmse_est = std::sqrt(pos_se / static_cast<double>(est.n));
    f.odometry_end_error = (odo.position() - log.rows.back().gt.head<2>()).norm();
  }
  return f;
}

}  // namespace colibri::report
