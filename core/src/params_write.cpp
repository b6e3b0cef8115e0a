// The parameter file's writer: every number exact, units as comments (params.hpp).
#include <yaml-cpp/yaml.h>

#include <stdexcept>

#include "colibri/core/files.hpp"
#include "colibri/core/param_tables.hpp"

namespace colibri {

using namespace params_rules;

namespace {

void axes(YAML::Emitter& e, const char* key, const Vec4& v, const char* const names[4], const char* unit) {
  e << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap;
  for (int i = 0; i < 4; ++i) e << YAML::Key << names[i] << YAML::Value << format_double(v(i));
  e << YAML::EndMap;
  if (unit) e << YAML::Comment(unit);
}

void emit_meta(YAML::Emitter& e, const MetaParams& meta) {
  e << YAML::Key << "schema" << YAML::Value << meta.schema;
  e << YAML::Key << "created" << YAML::Value << meta.created;
  e << YAML::Key << "command" << YAML::Value << meta.command;
  e << YAML::Key << "inputs" << YAML::Value << YAML::BeginSeq;
  for (const auto& in : meta.inputs)
    e << YAML::BeginMap << YAML::Key << "path" << YAML::Value << in.path << YAML::Key << "sha256"
      << YAML::Value << in.sha256 << YAML::EndMap;
  e << YAML::EndSeq;
  e << YAML::Key << "figures" << YAML::Value << YAML::BeginMap;
  for (const auto& [k, v] : meta.figures) e << YAML::Key << k << YAML::Value << format_double(v);
  e << YAML::EndMap;
  if (!meta.warnings.empty()) {
    e << YAML::Key << "warnings" << YAML::Value << YAML::BeginSeq;
    for (const std::string& w : meta.warnings) e << w;
    e << YAML::EndSeq;
  }
  e << YAML::EndMap;
}

void emit_model(YAML::Emitter& e, const ModelParams& m) {
  e << YAML::Key << "model" << YAML::Value << YAML::BeginMap;
  const char* units[8] = {"m/s^2 per unit u_vx", "1/s", "m/s^2 per unit u_vy", "1/s",
                          "m/s^2 per unit u_z",  "1/s", "rad/s^2 per unit u_yaw", "1/s"};
  for (int i = 0; i < 8; ++i) emit_number(e, k_name(i).c_str(), m.K(i), units[i]);
  emit_number(e, "delay_vx", m.delay_s(0), "s");
  emit_number(e, "delay_vy", m.delay_s(1), "s");
  emit_number(e, "delay_z", m.delay_s(2), "s");
  emit_number(e, "delay_yaw", m.delay_s(3), "s");
  if (m.sigma_K) {
    e << YAML::Key << "sigma" << YAML::Value << YAML::Flow << YAML::BeginMap;
    for (int i = 0; i < 8; ++i) e << YAML::Key << k_name(i) << YAML::Value << format_double((*m.sigma_K)(i));
    e << YAML::EndMap << YAML::Comment("one-sigma uncertainty of each K, from identification");
  }
  e << YAML::EndMap;
}

void emit_filter(YAML::Emitter& e, const FilterParams& f) {
  e << YAML::Key << "filter" << YAML::Value << YAML::BeginMap;
  axes(e, "process_accel", f.process_accel, kXyz, "white-noise acceleration, m/s^2/sqrt(Hz) (yaw: rad/s^2/sqrt(Hz))");
  emit_scalars(e, f, kFilterKeys);
  e << YAML::Key << "measurement" << YAML::Value << YAML::BeginMap;
  emit_scalars(e, f, kMeasurementKeys);
  e << YAML::EndMap;
  if (f.planar_states() || f.vertical_states()) {
    e << YAML::Key << "states" << YAML::Value << YAML::BeginMap;
    emit_scalars(e, f, kFilterStateKeys);
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
}

void emit_controller(YAML::Emitter& e, const ControllerParams& c) {
  e << YAML::Key << "controller" << YAML::Value << YAML::BeginMap;
  axes(e, "kp", c.kp, kXyz, "1/s^2");
  axes(e, "kd", c.kd, kXyz, "1/s");
  axes(e, "u_max", c.u_max, kUAxes, "fraction of the firmware limit");
  e << YAML::EndMap;
}

void emit_camera(YAML::Emitter& e, const CameraParams& c) {
  e << YAML::Key << "camera" << YAML::Value << YAML::BeginMap;
  emit_number(e, "width", c.width, "px");
  emit_number(e, "height", c.height, "px");
  emit_number(e, "fx", c.fx, "px");
  emit_number(e, "fy", c.fy, "px");
  emit_number(e, "cx", c.cx, "px");
  emit_number(e, "cy", c.cy, "px");
  Eigen::Matrix<double, 5, 1> d;
  for (int i = 0; i < 5; ++i) d(i) = c.distortion[static_cast<std::size_t>(i)];
  emit_list<5>(e, "distortion", d, "plumb_bob k1, k2, p1, p2, k3");
  emit_list<3>(e, "t_b_c", c.t_b_c, "m, camera centre in the body frame");
  emit_list<3>(e, "mount_rpy", c.mount_rpy, "rad, relative to looking along x_b");
  e << YAML::EndMap;
}

void emit_marker(YAML::Emitter& e, const MarkerParams& k) {
  e << YAML::Key << "marker" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "points" << YAML::Value << YAML::BeginSeq;
  for (const auto& pt : k.points_m) {
    e << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < 3; ++i) e << format_double(pt(i));
    e << YAML::EndSeq;
  }
  e << YAML::EndSeq << YAML::Comment("m, blob centres in the mark's frame");
  emit_number(e, "blob_radius", k.blob_radius, "m");
  emit_list<3>(e, "hsv_low", k.hsv_low, "OpenCV H 0..180, S, V 0..255");
  emit_list<3>(e, "hsv_high", k.hsv_high);
  emit_number(e, "min_blob_area", k.min_blob_area, "px");
  emit_list<3>(e, "position_w", k.position_w, "m, origin of the mark's frame in the world");
  emit_number(e, "yaw_w", k.yaw_w, "rad, direction the mark faces");
  e << YAML::EndMap;
}

}  // namespace

std::string emit_params(const Params& p) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "meta" << YAML::Value << YAML::BeginMap;
  emit_meta(e, p.meta);
  if (p.model) emit_model(e, *p.model);
  if (p.filter) emit_filter(e, *p.filter);
  if (p.controller) emit_controller(e, *p.controller);
  if (p.camera) emit_camera(e, *p.camera);
  if (p.marker) emit_marker(e, *p.marker);
  e << YAML::EndMap;
  if (!e.good()) throw std::runtime_error("YAML emitter: " + e.GetLastError());
  // The section owned above core follows as it was read or emitted by its owner.
  return std::string(e.c_str()) + "\n" + (p.sim ? p.sim->text : "");
}

void write_params(const std::filesystem::path& path, const Params& p) { write_file_atomic(path, emit_params(p)); }

}  // namespace colibri
