// The parameter file's reader: types and structure here, values judged by each section's
// validate() (params_validate.cpp), every error naming the file, the line and the key path.
#include <fstream>
#include <sstream>

#include "colibri/core/error.hpp"
#include "colibri/core/yaml_reader.hpp"
#include "params_rules.hpp"

namespace colibri {

using namespace params_rules;

namespace {

// The node at a key path below `n` ("measurement.z", "pushes[2].t"); the deepest one found.
YAML::Node node_at(YAML::Node n, const std::string& key_path) {
  std::stringstream ss(key_path);
  for (std::string part; std::getline(ss, part, '.');) {
    const auto br = part.find('[');
    const std::string key = part.substr(0, br);
    if (!n.IsMap() || !n[key]) return n;
    n = n[key];
    if (br != std::string::npos) {
      const std::size_t i = std::stoul(part.substr(br + 1));
      if (!n.IsSequence() || i >= n.size()) return n;
      n = n[i];
    }
  }
  return n;
}

// A section read whole: its values judged, the issue reported at the key's line.
template <class S>
S judged(const YamlMap& m, S s) {
  if (const auto issue = s.validate()) m.fail_at(node_at(m.node(), issue->key), m.join(issue->key), issue->why);
  return s;
}

template <class S, std::size_t N>
void read_scalars(YamlMap& m, S& out, const Scalar<S> (&keys)[N]) {
  for (const auto& k : keys) out.*k.member = m.num(k.key);
}

ModelParams read_model(YamlMap m) {
  m.expect({"K1", "K2", "K3", "K4", "K5", "K6", "K7", "K8", "delay_vx", "delay_vy", "delay_z", "delay_yaw", "sigma"});
  ModelParams out;
  for (int i = 0; i < 8; ++i) out.K(i) = m.num(k_name(i).c_str());
  for (int i = 0; i < 4; ++i) out.delay_s(i) = m.num(kDelayKeys[i]);
  if (m.has("sigma")) {
    YamlMap sm = m.sub("sigma");
    ModelGains<double> sg;
    for (int i = 0; i < 8; ++i) sg(i) = sm.num(k_name(i).c_str());
    sm.done();
    out.sigma_K = sg;
  }
  m.done();
  return judged(m, out);
}

FilterParams read_filter(YamlMap m) {
  m.expect({"process_accel", "position_walk", "yaw_bias_walk", "measurement"});
  FilterParams f;
  f.process_accel = m.axes("process_accel", kXyz);
  read_scalars(m, f, kFilterKeys);
  YamlMap r = m.sub("measurement");
  r.expect({"z", "yaw", "vx", "vy", "vis_x", "vis_y", "vis_yaw"});
  read_scalars(r, f, kMeasurementKeys);
  r.done();
  m.done();
  return judged(m, f);
}

ControllerParams read_controller(YamlMap m) {
  m.expect({"kp", "kd", "u_max"});
  ControllerParams c;
  c.kp = m.axes("kp", kXyz);
  c.kd = m.axes("kd", kXyz);
  c.u_max = m.axes("u_max", kUAxes);
  m.done();
  return judged(m, c);
}

CameraParams read_camera(YamlMap m) {
  m.expect({"width", "height", "fx", "fy", "cx", "cy", "distortion", "t_b_c", "mount_rpy"});
  CameraParams c;
  c.width = m.integer("width");
  c.height = m.integer("height");
  c.fx = m.num("fx");
  c.fy = m.num("fy");
  c.cx = m.num("cx");
  c.cy = m.num("cy");
  const auto d = m.vec<5>("distortion");
  for (int i = 0; i < 5; ++i) c.distortion[static_cast<std::size_t>(i)] = d(i);
  c.t_b_c = m.vec<3>("t_b_c");
  c.mount_rpy = m.vec<3>("mount_rpy");
  m.done();
  return judged(m, c);
}

MarkerParams read_marker(YamlMap m) {
  m.expect({"points", "blob_radius", "hsv_low", "hsv_high", "min_blob_area", "position_w", "yaw_w"});
  MarkerParams k;
  const YAML::Node pts = m.get("points");
  if (!pts.IsSequence() || pts.size() != 4) m.fail_at(pts, m.join("points"), "expected a list of 4 points [x, y, z]");
  for (std::size_t i = 0; i < 4; ++i) k.points_m[i] = m.seq<3>(pts[i], m.join("points") + "[" + std::to_string(i) + "]");
  k.blob_radius = m.num("blob_radius");
  k.hsv_low = m.vec<3>("hsv_low");
  k.hsv_high = m.vec<3>("hsv_high");
  k.min_blob_area = m.num("min_blob_area");
  k.position_w = m.vec<3>("position_w");
  k.yaw_w = m.num("yaw_w");
  m.done();
  return judged(m, k);
}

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
  s.wind.mean_w = w.vec<2>("mean_w");
  s.wind.gust_std = w.num("gust_std");
  s.wind.gust_time = w.num("gust_time");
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

MetaParams read_meta(YamlMap m) {
  MetaParams meta;
  meta.schema = m.str("schema");
  if (meta.schema != kParamsSchema)
    m.fail_at(m.node()["schema"], m.join("schema"), "unsupported schema \"" + meta.schema + "\" (this colibri reads " + kParamsSchema + ")");
  meta.created = m.has("created") ? m.str("created") : "";
  meta.command = m.has("command") ? m.str("command") : "";
  if (m.has("inputs")) {
    const YAML::Node in = m.list("inputs", "{path, sha256}");
    for (std::size_t i = 0; i < in.size(); ++i) {
      YamlMap im = m.item(in, "inputs", i);
      InputRecord r{im.str("path"), im.str("sha256")};
      if (r.sha256.size() != 64 || r.sha256.find_first_not_of("0123456789abcdef") != std::string::npos)
        im.fail_at(in[i]["sha256"], im.join("sha256"), "expected 64 lower-case hex digits");
      im.done();
      meta.inputs.push_back(r);
    }
  }
  if (m.has("figures")) {
    YamlMap fm = m.sub("figures");
    for (auto it = fm.node().begin(); it != fm.node().end(); ++it) {
      const std::string k = it->first.Scalar();
      meta.figures.emplace_back(k, fm.num(k.c_str()));
    }
    fm.done();
  }
  if (m.has("warnings")) {
    const YAML::Node w = m.list("warnings", "strings");
    for (std::size_t i = 0; i < w.size(); ++i) {
      if (!w[i].IsScalar()) m.fail_at(w[i], m.join("warnings") + "[" + std::to_string(i) + "]", "expected a string");
      meta.warnings.push_back(w[i].Scalar());
    }
  }
  m.done();
  return meta;
}

}  // namespace

Params parse_params(std::string_view text, const std::string& name) {
  const YAML::Node root = parse_yaml(text, name);
  if (!root || root.IsNull()) throw InputError(name + ": empty parameter file");
  YamlMap top(root, "", name);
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

}  // namespace colibri
