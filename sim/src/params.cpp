// The simulator's section of the parameter file (params.hpp): its key table, validate(), reader,
// writer and defaults.
#include "colibri/sim/params.hpp"

#include <yaml-cpp/yaml.h>

#include <numbers>
#include <stdexcept>

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/core/param_tables.hpp"
#include "colibri/core/yaml_reader.hpp"

namespace colibri::sim {

using namespace params_rules;

namespace {

inline const Scalar<ArdronePlantParams> kArdroneKeys[] = {
    {"euler_angle_max", &ArdronePlantParams::euler_angle_max, Range{0.0, 0.6, true, false, "must be in (0, 0.6] rad"}, "rad"},
    {"lateral_tilt_ratio", &ArdronePlantParams::lateral_tilt_ratio, Range{0.5, 2.0, false, false, "must be in [0.5, 2]"}, nullptr},
    {"control_vz_max", &ArdronePlantParams::control_vz_max, kPositive, "m/s"},
    {"control_yaw", &ArdronePlantParams::control_yaw, kPositive, "rad/s"},
    {"attitude_frequency", &ArdronePlantParams::attitude_frequency, kPositive, "rad/s"},
    {"attitude_damping", &ArdronePlantParams::attitude_damping, kPositive, nullptr},
    {"drag_linear", &ArdronePlantParams::drag_linear, kNonNeg, "1/s"},
    {"drag_quadratic", &ArdronePlantParams::drag_quadratic, kNonNeg, "1/m"},
    {"lateral_drag_ratio", &ArdronePlantParams::lateral_drag_ratio, Range{0.2, 5.0, false, false, "must be in [0.2, 5]"}, nullptr},
    {"vz_time_constant", &ArdronePlantParams::vz_time_constant, kPositive, "s"},
    {"yaw_rate_time_constant", &ArdronePlantParams::yaw_rate_time_constant, kPositive, "s"},
    {"command_delay", &ArdronePlantParams::command_delay, kDelay, "s"},
    {"vertical_delay", &ArdronePlantParams::vertical_delay, kDelay, "s"},
    {"altitude_max", &ArdronePlantParams::altitude_max, kPositive, "m"},
    {"hover_velocity_gain", &ArdronePlantParams::hover_velocity_gain, kPositive, "1/s"},
    {"hover_position_gain", &ArdronePlantParams::hover_position_gain, kNonNeg, "1/s^2"},
    {"hover_fix_speed", &ArdronePlantParams::hover_fix_speed, kPositive, "m/s"},
};

inline const Scalar<NavdataSimParams> kNavdataKeys[] = {
    {"rate", &NavdataSimParams::rate, Range{0.0, 2000.0, true, false, "must be in (0, 2000] Hz"}, "Hz"},
    {"altitude_noise", &NavdataSimParams::altitude_noise, kNonNeg, "m"},
    {"altitude_noise_tilt", &NavdataSimParams::altitude_noise_tilt, kNonNeg, "m/rad"},
    {"altitude_offset", &NavdataSimParams::altitude_offset, kNonNeg, "m"},
    {"altitude_offset_time", &NavdataSimParams::altitude_offset_time, kPositive, "s"},
    {"altitude_outlier_probability", &NavdataSimParams::altitude_outlier_probability, kProb, nullptr},
    {"altitude_outlier_size", &NavdataSimParams::altitude_outlier_size, kNonNeg, "m"},
    {"velocity_noise", &NavdataSimParams::velocity_noise, kNonNeg, "m/s"},
    {"velocity_bias", &NavdataSimParams::velocity_bias, kNonNeg, "m/s"},
    {"velocity_bias_time", &NavdataSimParams::velocity_bias_time, kPositive, "s"},
    {"yaw_noise", &NavdataSimParams::yaw_noise, kNonNeg, "rad"},
    {"yaw_drift", &NavdataSimParams::yaw_drift, kNonNeg, "rad/s"},
    {"yaw_drift_time", &NavdataSimParams::yaw_drift_time, kPositive, "s"},
    {"attitude_noise", &NavdataSimParams::attitude_noise, kNonNeg, "rad"},
    {"loss_probability", &NavdataSimParams::loss_probability, kProb, nullptr},
    {"burst_rate", &NavdataSimParams::burst_rate, kNonNeg, "1/s"},
    {"burst_duration", &NavdataSimParams::burst_duration, kNonNeg, "s"},
    {"burst_packet_rate", &NavdataSimParams::burst_packet_rate, kPositive, "Hz"},
};

inline const Scalar<DisturbanceParams> kDisturbanceKeys[] = {
    {"height_slow", &DisturbanceParams::height_slow, kNonNeg, "m, std of the slow height wander"},
    {"height_slow_time", &DisturbanceParams::height_slow_time, kPositive, "s"},
    {"height_fast", &DisturbanceParams::height_fast, kNonNeg, "m, std of the fast one"},
    {"height_fast_time", &DisturbanceParams::height_fast_time, kPositive, "s"},
    {"heading", &DisturbanceParams::heading, kNonNeg, "rad, std of the heading wander"},
    {"heading_time", &DisturbanceParams::heading_time, kPositive, "s"},
};

inline const Scalar<CameraSimParams> kCameraSimKeys[] = {
    {"rate", &CameraSimParams::rate, Range{0.0, 240.0, true, false, "must be in (0, 240] Hz"}, "Hz"},
    {"latency", &CameraSimParams::latency, kDelay, "s"},
    {"max_range", &CameraSimParams::max_range, kPositive, "m"},
    {"fix_noise", &CameraSimParams::fix_noise, kNonNeg, "m"},
    {"blur_sigma", &CameraSimParams::blur_sigma, kNonNeg, "px"},
    {"pixel_noise", &CameraSimParams::pixel_noise, kNonNeg, "grey levels"},
    {"illumination_std", &CameraSimParams::illumination_std, Range{0.0, 0.5, false, false, "must be in [0, 0.5]"}, nullptr},
};

// A schedule (pushes, wind steps: anything with a time t, s): each time at least 0 and later
// than the one before; the first that is not is named, as `list[i].t`.
template <class Item>
std::optional<ParamIssue> check_schedule(const std::vector<Item>& items, const std::string& list, const char* what) {
  double last = -1.0;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const std::string key = list + "[" + std::to_string(i) + "].t";
    if (auto why = kNonNeg.check(items[i].t)) return ParamIssue{key, *why};
    if (items[i].t <= last) return ParamIssue{key, std::string(what) + " must come in increasing time"};
    last = items[i].t;
  }
  return std::nullopt;
}

}  // namespace

std::optional<ParamIssue> SimParams::validate() const {
  if (auto why = kStep.check(step)) return ParamIssue{"step", *why};
  if (auto e = check_scalars(ardrone, kArdroneKeys, "ardrone.")) return e;
  if (auto e = check_scalars(navdata, kNavdataKeys, "navdata.")) return e;
  if (auto e = check_scalars(disturbance, kDisturbanceKeys, "disturbance.")) return e;
  if (!ardrone.preset.empty() && !ardrone_preset(ardrone.preset))
    return ParamIssue{"ardrone.preset", "unknown preset \"" + ardrone.preset + "\" (expected paper or indoor)"};
  if (auto why = kNonNeg.check(wind.gust_std)) return ParamIssue{"wind.gust_std", *why};
  if (auto why = kPositive.check(wind.gust_time)) return ParamIssue{"wind.gust_time", *why};
  if (auto e = check_schedule(wind.steps, "wind.steps", "wind steps")) return e;
  if (auto e = check_scalars(camera, kCameraSimKeys, "camera.")) return e;
  if (!camera.occluder_w.empty() && camera.occluder_w.size() != 4)
    return ParamIssue{"camera.occluder", "expected [] or a list of 4 corners [x, y, z]"};
  return check_schedule(pushes, "pushes", "pushes");
}

namespace {

SimParams read_sim(YamlMap m) {
  m.expect({"step", "ardrone", "navdata", "wind", "disturbance", "camera", "pushes"});
  SimParams s;
  s.step = m.num("step");
  YamlMap a = m.sub("ardrone");
  if (a.has("preset")) {
    // A preset, and the keys that differ from it.
    const std::string name = a.str("preset");
    const auto preset = ardrone_preset(name);
    if (!preset) a.fail_at(a.node()["preset"], a.join("preset"), "unknown preset \"" + name + "\" (expected paper or indoor)");
    s.ardrone = *preset;
    for (const auto& k : kArdroneKeys)
      if (a.has(k.key)) s.ardrone.*k.member = a.num(k.key);
  } else {
    read_scalars(a, s.ardrone, kArdroneKeys);
  }
  a.done();
  YamlMap n = m.sub("navdata");
  read_scalars(n, s.navdata, kNavdataKeys);
  n.done();
  YamlMap w = m.sub("wind");
  w.expect({"mean_w", "gust_std", "gust_time", "steps"});
  s.wind.mean_w = w.vec<2>("mean_w");
  s.wind.gust_std = w.num("gust_std");
  s.wind.gust_time = w.num("gust_time");
  if (w.has("steps")) {
    const YAML::Node steps = w.list("steps", "{t, dw_w}");
    for (std::size_t i = 0; i < steps.size(); ++i) {
      YamlMap sm = w.item(steps, "steps", i);
      WindParams::Step st;
      st.t = sm.num("t");
      st.dw_w = sm.vec<2>("dw_w");
      sm.done();
      s.wind.steps.push_back(st);
    }
  }
  w.done();
  YamlMap d = m.sub("disturbance");
  read_scalars(d, s.disturbance, kDisturbanceKeys);
  d.done();
  YamlMap c = m.sub("camera");
  read_scalars(c, s.camera, kCameraSimKeys);
  const YAML::Node occ = c.list("occluder", "corners [x, y, z]");
  if (occ.size() != 0 && occ.size() != 4) c.fail_at(occ, c.join("occluder"), "expected [] or a list of 4 corners [x, y, z]");
  for (std::size_t i = 0; i < occ.size(); ++i)
    s.camera.occluder_w.push_back(c.seq<3>(occ[i], c.join("occluder") + "[" + std::to_string(i) + "]"));
  c.done();
  const YAML::Node pushes = m.list("pushes", "{t, dv_w}");
  for (std::size_t i = 0; i < pushes.size(); ++i) {
    YamlMap pm = m.item(pushes, "pushes", i);
    Push p;
    p.t = pm.num("t");
    p.dv_w = pm.vec<3>("dv_w");
    pm.done();
    s.pushes.push_back(p);
  }
  m.done();
  return judged(m, s);
}

void emit_sim(YAML::Emitter& e, const SimParams& s) {
  e << YAML::Key << "sim" << YAML::Value << YAML::BeginMap;
  emit_number(e, "step", s.step, "s, physics step");
  e << YAML::Key << "ardrone" << YAML::Value << YAML::BeginMap;
  if (const auto preset = ardrone_preset(s.ardrone.preset)) {
    e << YAML::Key << "preset" << YAML::Value << s.ardrone.preset << YAML::Comment("docs/simulator.md; the keys below differ from it");
    for (const auto& k : kArdroneKeys)
      if (s.ardrone.*k.member != (*preset).*k.member) emit_number(e, k.key, s.ardrone.*k.member, k.unit);
  } else {
    emit_scalars(e, s.ardrone, kArdroneKeys);
  }
  e << YAML::EndMap;
  e << YAML::Key << "navdata" << YAML::Value << YAML::BeginMap;
  emit_scalars(e, s.navdata, kNavdataKeys);
  e << YAML::EndMap;
  e << YAML::Key << "wind" << YAML::Value << YAML::BeginMap;
  emit_list<2>(e, "mean_w", s.wind.mean_w, "m/s, world frame");
  emit_number(e, "gust_std", s.wind.gust_std, "m/s");
  emit_number(e, "gust_time", s.wind.gust_time, "s");
  if (!s.wind.steps.empty()) {
    e << YAML::Key << "steps" << YAML::Value << YAML::BeginSeq;
    for (const auto& st : s.wind.steps)
      e << YAML::Flow << YAML::BeginMap << YAML::Key << "t" << YAML::Value << format_double(st.t) << YAML::Key << "dw_w" << YAML::Value
        << YAML::Flow << YAML::BeginSeq << format_double(st.dw_w(0)) << format_double(st.dw_w(1)) << YAML::EndSeq << YAML::EndMap;
    e << YAML::EndSeq;
  }
  e << YAML::EndMap;
  e << YAML::Key << "disturbance" << YAML::Value << YAML::BeginMap;
  emit_scalars(e, s.disturbance, kDisturbanceKeys);
  e << YAML::EndMap;
  const auto& c = s.camera;
  e << YAML::Key << "camera" << YAML::Value << YAML::BeginMap;
  emit_scalars(e, c, kCameraSimKeys);
  e << YAML::Key << "occluder" << YAML::Value << YAML::BeginSeq;
  for (const auto& pt : c.occluder_w) {
    e << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < 3; ++i) e << format_double(pt(i));
    e << YAML::EndSeq;
  }
  e << YAML::EndSeq;
  e << YAML::EndMap;
  e << YAML::Key << "pushes" << YAML::Value << YAML::BeginSeq;
  for (const auto& pu : s.pushes) {
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "t" << YAML::Value << format_double(pu.t);
    e << YAML::Key << "dv_w" << YAML::Value << YAML::Flow << YAML::BeginSeq << format_double(pu.dv_w(0))
      << format_double(pu.dv_w(1)) << format_double(pu.dv_w(2)) << YAML::EndSeq << YAML::EndMap;
  }
  e << YAML::EndSeq;
  e << YAML::EndMap;
}

}  // namespace

std::optional<ArdronePlantParams> ardrone_preset(const std::string& name) {
  ArdronePlantParams a;
  a.preset = name;
  // The firmware's hover (docs/simulator.md) and the ceiling are the same in both.
  a.altitude_max = 3.0;
  a.hover_velocity_gain = 2.5;
  a.hover_position_gain = 1.5;
  a.hover_fix_speed = 0.05;
  a.attitude_frequency = 7.0;
  a.attitude_damping = 0.7;
  a.command_delay = 0.06;
  if (name == "paper") {
    // The drone the paper's group flew (docs/simulator.md, "Presets"): its K1..K8 within 15 %.
    a.euler_angle_max = 0.50;
    a.lateral_tilt_ratio = 1.32;
    a.drag_linear = 0.12;
    a.drag_quadratic = 0.08;
    a.lateral_drag_ratio = 1.9;
    a.control_vz_max = 0.92;
    a.vz_time_constant = 0.25;
    a.vertical_delay = 0.12;
    a.control_yaw = 1.45;
    a.yaw_rate_time_constant = 0.52;
    return a;
  }
  if (name == "indoor") {
    // The firmware's indoor limits (12 deg, 0.7 m/s, 100 deg/s) on a symmetric drone.
    a.euler_angle_max = 12.0 * std::numbers::pi / 180.0;
    a.control_vz_max = 0.7;
    a.control_yaw = 100.0 * std::numbers::pi / 180.0;
    a.drag_linear = 0.25;
    a.drag_quadratic = 0.12;
    a.vz_time_constant = 0.35;
    a.yaw_rate_time_constant = 0.5;
    return a;
  }
  return std::nullopt;
}

SimParams default_sim_params() {
  SimParams s;
  s.step = 0.005;
  s.ardrone = *ardrone_preset("paper");
  auto& n = s.navdata;
  n.rate = 200.0;
  n.altitude_noise = 0.006;
  n.altitude_noise_tilt = 0.03;
  n.altitude_offset = 0.004;
  n.altitude_offset_time = 10.0;
  n.altitude_outlier_probability = 0.002;
  n.altitude_outlier_size = 0.3;
  n.velocity_noise = 0.05;
  n.velocity_bias = 0.009;
  n.velocity_bias_time = 60.0;
  n.yaw_noise = 0.003;
  n.yaw_drift = 6e-4;
  n.yaw_drift_time = 120.0;
  n.attitude_noise = 0.003;
  n.loss_probability = 0.005;
  n.burst_rate = 0.0;
  n.burst_duration = 5.0;
  n.burst_packet_rate = 5.0;
  s.wind.mean_w.setZero();
  s.wind.gust_std = 0.2;
  s.wind.gust_time = 2.0;
  auto& d = s.disturbance;
  d.height_slow = 0.02;
  d.height_slow_time = 4.0;
  d.height_fast = 0.04;
  d.height_fast_time = 0.3;
  d.heading = 0.075;
  d.heading_time = 0.6;
  auto& cs = s.camera;
  cs.rate = 30.0;
  cs.latency = 0.1;
  cs.max_range = 3.5;
  cs.fix_noise = 0.01;
  cs.blur_sigma = 0.8;
  cs.pixel_noise = 3.0;
  cs.illumination_std = 0.1;
  return s;

}

SimParams sim_params(const Params& p, std::string_view who) {
  const YamlSection& section = require_section(p.sim, p, "sim", who);
  // Blank lines ahead of the text put each node on its line in the file it came from.
  const YAML::Node root = parse_yaml(std::string(static_cast<std::size_t>(section.first_line - 1), '\n') + section.text, section.source);
  YamlMap top(root, "", section.source);
  if (!top.has("sim")) top.fail("expected the section 'sim'");
  SimParams s = read_sim(top.sub("sim"));
  top.done();
  return s;
}

void set_sim_params(Params& p, const SimParams& s) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  emit_sim(e, s);
  e << YAML::EndMap;
  if (!e.good()) throw std::runtime_error("YAML emitter: " + e.GetLastError());
  p.sim = YamlSection{std::string(e.c_str()) + "\n", "<the sim section of " + p.source + ">", 1};
}

Params with_default_sim(Params p) {
  set_sim_params(p, default_sim_params());
  return p;
}

}  // namespace colibri::sim
