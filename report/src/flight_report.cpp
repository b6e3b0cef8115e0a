// Flight report: tables and gnuplot figures (flight_report.hpp).
#include "colibri/report/flight_report.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "colibri/core/files.hpp"
#include "colibri/core/odometry.hpp"
#include "colibri/report/paper.hpp"
#include "colibri/report/plot.hpp"

namespace colibri::report {

namespace {

constexpr const char* kAxis[4] = {"x", "y", "z", "yaw"};
constexpr const char* kUnit[4] = {"m", "m", "m", "rad"};

std::string num(double v, int p = 4) { return format_fixed(v, p); }

}  // namespace

std::string flight_table(const FlightFigures& f) {
  std::ostringstream o;
  char head[160];
  std::snprintf(head, sizeof head, "%-50s %8s %8s %8s %9s\n", ("errors after the settling time, " + std::to_string(f.rows) + " rows").c_str(), "x (m)", "y (m)", "z (m)", "yaw (rad)");
  o << head;
  auto row = [&](const char* name, const std::array<ErrorFigures, 4>& e, bool max) {
    char line[160];
    std::snprintf(line, sizeof line, "%-50s %8.4f %8.4f %8.4f %9.4f\n", name, max ? e[0].max : e[0].rmse, max ? e[1].max : e[1].rmse,
                  max ? e[2].max : e[2].rmse, max ? e[3].max : e[3].rmse);
    o << line;
  };
  if (f.tracking_truth) {
    row("RMSE, reference - truth", *f.tracking_truth, false);
    row("max error, reference - truth", *f.tracking_truth, true);
  }
  row("RMSE, reference - estimate (the paper's measure)", f.tracking_est, false);
  row("max error, reference - estimate", f.tracking_est, true);
  if (f.estimation) row("RMSE, estimate - truth", *f.estimation, false);
  auto rmse_only = [](const PaperTable& t) {
    std::array<ErrorFigures, 4> e{};
    for (int a = 0; a < 4; ++a) e[static_cast<std::size_t>(a)].rmse = t.rmse(a);
    return e;
  };
  const std::array<ErrorFigures, 4> t1 = rmse_only(kTableI), t2 = rmse_only(kTableII);
  row("the paper's Table I (circle), RMSE", t1, false);
  row("the paper's Table II (figure eight), RMSE", t2, false);
  if (f.position_rmse_est)
    o << "horizontal position: filter RMSE " << num(*f.position_rmse_est) << " m; dead reckoning ends "
      << num(*f.odometry_end_error, 3) << " m off\n";
  return o.str();
}

void write_flight_report(const std::filesystem::path& dir, const FlightLog& all, const FlightFigures& f, double skip_s,
                         const std::string& command) {
  const FlightLog log = mission_rows(all);  // what analyse() measured: the mission, not the take-off
  std::filesystem::create_directories(dir);
  const bool truth = log.groups.gt;
  // Data: t, ref x y z yaw, est x y z yaw, gt x y z yaw, odometry x y, vision x y (NaN: none).
  std::ostringstream data;
  data.precision(7);
  DeadReckoner odo(truth ? Vec2(log.rows.front().gt.head<2>()) : Vec2(log.rows.front().est.head<2>()));
  const double t0 = log.rows.front().t;
  for (const LogRow& r : log.rows) {
    const Vec2& o = odo.add(r.nav);
    data << r.t - t0;
    for (int i = 0; i < 4; ++i) data << ' ' << r.ref(i);
    for (int i = 0; i < 4; ++i) data << ' ' << r.est(i);
    for (int i = 0; i < 4; ++i) data << ' ' << (truth ? r.gt(i) : std::nan(""));
    data << ' ' << o(0) << ' ' << o(1);
    if (r.has_vis) data << ' ' << r.vis.x_w << ' ' << r.vis.y_w << '\n';
    else data << " NaN NaN\n";
  }
  const auto data_path = dir / "flight_data.txt";
  write_file_atomic(data_path, data.str());
  // Built by appending: GCC 12 warns falsely (-Wrestrict) on "'" + std::string.
  std::string d(1, '\'');
  d += data_path.string();
  d += '\'';
  std::ostringstream gp;
  gp << "set grid\nset key top right\nset datafile missing 'NaN'\n";
  for (const char* term : {"pngcairo size 1100,900", "svg size 1100,900"}) {
    const bool png = std::string(term).rfind("png", 0) == 0;
    const std::string ext(png ? ".png" : ".svg");
    // Each axis against its reference.
    gp << "set terminal " << term << "\nset output '" << (dir / ("axes" + ext)).string() << "'\n";
    gp << "set multiplot layout 4,1 title 'each axis against its reference'\nunset xlabel\n";
    for (int a = 0; a < 4; ++a) {
      if (a == 3) gp << "set xlabel 'time (s)'\n";
      gp << "set ylabel '" << kAxis[a] << " (" << kUnit[a] << ")'\n";
      gp << "plot " << d << " using 1:" << 2 + a << " with lines lw 2 lc rgb '#999999' title 'reference', " << d
         << " using 1:" << 6 + a << " with lines lw 1 lc rgb '#1f77b4' title 'filter'";
      if (truth) gp << ", " << d << " using 1:" << 10 + a << " with lines lw 1 lc rgb '#d62728' title 'truth'";
      gp << "\n";
    }
    gp << "unset multiplot\nset output\n";
    // Top view.
    gp << "set terminal " << (png ? "pngcairo size 800,800" : "svg size 800,800") << "\nset output '"
       << (dir / ("topview" + ext)).string() << "'\n";
    gp << "set size ratio -1\nset title 'top view (XY)'\nset xlabel 'x (m)'\nset ylabel 'y (m)'\n";
    gp << "plot " << d << " using 2:3 with lines lw 2 lc rgb '#999999' title 'reference', " << d
       << " using 6:7 with lines lw 1 lc rgb '#1f77b4' title 'filter'";
    if (truth) gp << ", " << d << " using 10:11 with lines lw 1 lc rgb '#d62728' title 'truth'";
    gp << "\nset size noratio\nunset title\nset output\n";
    // Odometry against filter against vision against truth (Figs. 3 and 12).
    gp << "set terminal " << (png ? "pngcairo size 1100,900" : "svg size 1100,900") << "\nset output '"
       << (dir / ("estimation" + ext)).string() << "'\n";
    gp << "set multiplot layout 2,1 title 'odometry, filter, vision and truth (as in the paper, Figs. 3 and 12)'\n";
    gp << "set xlabel 'time (s)'\nset ylabel 'x (m)'\n";
    gp << "plot " << d << " using 1:14 with lines lw 1 dt 4 lc rgb '#2ca02c' title 'odometry', " << d
       << " using 1:6 with lines lw 2 lc rgb '#1f77b4' title 'filter', " << d
       << " using 1:16 with points pt 7 ps 0.3 lc rgb '#ff7f0e' title 'vision'";
    if (truth) gp << ", " << d << " using 1:10 with lines lw 1 lc rgb '#d62728' title 'truth'";
    gp << "\nset size ratio -1\nset xlabel 'x (m)'\nset ylabel 'y (m)'\n";
    gp << "plot " << d << " using 14:15 with lines lw 1 dt 4 lc rgb '#2ca02c' title 'odometry', " << d
       << " using 6:7 with lines lw 2 lc rgb '#1f77b4' title 'filter', " << d
       << " using 16:17 with points pt 7 ps 0.3 lc rgb '#ff7f0e' title 'vision'";
    if (truth) gp << ", " << d << " using 10:11 with lines lw 1 lc rgb '#d62728' title 'truth'";
    gp << "\nset size noratio\nunset multiplot\nset output\n";
  }
  const auto script = dir / "flight.gp";
  write_file_atomic(script, gp.str());
  run_gnuplot(script);

  std::ostringstream md;
  md << "# Flight report\n\nMade by `" << command << "` from `" << log.source << "` (" << log.rows.size() << " rows, "
     << num(log.rows.back().t - t0, 1) << " s); errors after the first " << num(skip_s, 1) << " s.\n\n";
  auto table = [&](const char* title, const std::array<ErrorFigures, 4>& e) {
    md << "### " << title << "\n\n| | x (m) | y (m) | z (m) | yaw (rad) |\n|---|---|---|---|---|\n";
    md << "| RMSE | " << num(e[0].rmse) << " | " << num(e[1].rmse) << " | " << num(e[2].rmse) << " | " << num(e[3].rmse) << " |\n";
    md << "| max error | " << num(e[0].max) << " | " << num(e[1].max) << " | " << num(e[2].max) << " | " << num(e[3].max)
       << " |\n\n";
  };
  md << "## Tracking errors\n\n";
  if (f.tracking_truth) table("reference - truth (what the vehicle did)", *f.tracking_truth);
  table("reference - filter estimate (what the paper could measure)", f.tracking_est);
  if (f.estimation) table("filter estimate - truth", *f.estimation);
  md << "### The paper's published errors\n\n| | x (m) | y (m) | z (m) | yaw (rad) |\n|---|---|---|---|---|\n";
  const char* names[4] = {"Table I (circle) RMSE", "Table I max error", "Table II (figure eight) RMSE", "Table II max error"};
  for (int k = 0; k < 4; ++k) {
    const PaperTable& t = k < 2 ? kTableI : kTableII;
    const Vec4& v = k % 2 == 0 ? t.rmse : t.max;
    md << "| " << names[k] << " | " << num(v[0]) << " | " << num(v[1]) << " | " << num(v[2]) << " | " << num(v[3]) << " |\n";
  }
  md << "\n";
  if (f.position_rmse_est)
    md << "Horizontal position: the filter's RMSE against truth is " << num(*f.position_rmse_est)
       << " m; dead reckoning (navdata velocities rotated by the reported yaw and integrated) ends "
       << num(*f.odometry_end_error, 3) << " m off.\n\n";
  std::size_t events = 0;
  std::ostringstream ev;
  for (const LogRow& r : log.rows)
    if (!r.event.empty() && ++events <= 20) ev << "- " << num(r.t - t0, 3) << " s: " << r.event << "\n";
  md << "## Events\n\n" << (events ? ev.str() : "none\n");
  if (events > 20) md << "- ... and " << events - 20 << " more\n";
  md << "\n## Figures\n\n![each axis against its reference](axes.png)\n\n![top view](topview.png)\n\n"
        "![odometry, filter, vision, truth](estimation.png)\n";
  write_file_atomic(dir / "report.md", md.str());
}

}  // namespace colibri::report
