// The parameter file's reader: types and structure here, values judged by each section's
// validate() (params_validate.cpp), every error naming the file, the line and the key path.
#include <fstream>
#include <limits>
#include <vector>
#include <sstream>

#include "colibri/core/error.hpp"
#include "colibri/core/yaml_reader.hpp"
#include "colibri/core/param_tables.hpp"

namespace colibri {

using namespace params_rules;

namespace {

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
  m.expect({"process_accel", "position_walk", "yaw_bias_walk", "measurement", "states"});
  FilterParams f;
  f.process_accel = m.axes("process_accel", kXyz);
  read_scalars(m, f, kFilterKeys);
  if (m.has("states")) {
    // Optional, and each of its keys: a state left out is off (its time keeps the default).
    YamlMap st = m.sub("states");
    for (const auto& k : kFilterStateKeys) f.*k.member = st.num_or(k.key, f.*k.member);
    st.done();
  }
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

// Lines [first, last) of text, 0-based; the last line's newline kept.
std::string lines_of(std::string_view text, int first, int last) {
  std::size_t a = 0, line = 0;
  for (; line < static_cast<std::size_t>(first) && a < text.size(); ++line) {
    const std::size_t nl = text.find('\n', a);
    a = nl == std::string_view::npos ? text.size() : nl + 1;
  }
  std::size_t b = a;
  for (; line < static_cast<std::size_t>(last) && b < text.size(); ++line) {
    const std::size_t nl = text.find('\n', b);
    b = nl == std::string_view::npos ? text.size() : nl + 1;
  }
  return std::string(text.substr(a, b - a));
}

// Whether a line is blank or a comment at column 0 (which belongs to what follows).
bool loose_line(std::string_view line) {
  return line.find_first_not_of(" \t\r") == std::string_view::npos || line.front() == '#';
}

// A section owned above core, kept as its text: from its key's line to the next top-level key's,
// less the blank lines and column-0 comments at its end.
YamlSection keep_section(YamlMap& top, const YAML::Node& root, std::string_view text, const char* key) {
  const YAML::Node value = top.get(key);
  int first = -1, next = std::numeric_limits<int>::max();
  bool at_margin = true;
  YAML::Node at = value;  // where errors point: the key (an alias's value has its anchor's line)
  for (auto it = root.begin(); it != root.end(); ++it)
    if (it->first.Scalar() == key) {
      first = it->first.Mark().line;
      at_margin = it->first.Mark().column == 0;
      at = it->first;
    }
  for (auto it = root.begin(); it != root.end(); ++it) {
    const int line = it->first.Mark().line;
    if (it->first.Scalar() != key && line >= first && line < next) next = line;
  }
  if (root.Style() == YAML::EmitterStyle::Flow || first < 0 || next == first || !at_margin)
    top.fail_at(at, key, "write the file in block style, each top-level key at the start of its own line");
  std::vector<std::string> lines;
  std::stringstream ss(lines_of(text, first, next));
  for (std::string l; std::getline(ss, l);) lines.push_back(l);
  while (lines.size() > 1 && loose_line(lines.back())) lines.pop_back();
  YamlSection out{"", top.file(), first + 1};
  for (const auto& l : lines) out.text += l + "\n";
  // Read alone, the text must be that one entry: what core writes back is read the same way.
  bool one_entry = false;
  try {
    const YAML::Node alone = parse_yaml(out.text, top.file());
    one_entry = alone.IsMap() && alone.size() == 1 && alone[key];
  } catch (const InputError&) {
    // an alias of an anchor elsewhere in the file, or a key's syntax spread over lines
  }
  if (!one_entry) top.fail_at(at, key, "write the file in block style, each top-level key at the start of its own line");
  return out;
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
  if (top.has("sim")) p.sim = keep_section(top, root, text, "sim");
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
