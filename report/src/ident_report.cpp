// Identification report: markdown table and Fig. 2-style plots through gnuplot.
#include "colibri/report/ident_report.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/report/plot.hpp"

namespace colibri::report {
namespace {

constexpr const char* kChannel[4] = {"vx", "vy", "z", "yaw"};
constexpr const char* kUnit[4] = {"m/s", "m/s", "m", "rad"};

std::string f2(double v, int p = 2) { return format_fixed(v, p); }

// K index of each channel's gain and damping.
constexpr int kGain[4] = {0, 2, 4, 6};

}  // namespace

std::string ident_table(const IdentResult& r, const std::optional<Figures>& v) {
  std::ostringstream o;
  o << "axis  gain K (+-1 sigma)    damping K (+-1 sigma)  delay s  fit % train  VAF % train  fit10s % train  VAF10s % train";
  if (v) o << "  fit % valid  VAF % valid  fit10s % valid  VAF10s % valid";
  o << "\n";
  for (int a = 0; a < 4; ++a) {
    const int g = kGain[a];
    char line[256];
    const auto& t = r.train[static_cast<std::size_t>(a)];
    std::snprintf(line, sizeof line, "%-4s  K%d %7.4f +- %6.4f   K%d %7.4f +- %6.4f    %6.3f   %10.1f  %11.1f  %14s  %14s", kChannel[a],
                  g + 1, r.model.K(g), r.sigma_K[static_cast<std::size_t>(g)], g + 2, r.model.K(g + 1),
                  r.sigma_K[static_cast<std::size_t>(g + 1)], r.model.delay_s(a), t.nrmse_fit_pct, t.vaf_pct,
                  t.has_10s ? f2(t.fit_10s_pct, 1).c_str() : "-", t.has_10s ? f2(t.vaf_10s_pct, 1).c_str() : "-");
    o << line;
    if (v) {
      const auto& x = (*v)[static_cast<std::size_t>(a)];
      std::snprintf(line, sizeof line, "  %11.1f  %11.1f  %14s  %14s", x.nrmse_fit_pct, x.vaf_pct,
                    x.has_10s ? f2(x.fit_10s_pct, 1).c_str() : "-", x.has_10s ? f2(x.vaf_10s_pct, 1).c_str() : "-");
      o << line;
    }
    if (!r.identified[static_cast<std::size_t>(a)]) o << "  (not identified: kept)";
    o << "\n";
  }
  return o.str();
}

namespace {

void write_shown(const std::filesystem::path& dir, const IdentResult& r, const std::optional<Figures>& validation,
                 const Segment& shown, const std::string& shown_label, const std::string& command) {
  std::filesystem::create_directories(dir);
  const Simulated sim = simulate_segment(shown, r.model);
  // Data for the plots: t, then measured and simulated per channel.
  std::ostringstream data;
  data.precision(9);
  for (std::size_t i = 0; i < shown.t.size(); ++i) {
    data << shown.t[i] - shown.t[0] << ' ' << shown.v_b[i](0) << ' ' << sim.v_b[i](0) << ' ' << shown.v_b[i](1) << ' '
         << sim.v_b[i](1) << ' ' << shown.z[i] << ' ' << sim.z[i] << ' ' << shown.yaw[i] << ' ' << sim.yaw[i] << '\n';
  }
  const auto data_path = dir / "fig2_data.txt";
  write_file_atomic(data_path, data.str());
  std::ostringstream gp;
  gp << "set datafile separator ' '\nset grid\nset key top right\n";
  for (int a = 0; a < 4; ++a) {
    const int cm = 2 + 2 * a, cs = cm + 1;
    for (const char* term : {"pngcairo size 1000,700", "svg size 1000,700"}) {
      const bool png = std::string(term).rfind("png", 0) == 0;
      const auto out = dir / ("fig2_" + std::string(kChannel[a]) + (png ? ".png" : ".svg"));
      gp << "set terminal " << term << "\nset output '" << out.string() << "'\n";
      gp << "set multiplot layout 2,1 title '" << kChannel[a] << ": measured and model (2) driven by the same commands, "
         << shown_label << "'\n";
      gp << "set ylabel '" << kChannel[a] << " (" << kUnit[a] << ")'\nunset xlabel\n";
      gp << "plot '" << data_path.string() << "' using 1:" << cm << " with lines lw 1 lc rgb '#1f77b4' title 'measured', '' using 1:"
         << cs << " with lines lw 2 lc rgb '#d62728' title 'simulated (free run)'\n";
      gp << "set ylabel 'residual (" << kUnit[a] << ")'\nset xlabel 'time (s)'\n";
      gp << "plot '" << data_path.string() << "' using 1:($" << cm << "-$" << cs
         << ") with lines lw 1 lc rgb '#555555' title 'measured - simulated'\n";
      gp << "unset multiplot\nset output\n";
    }
  }
  const auto script = dir / "fig2.gp";
  write_file_atomic(script, gp.str());
  run_gnuplot(script);

  std::ostringstream md;
  md << "# Identification report\n\n";
  md << "Made by `" << command << "`.\n\n";
  md << "Model (2)/(3) fitted by output error with multiple shooting (docs/ident.md) on " << r.samples << " samples ("
     << r.windows << " windows per axis).\n\n";
  md << "| axis | gain | damping | delay (s) | fit % train | VAF % train | fit 10 s % train | VAF 10 s % train";
  if (validation) md << " | fit % valid | VAF % valid | fit 10 s % valid | VAF 10 s % valid";
  md << " |\n|---|---|---|---|---|---|---|---";
  if (validation) md << "|---|---|---|---";
  md << "|\n";
  for (int a = 0; a < 4; ++a) {
    const int g = kGain[a];
    const auto& t = r.train[static_cast<std::size_t>(a)];
    md << "| " << kChannel[a] << " | K" << g + 1 << " = " << f2(r.model.K(g), 4) << " +- " << f2(r.sigma_K[static_cast<std::size_t>(g)], 4)
       << " | K" << g + 2 << " = " << f2(r.model.K(g + 1), 4) << " +- " << f2(r.sigma_K[static_cast<std::size_t>(g + 1)], 4) << " | "
       << f2(r.model.delay_s(a), 3) << " | " << f2(t.nrmse_fit_pct, 1) << " | " << f2(t.vaf_pct, 1) << " | "
       << (t.has_10s ? f2(t.fit_10s_pct, 1) : "-") << " | " << (t.has_10s ? f2(t.vaf_10s_pct, 1) : "-");
    if (validation) {
      const auto& v = (*validation)[static_cast<std::size_t>(a)];
      md << " | " << f2(v.nrmse_fit_pct, 1) << " | " << f2(v.vaf_pct, 1) << " | " << (v.has_10s ? f2(v.fit_10s_pct, 1) : "-") << " | "
         << (v.has_10s ? f2(v.vaf_10s_pct, 1) : "-");
    }
    md << " |\n";
  }
  md << "\nfit % = 100 (1 - |y - y_hat| / |y - mean(y)|) of a free-run simulation over each flight; VAF % = 100 (1 - "
        "var(y - y_hat) / var(y)); the 10 s figures restart the simulation from the measured state every 10 s (z and "
        "yaw integrate). Measurement noise caps fit %: even a perfect model reaches only 100 (1 - sigma_noise / "
        "std(y)).\n\n";
  if (!r.warnings.empty()) {
    md << "## Warnings\n\n";
    for (const auto& w : r.warnings) md << "- " << w << "\n";
    md << "\n";
  }
  md << "## Measured against simulated (" << shown_label << ")\n\n";
  md << "Like the paper's Fig. 2: the identified model driven by the logged commands, from the flight's first "
        "measured state, without any correction along the way.\n\n";
  for (int a = 0; a < 4; ++a)
    md << "![" << kChannel[a] << "](fig2_" << kChannel[a] << ".png)\n\n";
  write_file_atomic(dir / "report.md", md.str());
}

}  // namespace

void write_ident_report(const std::filesystem::path& dir, const IdentResult& r, const std::optional<Figures>& validation,
                        const std::vector<Segment>& segments, bool held_out, const std::string& command) {
  if (segments.empty()) throw InputError("ident report: no segment of the flights to show");
  std::size_t longest = 0;
  for (std::size_t i = 1; i < segments.size(); ++i)
    if (segments[i].t.size() > segments[longest].t.size()) longest = i;
  const std::string label = std::string(held_out ? "validation flight " : "training flight ") +
                            std::filesystem::path(segments[longest].source).filename().string();
  write_shown(dir, r, validation, segments[longest], label, command);
}

}  // namespace colibri::report
