// Parameter file, version 1 (schema colibri-params/1): one YAML file, one struct per section
// (docs/formats.md). Values are what a person reasons about: standard deviations, not variances.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "colibri/core/model.hpp"
#include "colibri/core/types.hpp"

namespace colibri {

inline constexpr const char* kParamsSchema = "colibri-params/1";

/// What is wrong with a section's values, in Ceres' Options::IsValid manner: the key (its path
/// within the section, "measurement.z", "points[2]") and why ("must be > 0, got -1").
struct ParamIssue {
  std::string key;
  std::string why;
};
/// Throws InputError "<section>.<key>: <why>" when there is an issue.
void throw_if_invalid(const std::optional<ParamIssue>& issue, std::string_view section);

/// `model`: K1..K8 of eq. (2) and the per-axis input delays.
struct ModelParams {
  ModelGains<double> K = ModelGains<double>::Zero();  ///< K1..K8, all > 0 (units in model.hpp)
  Vec4 delay_s = Vec4::Zero();  ///< s, input delay of u_vx, u_vy, u_z, u_yaw, each in [0, 1]
  /// One-sigma uncertainty of K1..K8 (key `sigma`, optional): written by identification.
  std::optional<ModelGains<double>> sigma_K;
  std::optional<ParamIssue> validate() const;
};

/// `filter`: noise levels of the Kalman filter (paper section III), as standard deviations.
struct FilterParams {
  /// White-noise-acceleration density of the constant-velocity model (6) per axis x, y, z (m/s^2
  /// per sqrt(Hz)) and yaw (rad/s^2 per sqrt(Hz)): Q = q^2 [dt^3/3, dt^2/2; dt^2/2, dt] per axis.
  Vec4 process_accel = Vec4::Zero();
  /// m/sqrt(s): random walk of the horizontal position, Q_xx += position_walk^2 dt (the navdata
  /// velocities' unmodelled bias, integrated), so the position's uncertainty grows without fixes.
  double position_walk = 0.0;
  /// rad/sqrt(s): random walk of the navdata yaw's offset from the true heading, estimated from the
  /// mark's heading (HeadingBias in runtime/estimation).
  double yaw_bias_walk = 0.0;
  double meas_z = 0.0;      ///< m, navdata altitude
  double meas_yaw = 0.0;    ///< rad, navdata yaw
  double meas_vx = 0.0;     ///< m/s, navdata body velocity along x_b
  double meas_vy = 0.0;     ///< m/s, navdata body velocity along y_b
  double meas_vis_x = 0.0;  ///< m, visual fix x_w
  double meas_vis_y = 0.0;  ///< m, visual fix y_w
  double meas_vis_yaw = 0.0;  ///< rad, heading from the mark's pose
  /// States beyond eq. (5), `states` in the file; each is off at 0 (docs/math.md).
  double velocity_bias = 0.0;         ///< m/s, stationary std of the navdata body-velocity bias (Gauss-Markov)
  double velocity_bias_time = 60.0;   ///< s, its correlation time
  double disturbance_xy = 0.0;        ///< m/s^2/sqrt(s), random walk of the horizontal disturbance (world)
  double disturbance_z = 0.0;         ///< m/s^2/sqrt(s), random walk of the vertical disturbance
  /// s: the vertical disturbance decays towards 0 with this time constant (Gauss-Markov, driven by
  /// the same density); 0: it walks.
  double disturbance_z_time = 0.0;
  double altitude_offset = 0.0;       ///< m, stationary std of the navdata altitude's slow offset (Gauss-Markov)
  double altitude_offset_time = 30.0;  ///< s, its correlation time
  /// rad: the navdata yaw's offset from the true heading as a filter state, its std before the
  /// mark's headings have come (walking by yaw_bias_walk); 0: estimated outside the filter.
  double heading_offset = 0.0;
  /// Whether any planar state beyond eq. (5) is on: the velocity bias, the horizontal
  /// disturbance, the heading offset.
  bool planar_states() const { return velocity_bias > 0.0 || disturbance_xy > 0.0 || heading_offset > 0.0; }
  /// The vertical disturbance or the altitude offset.
  bool vertical_states() const { return disturbance_z > 0.0 || altitude_offset > 0.0; }
  /// No extra state on but the disturbances (what the controller cancels).
  bool disturbances_only() const { return !(velocity_bias > 0.0 || altitude_offset > 0.0 || heading_offset > 0.0); }
  std::optional<ParamIssue> validate() const;
};

/// `controller`: gains of the inverse-dynamics law (12) and output limits.
struct ControllerParams {
  Vec4 kp = Vec4::Zero();        ///< 1/s^2, per axis x, y, z, yaw (natural frequency sqrt(kp))
  Vec4 kd = Vec4::Zero();        ///< 1/s, per axis (damping ratio kd / (2 sqrt(kp)))
  Vec4 u_max = Vec4::Ones();     ///< saturation of u_vx, u_vy, u_z, u_yaw, each in (0, 1]
  std::optional<ParamIssue> validate() const;
};

/// `camera`: the front camera's pinhole-plus-plumb_bob model and where it sits on the body.
struct CameraParams {
  int width = 0;   ///< px
  int height = 0;  ///< px
  double fx = 0, fy = 0, cx = 0, cy = 0;   ///< px
  std::array<double, 5> distortion{};      ///< plumb_bob k1, k2, p1, p2, k3
  Vec3 t_b_c = Vec3::Zero();    ///< m, camera centre in the body frame
  /// rad, roll, pitch, yaw of the camera relative to a camera looking straight along x_b
  /// (image x to the right of the body, image y down).
  Vec3 mount_rpy = Vec3::Zero();
  std::optional<ParamIssue> validate() const;
};

/// `marker`: the orange four-blob visual mark, in its own frame {M} (x right, y up, z out of the
/// wall towards the viewer), and its pose in the world.
struct MarkerParams {
  std::array<Vec3, 4> points_m{};   ///< m, blob centres in {M}
  double blob_radius = 0.0;         ///< m, radius of each round sticker
  Vec3 hsv_low = Vec3::Zero();      ///< OpenCV HSV (H 0..180, S, V 0..255); low H > high H wraps
  Vec3 hsv_high = Vec3::Zero();
  double min_blob_area = 0.0;       ///< px, smaller blobs are ignored
  Vec3 position_w = Vec3::Zero();   ///< m, origin of {M} in the world
  double yaw_w = 0.0;               ///< rad, heading of z_m (the mark's facing direction); the mark is vertical
  std::optional<ParamIssue> validate() const;
};

/// A scheduled push: a velocity impulse (paper experiment 1).
struct Push {
  double t = 0.0;             ///< s
  Vec3 dv_w = Vec3::Zero();   ///< m/s, world frame
};

/// A section owned by a library above core, kept as the YAML it was written in: `sim`, which
/// colibri/sim/params.hpp reads into the simulator's structs and writes. Core carries it from
/// the file read to the file written unchanged.
struct YamlSection {
  std::string text;    ///< the whole top-level entry, its key's line included ("sim:\n  step: ...")
  std::string source;  ///< the file it was read from, for messages
  int first_line = 1;  ///< 1-based line of text's first line in that file
};

/// One input a file was made from.
struct InputRecord {
  std::string path;
  std::string sha256;
};

/// `meta`: provenance of the file.
struct MetaParams {
  std::string schema = kParamsSchema;
  std::string created;                                 ///< ISO 8601 UTC
  std::string command;                                 ///< the command line that wrote the file
  std::vector<InputRecord> inputs;
  std::vector<std::pair<std::string, double>> figures; ///< named figures the file reached
  /// What the command warned of and wrote anyway (ident --force: why it would have refused);
  /// written only when there is some.
  std::vector<std::string> warnings;
};

struct Params {
  std::optional<ModelParams> model;
  std::optional<FilterParams> filter;
  std::optional<ControllerParams> controller;
  std::optional<CameraParams> camera;
  std::optional<MarkerParams> marker;
  std::optional<YamlSection> sim;  ///< the simulator's (colibri/sim/params.hpp)
  MetaParams meta;
  std::string source = "<defaults>";  ///< file it was read from, for messages (not written)
};

/// The default file's runtime sections: the paper group's K (docs/math.md), the ardrone_autonomy
/// front camera calibration, the default mark (sim::with_default_sim adds the simulator's).
Params default_params();

/// The paper's group's constants (../paper NOTES: K1..K8 of their simulation, zero delays): where
/// identification starts, and `colibri params defaults --model paper`.
ModelParams paper_model();

/// Parses YAML text; `name` is used in messages. Unknown keys, missing keys of a present section,
/// wrong types, non-finite and out-of-range values throw InputError naming "name:line: key.path".
Params parse_params(std::string_view text, const std::string& name);
Params read_params(const std::filesystem::path& path);

/// YAML text of the file, with units as comments; numbers round-trip exactly.
std::string emit_params(const Params& p);
/// Writes atomically (temporary file, then rename).
void write_params(const std::filesystem::path& path, const Params& p);

[[noreturn]] void throw_missing_section(const Params& p, const char* section, std::string_view who);

/// Returns the section or throws InputError "<file>: section 'model' is missing (needed by <who>)".
template <class T>
const T& require_section(const std::optional<T>& s, const Params& p, const char* section, std::string_view who) {
  if (!s) throw_missing_section(p, section, who);
  return *s;
}

}  // namespace colibri
