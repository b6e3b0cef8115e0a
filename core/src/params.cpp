// Parameter file version 1: defaults, strict YAML reader (yaml-cpp) and exact writer.
#include "colibri/core/params.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <set>
#include <sstream>

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"

namespace colibri {

Params default_params() {
  Params p;
  ModelParams m;
  // The paper's group's simulation constants (../paper NOTES: 4.72, 0.28, 6.23, 0.53, 2.65, 2.58,
  // 2.38, 1.52): a nominal plant and a starting guess for identification.
  m.K << 4.72, 0.28, 6.23, 0.53, 2.65, 2.58, 2.38, 1.52;
  m.delay_s.setZero();
  p.model = m;

  FilterParams f;
  f.process_accel << 1.0, 1.0, 0.5, 0.5;
  // Navdata velocities carry a slowly wandering bias (0.35-0.6 m of dead-reckoning drift a minute
  // on real flights) that the constant-velocity model (6) does not hold: 0.03 m/sqrt(s) lets the
  // position's uncertainty grow about as fast as that drift between fixes.
  f.position_walk = 0.03;
  // Navdata yaw drifts about 0.04 rad a minute on real flights (docs/simulator.md): 0.005 rad/sqrt(s).
  f.yaw_bias_walk = 0.005;
  // The mark's own heading, from IPPE on a 30 cm mark at 2-3.5 m: within about 0.08 rad.
  f.meas_vis_yaw = 0.05;
  f.meas_z = 0.02;
  f.meas_yaw = 0.01;
  f.meas_vx = 0.05;
  f.meas_vy = 0.05;
  f.meas_vis_x = 0.03;
  f.meas_vis_y = 0.03;
  p.filter = f;

  ControllerParams c;
  // Set by hand on the ardrone plant with its identified model (docs/runtime.md): horizontal
  // natural frequency 2 rad/s at damping 0.875, conservative against the 0.28 s horizontal lag;
  // z and yaw 1.7 and 2 rad/s. The untuned defaults gain tuning is measured against.
  c.kp << 4.0, 4.0, 3.0, 4.0;
  c.kd << 3.5, 3.5, 3.0, 3.5;
  c.u_max.setOnes();
  p.controller = c;

  // ardrone_autonomy's sample front-camera calibration of an AR.Drone 2.0 (640x360, plumb_bob).
  CameraParams cam;
  cam.width = 640;
  cam.height = 360;
  cam.fx = 569.883158064802;
  cam.fy = 568.007065238522;
  cam.cx = 331.403348466206;
  cam.cy = 135.879365106014;
  cam.distortion = {-0.526629354780687, 0.274357114262035, 0.0211426202132638, -0.0063942451330052, 0.0};
  cam.t_b_c = Vec3(0.10, 0.0, 0.0);
  cam.mount_rpy.setZero();
  p.camera = cam;

  // Default mark: an asymmetric trapezoid, 30 cm across (docs/marker.md, docs/marker.svg).
  MarkerParams mk;
  mk.points_m = {Vec3(-0.15, -0.10, 0.0), Vec3(0.15, -0.10, 0.0), Vec3(0.05, 0.10, 0.0),
                 Vec3(-0.15, 0.10, 0.0)};
  mk.blob_radius = 0.03;
  mk.hsv_low = Vec3(3, 100, 80);
  mk.hsv_high = Vec3(25, 255, 255);
  mk.min_blob_area = 15.0;
  mk.position_w = Vec3(2.5, 0.0, 1.2);
  mk.yaw_w = std::numbers::pi;  // faces -x_w, towards the origin
  p.marker = mk;

  SimParams s;
  s.step = 0.005;
  auto& a = s.ardrone;
  a.euler_angle_max = 12.0 * std::numbers::pi / 180.0;
  a.control_vz_max = 0.7;
  a.control_yaw = 100.0 * std::numbers::pi / 180.0;
  a.attitude_frequency = 7.0;
  a.attitude_damping = 0.7;
  a.drag_linear = 0.25;
  a.drag_quadratic = 0.12;
  a.vz_time_constant = 0.35;
  a.yaw_rate_time_constant = 0.5;
  a.command_delay = 0.06;
  a.altitude_max = 3.0;
  auto& n = s.navdata;
  n.rate = 200.0;
  n.altitude_noise = 0.01;
  n.altitude_outlier_probability = 0.002;
  n.altitude_outlier_size = 0.3;
  n.velocity_noise = 0.05;
  n.velocity_bias = 0.007;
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
  auto& cs = s.camera;
  cs.rate = 30.0;
  cs.latency = 0.1;
  cs.max_range = 3.5;
  cs.fix_noise = 0.01;
  cs.blur_sigma = 0.8;
  cs.pixel_noise = 3.0;
  cs.illumination_std = 0.1;
  p.sim = s;

  p.meta.schema = kParamsSchema;
  p.meta.command = "colibri params defaults";
  return p;
}

void throw_missing_section(const Params& p, const char* section, std::string_view who) {
  throw InputError(p.source + ": section '" + section + "' is missing (needed by " + std::string(who) + ")");
}

// ---------------------------------------------------------------------------------------------
// Reader

namespace {

// "K1" .. "K8" (built by appending: GCC 12 warns falsely on "K" + std::string).
std::string k_name(int i) {
  std::string s(1, 'K');
  s += static_cast<char>('1' + i);
  return s;
}

struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;
  const char* text = "";
};
const Range kAny{};
const Range kPositive{0.0, std::numeric_limits<double>::infinity(), true, false, "must be > 0"};
const Range kNonNeg{0.0, std::numeric_limits<double>::infinity(), false, false, "must be >= 0"};
const Range kProb{0.0, 1.0, false, true, "must be in [0, 1)"};
const Range kFraction{0.0, 1.0, true, false, "must be in (0, 1]"};
const Range kDelay{0.0, 1.0, false, false, "must be in [0, 1] s"};
const Range kHsv{0.0, 255.0, false, false, "must be in [0, 255]"};

// Flat sections: one table per struct serves the reader and the writer, so a key is spelled,
// ranged and documented once.
template <class S>
struct Scalar {
  const char* key;
  double S::*member;
  Range range;
  const char* unit;  // comment in the written file, or nullptr
};

const Scalar<FilterParams> kFilterKeys[] = {
    {"position_walk", &FilterParams::position_walk, kPositive, "m/sqrt(s), horizontal position random walk between fixes"},
    {"yaw_bias_walk", &FilterParams::yaw_bias_walk, kPositive, "rad/sqrt(s), random walk of the navdata yaw's offset"},
};

const Scalar<FilterParams> kMeasurementKeys[] = {
    {"z", &FilterParams::meas_z, kPositive, "m"},
    {"yaw", &FilterParams::meas_yaw, kPositive, "rad"},
    {"vx", &FilterParams::meas_vx, kPositive, "m/s, body frame"},
    {"vy", &FilterParams::meas_vy, kPositive, "m/s, body frame"},
    {"vis_x", &FilterParams::meas_vis_x, kPositive, "m, world frame"},
    {"vis_y", &FilterParams::meas_vis_y, kPositive, "m, world frame"},
    {"vis_yaw", &FilterParams::meas_vis_yaw, kPositive, "rad, heading from the mark's pose"},
};

const Scalar<ArdronePlantParams> kArdroneKeys[] = {
    {"euler_angle_max", &ArdronePlantParams::euler_angle_max, Range{0.0, 0.6, true, false, "must be in (0, 0.6] rad"}, "rad"},
    {"control_vz_max", &ArdronePlantParams::control_vz_max, kPositive, "m/s"},
    {"control_yaw", &ArdronePlantParams::control_yaw, kPositive, "rad/s"},
    {"attitude_frequency", &ArdronePlantParams::attitude_frequency, kPositive, "rad/s"},
    {"attitude_damping", &ArdronePlantParams::attitude_damping, kPositive, nullptr},
    {"drag_linear", &ArdronePlantParams::drag_linear, kNonNeg, "1/s"},
    {"drag_quadratic", &ArdronePlantParams::drag_quadratic, kNonNeg, "1/m"},
    {"vz_time_constant", &ArdronePlantParams::vz_time_constant, kPositive, "s"},
    {"yaw_rate_time_constant", &ArdronePlantParams::yaw_rate_time_constant, kPositive, "s"},
    {"command_delay", &ArdronePlantParams::command_delay, kDelay, "s"},
    {"altitude_max", &ArdronePlantParams::altitude_max, kPositive, "m"},
};

const Scalar<NavdataSimParams> kNavdataKeys[] = {
    {"rate", &NavdataSimParams::rate, Range{0.0, 2000.0, true, false, "must be in (0, 2000] Hz"}, "Hz"},
    {"altitude_noise", &NavdataSimParams::altitude_noise, kNonNeg, "m"},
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

const Scalar<CameraSimParams> kCameraSimKeys[] = {
    {"rate", &CameraSimParams::rate, Range{0.0, 240.0, true, false, "must be in (0, 240] Hz"}, "Hz"},
    {"latency", &CameraSimParams::latency, kDelay, "s"},
    {"max_range", &CameraSimParams::max_range, kPositive, "m"},
    {"fix_noise", &CameraSimParams::fix_noise, kNonNeg, "m"},
    {"blur_sigma", &CameraSimParams::blur_sigma, kNonNeg, "px"},
    {"pixel_noise", &CameraSimParams::pixel_noise, kNonNeg, "grey levels"},
    {"illumination_std", &CameraSimParams::illumination_std, Range{0.0, 0.5, false, false, "must be in [0, 0.5]"}, nullptr},
};

// A YAML mapping being read: remembers which keys were used so the rest are reported as unknown.
class Map {
 public:
  Map(const YAML::Node& node, std::string path, const std::string& file) : node_(node), path_(std::move(path)), file_(file) {
    if (!node_.IsMap()) fail(node_, "expected a mapping of keys");
  }

  [[noreturn]] void fail(const YAML::Node& at, const std::string& key, const std::string& msg) const {
    const int line = at.Mark().line >= 0 ? at.Mark().line + 1 : 0;
    throw InputError(file_ + ":" + std::to_string(line) + ": " + join(key) + ": " + msg);
  }
  [[noreturn]] void fail(const YAML::Node& at, const std::string& msg) const {
    const int line = at.Mark().line >= 0 ? at.Mark().line + 1 : 0;
    throw InputError(file_ + ":" + std::to_string(line) + ": " + (path_.empty() ? "<top>" : path_) + ": " + msg);
  }
  std::string join(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  bool has(const char* key) const { return static_cast<bool>(node_[key]); }

  YAML::Node get(const char* key) {
    used_.insert(key);
    YAML::Node v = node_[key];
    if (!v) fail(node_, key, "missing key");
    return v;
  }

  double num(const char* key, const Range& r = kAny) { return to_num(get(key), join(key), r); }

  double to_num(const YAML::Node& v, const std::string& where, const Range& r) const {
    if (!v.IsScalar()) throw_at(v, where, "expected a number");
    double x = 0.0;
    try {
      x = v.as<double>();
    } catch (const YAML::Exception&) {
      throw_at(v, where, "expected a number, got \"" + v.Scalar() + "\"");
    }
    if (!std::isfinite(x)) throw_at(v, where, "value is not finite");
    const bool below = r.lo_open ? !(x > r.lo) : !(x >= r.lo);
    const bool above = r.hi_open ? !(x < r.hi) : !(x <= r.hi);
    if (below || above) throw_at(v, where, std::string(r.text) + ", got " + v.Scalar());
    return x;
  }

  int integer(const char* key) {
    YAML::Node v = get(key);
    const double x = to_num(v, join(key), kPositive);
    if (x != std::floor(x) || x > 100000) throw_at(v, join(key), "expected a positive whole number");
    return static_cast<int>(x);
  }

  std::string str(const char* key) {
    YAML::Node v = get(key);
    if (!v.IsScalar()) throw_at(v, join(key), "expected text");
    return v.Scalar();
  }

  // A fixed-length sequence of numbers.
  template <int N>
  Eigen::Matrix<double, N, 1> vec(const char* key, const Range& r = kAny) {
    YAML::Node v = get(key);
    return seq<N>(v, join(key), r);
  }
  template <int N>
  Eigen::Matrix<double, N, 1> seq(const YAML::Node& v, const std::string& where, const Range& r) const {
    if (!v.IsSequence() || v.size() != static_cast<std::size_t>(N))
      throw_at(v, where, "expected a list of " + std::to_string(N) + " numbers");
    Eigen::Matrix<double, N, 1> out;
    for (int i = 0; i < N; ++i)
      out(i) = to_num(v[static_cast<std::size_t>(i)], where + "[" + std::to_string(i) + "]", r);
    return out;
  }

  Map sub(const char* key) { return Map(get(key), join(key), file_); }

  // Per-axis mapping {x, y, z, yaw} or {vx, vy, z, yaw}.
  Vec4 axes(const char* key, const char* const names[4], const Range& r) {
    Map m = sub(key);
    Vec4 out;
    for (int i = 0; i < 4; ++i) out(i) = m.num(names[i], r);
    m.done();
    return out;
  }

  void done() const {
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      const std::string k = it->first.Scalar();
      if (!used_.count(k)) fail(it->first, k, "unknown key");
    }
  }

  [[noreturn]] void throw_at(const YAML::Node& at, const std::string& where, const std::string& msg) const {
    const int line = at.Mark().line >= 0 ? at.Mark().line + 1 : 0;
    throw InputError(file_ + ":" + std::to_string(line) + ": " + where + ": " + msg);
  }

  const std::string& file() const { return file_; }
  const YAML::Node& node() const { return node_; }

 private:
  YAML::Node node_;
  std::string path_;
  const std::string& file_;
  std::set<std::string> used_;
};

template <class S, std::size_t N>
void read_scalars(Map& m, S& out, const Scalar<S> (&keys)[N]) {
  for (const auto& k : keys) out.*k.member = m.num(k.key, k.range);
}

constexpr const char* kXyz[4] = {"x", "y", "z", "yaw"};
constexpr const char* kUAxes[4] = {"vx", "vy", "z", "yaw"};

ModelParams read_model(Map m) {
  ModelParams out;
  for (int i = 0; i < 8; ++i) out.K(i) = m.num(k_name(i).c_str(), kPositive);
  const char* d[4] = {"delay_vx", "delay_vy", "delay_z", "delay_yaw"};
  for (int i = 0; i < 4; ++i) out.delay_s(i) = m.num(d[i], kDelay);
  if (m.has("sigma")) {
    Map sm = m.sub("sigma");
    ModelGains<double> sg;
    for (int i = 0; i < 8; ++i) sg(i) = sm.num(k_name(i).c_str(), kNonNeg);
    sm.done();
    out.sigma_K = sg;
  }
  m.done();
  return out;
}

FilterParams read_filter(Map m) {
  FilterParams f;
  f.process_accel = m.axes("process_accel", kXyz, kPositive);
  read_scalars(m, f, kFilterKeys);
  Map r = m.sub("measurement");
  read_scalars(r, f, kMeasurementKeys);
  r.done();
  m.done();
  return f;
}

ControllerParams read_controller(Map m) {
  ControllerParams c;
  c.kp = m.axes("kp", kXyz, kPositive);
  c.kd = m.axes("kd", kXyz, kPositive);
  c.u_max = m.axes("u_max", kUAxes, kFraction);
  m.done();
  return c;
}

CameraParams read_camera(Map m) {
  CameraParams c;
  c.width = m.integer("width");
  c.height = m.integer("height");
  c.fx = m.num("fx", kPositive);
  c.fy = m.num("fy", kPositive);
  c.cx = m.num("cx", kAny);
  c.cy = m.num("cy", kAny);
  const auto d = m.vec<5>("distortion");
  for (int i = 0; i < 5; ++i) c.distortion[static_cast<std::size_t>(i)] = d(i);
  c.t_b_c = m.vec<3>("t_b_c");
  c.mount_rpy = m.vec<3>("mount_rpy");
  m.done();
  return c;
}

MarkerParams read_marker(Map m) {
  MarkerParams k;
  YAML::Node pts = m.get("points");
  if (!pts.IsSequence() || pts.size() != 4) m.throw_at(pts, m.join("points"), "expected a list of 4 points [x, y, z]");
  for (std::size_t i = 0; i < 4; ++i)
    k.points_m[i] = m.seq<3>(pts[i], m.join("points") + "[" + std::to_string(i) + "]", kAny);
  for (std::size_t i = 0; i < 4; ++i)
    for (std::size_t j = i + 1; j < 4; ++j)
      if ((k.points_m[i] - k.points_m[j]).norm() < 1e-3)
        m.throw_at(pts, m.join("points"), "points " + std::to_string(i) + " and " + std::to_string(j) + " coincide");
  k.blob_radius = m.num("blob_radius", kPositive);
  k.hsv_low = m.vec<3>("hsv_low", kHsv);
  k.hsv_high = m.vec<3>("hsv_high", kHsv);
  if (k.hsv_low(0) > 180 || k.hsv_high(0) > 180)
    m.throw_at(m.node(), m.join("hsv_low"), "hue must be in [0, 180] (OpenCV's scale)");
  k.min_blob_area = m.num("min_blob_area", kNonNeg);
  k.position_w = m.vec<3>("position_w");
  k.yaw_w = m.num("yaw_w", kAny);
  m.done();
  return k;
}

SimParams read_sim(Map m) {
  SimParams s;
  s.step = m.num("step", Range{0.0, 0.1, true, false, "must be in (0, 0.1] s"});
  {
    Map a = m.sub("ardrone");
    read_scalars(a, s.ardrone, kArdroneKeys);
    a.done();
  }
  {
    Map n = m.sub("navdata");
    read_scalars(n, s.navdata, kNavdataKeys);
    n.done();
  }
  {
    Map w = m.sub("wind");
    s.wind.mean_w = w.vec<2>("mean_w");
    s.wind.gust_std = w.num("gust_std", kNonNeg);
    s.wind.gust_time = w.num("gust_time", kPositive);
    w.done();
  }
  {
    Map c = m.sub("camera");
    auto& p = s.camera;
    read_scalars(c, p, kCameraSimKeys);
    YAML::Node occ = c.get("occluder");
    if (!occ.IsSequence() || (occ.size() != 0 && occ.size() != 4))
      c.throw_at(occ, c.join("occluder"), "expected [] or a list of 4 corners [x, y, z]");
    for (std::size_t i = 0; i < occ.size(); ++i)
      p.occluder_w.push_back(c.seq<3>(occ[i], c.join("occluder") + "[" + std::to_string(i) + "]", kAny));
    c.done();
  }
  {
    YAML::Node pushes = m.get("pushes");
    if (!pushes.IsSequence()) m.throw_at(pushes, m.join("pushes"), "expected a list of {t, dv_w}");
    double last = -1.0;
    for (std::size_t i = 0; i < pushes.size(); ++i) {
      Map pm(pushes[i], m.join("pushes") + "[" + std::to_string(i) + "]", m.file());
      Push p;
      p.t = pm.num("t", kNonNeg);
      if (p.t <= last) pm.throw_at(pushes[i], pm.join("t"), "pushes must come in increasing time");
      last = p.t;
      p.dv_w = pm.vec<3>("dv_w");
      pm.done();
      s.pushes.push_back(p);
    }
  }
  m.done();
  return s;
}

MetaParams read_meta(Map m) {
  MetaParams meta;
  meta.schema = m.str("schema");
  if (meta.schema != kParamsSchema)
    m.throw_at(m.node()["schema"], m.join("schema"),
               "unsupported schema \"" + meta.schema + "\" (this colibri reads " + kParamsSchema + ")");
  meta.created = m.has("created") ? m.str("created") : "";
  meta.command = m.has("command") ? m.str("command") : "";
  if (m.has("inputs")) {
    YAML::Node in = m.get("inputs");
    if (!in.IsSequence()) m.throw_at(in, m.join("inputs"), "expected a list of {path, sha256}");
    for (std::size_t i = 0; i < in.size(); ++i) {
      Map im(in[i], m.join("inputs") + "[" + std::to_string(i) + "]", m.file());
      InputRecord r{im.str("path"), im.str("sha256")};
      if (r.sha256.size() != 64 || r.sha256.find_first_not_of("0123456789abcdef") != std::string::npos)
        im.throw_at(in[i]["sha256"], im.join("sha256"), "expected 64 lower-case hex digits");
      im.done();
      meta.inputs.push_back(r);
    }
  }
  if (m.has("figures")) {
    Map fm = m.sub("figures");
    for (auto it = fm.node().begin(); it != fm.node().end(); ++it) {
      const std::string k = it->first.Scalar();
      meta.figures.emplace_back(k, fm.num(k.c_str()));
    }
    fm.done();
  }
  m.done();
  return meta;
}

}  // namespace

Params parse_params(std::string_view text, const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::ParserException& e) {
    throw InputError(name + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
  if (!root || root.IsNull()) throw InputError(name + ": empty parameter file");
  Map top(root, "", name);
  Params p;
  p.source = name;
  if (!top.has("meta")) throw InputError(name + ": missing section 'meta' (it must hold schema: " + kParamsSchema + ")");
  p.meta = read_meta(top.sub("meta"));
  if (top.has("model")) p.model = read_model(top.sub("model"));
  if (top.has("filter")) p.filter = read_filter(top.sub("filter"));
  if (top.has("controller")) p.controller = read_controller(top.sub("controller"));
  if (top.has("camera")) p.camera = read_camera(top.sub("camera"));
  if (top.has("marker")) p.marker = read_marker(top.sub("marker"));
  if (top.has("sim")) p.sim = read_sim(top.sub("sim"));
  top.done();
  return p;
}

Params read_params(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open the file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_params(ss.str(), path.string());
}

// ---------------------------------------------------------------------------------------------
// Writer

namespace {

std::string num(double v) { return format_double(v); }

void kv(YAML::Emitter& e, const char* key, double v, const char* unit = nullptr) {
  e << YAML::Key << key << YAML::Value << num(v);
  if (unit) e << YAML::Comment(unit);
}

template <int N>
void list(YAML::Emitter& e, const char* key, const Eigen::Matrix<double, N, 1>& v, const char* unit = nullptr) {
  e << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < N; ++i) e << num(v(i));
  e << YAML::EndSeq;
  if (unit) e << YAML::Comment(unit);
}

template <class S, std::size_t N>
void emit_scalars(YAML::Emitter& e, const S& in, const Scalar<S> (&keys)[N]) {
  for (const auto& k : keys) kv(e, k.key, in.*k.member, k.unit);
}

void axes(YAML::Emitter& e, const char* key, const Vec4& v, const char* const names[4], const char* unit) {
  e << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap;
  for (int i = 0; i < 4; ++i) e << YAML::Key << names[i] << YAML::Value << num(v(i));
  e << YAML::EndMap;
  if (unit) e << YAML::Comment(unit);
}

}  // namespace

std::string emit_params(const Params& p) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "meta" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "schema" << YAML::Value << p.meta.schema;
  e << YAML::Key << "created" << YAML::Value << p.meta.created;
  e << YAML::Key << "command" << YAML::Value << p.meta.command;
  e << YAML::Key << "inputs" << YAML::Value << YAML::BeginSeq;
  for (const auto& in : p.meta.inputs)
    e << YAML::BeginMap << YAML::Key << "path" << YAML::Value << in.path << YAML::Key << "sha256"
      << YAML::Value << in.sha256 << YAML::EndMap;
  e << YAML::EndSeq;
  e << YAML::Key << "figures" << YAML::Value << YAML::BeginMap;
  for (const auto& [k, v] : p.meta.figures) e << YAML::Key << k << YAML::Value << num(v);
  e << YAML::EndMap << YAML::EndMap;

  if (p.model) {
    const auto& m = *p.model;
    e << YAML::Key << "model" << YAML::Value << YAML::BeginMap;
    const char* units[8] = {"m/s^2 per unit u_vx", "1/s", "m/s^2 per unit u_vy", "1/s",
                            "m/s^2 per unit u_z",  "1/s", "rad/s^2 per unit u_yaw", "1/s"};
    for (int i = 0; i < 8; ++i) kv(e, k_name(i).c_str(), m.K(i), units[i]);
    kv(e, "delay_vx", m.delay_s(0), "s");
    kv(e, "delay_vy", m.delay_s(1), "s");
    kv(e, "delay_z", m.delay_s(2), "s");
    kv(e, "delay_yaw", m.delay_s(3), "s");
    if (m.sigma_K) {
      e << YAML::Key << "sigma" << YAML::Value << YAML::Flow << YAML::BeginMap;
      for (int i = 0; i < 8; ++i) e << YAML::Key << k_name(i) << YAML::Value << num((*m.sigma_K)(i));
      e << YAML::EndMap << YAML::Comment("one-sigma uncertainty of each K, from identification");
    }
    e << YAML::EndMap;
  }
  if (p.filter) {
    const auto& f = *p.filter;
    e << YAML::Key << "filter" << YAML::Value << YAML::BeginMap;
    axes(e, "process_accel", f.process_accel, kXyz, "white-noise acceleration, m/s^2/sqrt(Hz) (yaw: rad/s^2/sqrt(Hz))");
    emit_scalars(e, f, kFilterKeys);
    e << YAML::Key << "measurement" << YAML::Value << YAML::BeginMap;
    emit_scalars(e, f, kMeasurementKeys);
    e << YAML::EndMap << YAML::EndMap;
  }
  if (p.controller) {
    const auto& c = *p.controller;
    e << YAML::Key << "controller" << YAML::Value << YAML::BeginMap;
    axes(e, "kp", c.kp, kXyz, "1/s^2");
    axes(e, "kd", c.kd, kXyz, "1/s");
    axes(e, "u_max", c.u_max, kUAxes, "fraction of the firmware limit");
    e << YAML::EndMap;
  }
  if (p.camera) {
    const auto& c = *p.camera;
    e << YAML::Key << "camera" << YAML::Value << YAML::BeginMap;
    kv(e, "width", c.width, "px");
    kv(e, "height", c.height, "px");
    kv(e, "fx", c.fx, "px");
    kv(e, "fy", c.fy, "px");
    kv(e, "cx", c.cx, "px");
    kv(e, "cy", c.cy, "px");
    Eigen::Matrix<double, 5, 1> d;
    for (int i = 0; i < 5; ++i) d(i) = c.distortion[static_cast<std::size_t>(i)];
    list<5>(e, "distortion", d, "plumb_bob k1, k2, p1, p2, k3");
    list<3>(e, "t_b_c", c.t_b_c, "m, camera centre in the body frame");
    list<3>(e, "mount_rpy", c.mount_rpy, "rad, relative to looking along x_b");
    e << YAML::EndMap;
  }
  if (p.marker) {
    const auto& k = *p.marker;
    e << YAML::Key << "marker" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "points" << YAML::Value << YAML::BeginSeq;
    for (const auto& pt : k.points_m) {
      e << YAML::Flow << YAML::BeginSeq;
      for (int i = 0; i < 3; ++i) e << num(pt(i));
      e << YAML::EndSeq;
    }
    e << YAML::EndSeq << YAML::Comment("m, blob centres in the mark's frame");
    kv(e, "blob_radius", k.blob_radius, "m");
    list<3>(e, "hsv_low", k.hsv_low, "OpenCV H 0..180, S, V 0..255");
    list<3>(e, "hsv_high", k.hsv_high);
    kv(e, "min_blob_area", k.min_blob_area, "px");
    list<3>(e, "position_w", k.position_w, "m, origin of the mark's frame in the world");
    kv(e, "yaw_w", k.yaw_w, "rad, direction the mark faces");
    e << YAML::EndMap;
  }
  if (p.sim) {
    const auto& s = *p.sim;
    e << YAML::Key << "sim" << YAML::Value << YAML::BeginMap;
    kv(e, "step", s.step, "s, physics step");
    e << YAML::Key << "ardrone" << YAML::Value << YAML::BeginMap;
    emit_scalars(e, s.ardrone, kArdroneKeys);
    e << YAML::EndMap;
    e << YAML::Key << "navdata" << YAML::Value << YAML::BeginMap;
    emit_scalars(e, s.navdata, kNavdataKeys);
    e << YAML::EndMap;
    e << YAML::Key << "wind" << YAML::Value << YAML::BeginMap;
    list<2>(e, "mean_w", s.wind.mean_w, "m/s, world frame");
    kv(e, "gust_std", s.wind.gust_std, "m/s");
    kv(e, "gust_time", s.wind.gust_time, "s");
    e << YAML::EndMap;
    const auto& c = s.camera;
    e << YAML::Key << "camera" << YAML::Value << YAML::BeginMap;
    emit_scalars(e, c, kCameraSimKeys);
    e << YAML::Key << "occluder" << YAML::Value << YAML::BeginSeq;
    for (const auto& pt : c.occluder_w) {
      e << YAML::Flow << YAML::BeginSeq;
      for (int i = 0; i < 3; ++i) e << num(pt(i));
      e << YAML::EndSeq;
    }
    e << YAML::EndSeq;
    e << YAML::EndMap;
    e << YAML::Key << "pushes" << YAML::Value << YAML::BeginSeq;
    for (const auto& pu : s.pushes) {
      e << YAML::Flow << YAML::BeginMap << YAML::Key << "t" << YAML::Value << num(pu.t);
      e << YAML::Key << "dv_w" << YAML::Value << YAML::Flow << YAML::BeginSeq << num(pu.dv_w(0))
        << num(pu.dv_w(1)) << num(pu.dv_w(2)) << YAML::EndSeq << YAML::EndMap;
    }
    e << YAML::EndSeq;
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  if (!e.good()) throw std::runtime_error("YAML emitter: " + e.GetLastError());
  return std::string(e.c_str()) + "\n";
}

void write_params(const std::filesystem::path& path, const Params& p) { write_file_atomic(path, emit_params(p)); }

}  // namespace colibri
