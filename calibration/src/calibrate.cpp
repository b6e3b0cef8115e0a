// Real flights against the simulator, statistic by statistic.
#include "colibri/calibration/calibrate.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "colibri/calibration/statistics.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/sim/replay.hpp"
#include "colibri/sim/simulator.hpp"

namespace colibri::calibration {
namespace {

constexpr double kWiden = 0.25;  // the band: the real range, 25 % wider at each end

FlightLog fly(const Params& p, const CalibrationOptions& o, std::uint64_t seed, const std::vector<sim::RecordedCommand>& cmds,
              const TruthState& start, double end_t) {
  sim::SimOptions so;
  so.plant = sim::parse_plant(o.plant);
  so.seed = seed;
  so.geometric_fixes = false;
  sim::Simulator simulator(p, so);
  FlightLog log;
  log.source = "simulated (seed " + std::to_string(seed) + ")";
  log.groups = sim::replay_log_groups();
  sim::fly_replay(simulator, cmds, start, end_t, [&](const LogRow& r) { log.rows.push_back(r); });
  return log;
}

const char* kAxis[] = {"u_vx to vx", "u_vy to vy", "u_z to vz", "u_yaw to yaw rate"};

}  // namespace

std::vector<double> Statistic::real_values() const {
  std::vector<double> v;
  for (double x : real)
    if (!std::isnan(x)) v.push_back(x);
  return v;
}
double Statistic::lo() const {
  const auto v = real_values();
  return (1.0 - kWiden) * *std::min_element(v.begin(), v.end());
}
double Statistic::hi() const {
  const auto v = real_values();
  return (1.0 + kWiden) * *std::max_element(v.begin(), v.end());
}
double Statistic::simulated_median() const {
  std::vector<double> v = simulated;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}
bool Statistic::inside() const {
  if (!checked || real_values().empty() || simulated.empty()) return true;
  const double m = simulated_median();
  return m >= lo() && m <= hi();
}

Calibration calibrate(const Params& p, const std::vector<FlightLog>& hovers, const std::vector<FlightLog>& pulses,
                      const CalibrationOptions& o) {
  if (hovers.empty() && pulses.empty()) throw InputError("calibrate: no real flights to hold the simulator against");
  if (o.seeds.empty()) throw InputError("calibrate: no seeds");
  Calibration c;
  if (!hovers.empty()) {
    std::vector<Statistic> h = {
        {"true height, std", "cm", 100.0, {}, {}, true},
        {"its 2 s moving average, std", "cm", 100.0, {}, {}, true},
        {"what the average leaves, std", "cm", 100.0, {}, {}, true},
        {"sonar minus truth, std (outliers out)", "cm", 100.0, {}, {}, true},
        {"navdata velocity error, std", "m/s", 1.0, {}, {}, true},
        {"dead reckoning off the truth, per minute", "m", 1.0, {}, {}, true},
        {"true heading's turn over 1 s, std", "rad", 1.0, {}, {}, true},
    };
    auto add = [&](const HoverStats& s, bool real) {
      const double v[] = {s.z_std, s.z_slow_std, s.z_fast_std, s.sonar_error_std, s.velocity_error_std, s.dead_reckoning_per_min,
                          s.heading_turn_std};
      // A real flight's NaN (too short for the statistic) stays, to keep the columns in order.
      for (std::size_t i = 0; i < h.size(); ++i)
        if (real || !std::isnan(v[i])) (real ? h[i].real : h[i].simulated).push_back(v[i]);
    };
    for (const FlightLog& l : hovers) {
      add(hover_statistics(l), true);
      c.hover_sources.push_back(l.source);
    }
    // The firmware's hover with zero commands, at the real flights' height, 2 s more than asked
    // (hover_span starts 2 s in).
    double height = 0.0;
    for (const FlightLog& l : hovers) {
      const auto [t0, t1] = hover_span(l);
      double s = 0.0;
      std::size_t n = 0;
      for (const LogRow& r : l.rows)
        if (r.has_gt && r.t >= t0 && r.t <= t1) s += r.gt(kZ), ++n;
      height += s / static_cast<double>(n) / static_cast<double>(hovers.size());
    }
    TruthState start;
    start.s(kZ) = height;
    for (std::uint64_t seed : o.seeds)
      add(hover_statistics(fly(p, o, seed, {sim::RecordedCommand{0.0, Vec4::Zero(), true}}, start, o.hover_s + 2.0)), false);
    c.rows.insert(c.rows.end(), h.begin(), h.end());
  }
  // Per axis: the fits of every real run of it, and of each seed's replay of each.
  std::map<int, std::vector<PulseFit>> real, simulated;
  for (const FlightLog& l : pulses) {
    const int axis = pulsed_axis(l);
    real[axis].push_back(fit_pulse(l, axis));
    c.pulse_sources.push_back(l.source);
    std::vector<sim::RecordedCommand> cmds;
    for (const LogRow& r : l.rows)
      if (r.has_u) cmds.push_back({r.t, r.u, false});
    for (std::uint64_t seed : o.seeds)
      simulated[axis].push_back(fit_pulse(fly(p, o, seed, cmds, sim::start_state(l.rows.front()), cmds.back().t), axis));
  }
  for (const auto& [axis, fits] : real) {
    const std::string a = kAxis[axis];
    const bool horizontal = axis < 2;
    const char* unit = axis == 3 ? "rad/s" : "m/s";
    std::vector<Statistic> s;
    if (horizontal) {
      s.push_back({a + ": acceleration per unit", "m/s^2", 1.0, {}, {}, true});
      s.push_back({a + ": decay time", "s", 1.0, {}, {}, false});
      s.push_back({a + ": delay", "s", 1.0, {}, {}, false});
    } else {
      s.push_back({a + ": steady gain per unit", unit, 1.0, {}, {}, true});
      s.push_back({a + ": delay plus time constant", "s", 1.0, {}, {}, true});
      s.push_back({a + ": time constant", "s", 1.0, {}, {}, false});
      s.push_back({a + ": delay", "s", 1.0, {}, {}, false});
    }
    s.push_back({a + ": fit", "%", 1.0, {}, {}, false});
    auto add = [&](const PulseFit& f, bool is_real) {
      std::vector<double> v;
      if (horizontal)
        v = {f.accel_gain, f.tau_s, f.delay_s, f.fit_pct};
      else
        v = {f.steady_gain, f.delay_s + f.tau_s, f.tau_s, f.delay_s, f.fit_pct};
      for (std::size_t i = 0; i < s.size(); ++i) (is_real ? s[i].real : s[i].simulated).push_back(v[i]);
    };
    for (const PulseFit& f : fits) add(f, true);
    for (const PulseFit& f : simulated[axis]) add(f, false);
    c.rows.insert(c.rows.end(), s.begin(), s.end());
  }
  return c;
}

std::string markdown(const Calibration& c) {
  std::ostringstream o;
  auto range = [](const std::vector<double>& v, double scale) {
    const double lo = *std::min_element(v.begin(), v.end()) * scale, hi = *std::max_element(v.begin(), v.end()) * scale;
    const int digits = std::max(std::abs(lo), std::abs(hi)) >= 10.0 ? 1 : (std::max(std::abs(lo), std::abs(hi)) >= 1.0 ? 2 : 3);
    return v.size() == 1 || format_fixed(lo, digits) == format_fixed(hi, digits) ? format_fixed(lo, digits)
                                                                                 : format_fixed(lo, digits) + " - " + format_fixed(hi, digits);
  };
  o << "| statistic | unit | real | band | simulated: median (range) | in band |\n|---|---|---|---|---|---|\n";
  for (const Statistic& s : c.rows) {
    if (s.real_values().empty() || s.simulated.empty()) continue;
    o << "| " << s.name << " | " << s.unit << " | ";
    for (std::size_t i = 0; i < s.real.size(); ++i) o << (i ? ", " : "") << (std::isnan(s.real[i]) ? "-" : range({s.real[i]}, s.scale));
    o << " | " << (s.checked ? range({s.lo(), s.hi()}, s.scale) : std::string("(not held)")) << " | "
      << range({s.simulated_median()}, s.scale) << " (" << range(s.simulated, s.scale) << ") | " << (s.checked ? (s.inside() ? "yes" : "**no**") : "") << " |\n";
  }
  return o.str();
}

}  // namespace colibri::calibration
