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

/// `sim.ardrone`: the firmware-in-the-loop plant (docs/simulator.md gives each constant's source).
struct ArdronePlantParams {
  /// The preset the values start from ("paper", "indoor"; docs/simulator.md), or empty: every key
  /// given. A file with a preset holds only the keys that differ from it.
  std::string preset;
  double euler_angle_max = 0.0;         ///< rad, pitch at |u_vx| = 1 (roll: times lateral_tilt_ratio)
  double lateral_tilt_ratio = 1.0;      ///< roll per unit u_vy over pitch per unit u_vx
  double control_vz_max = 0.0;          ///< m/s, climb rate at u_z = 1
  double control_yaw = 0.0;             ///< rad/s, yaw rate at u_yaw = 1
  double attitude_frequency = 0.0;      ///< rad/s, natural frequency of the attitude loop
  double attitude_damping = 0.0;        ///< damping ratio of the attitude loop
  double drag_linear = 0.0;             ///< 1/s
  double drag_quadratic = 0.0;          ///< 1/m
  double lateral_drag_ratio = 1.0;      ///< drag along y_b over drag along x_b
  double vz_time_constant = 0.0;        ///< s, first-order vertical-speed loop
  double yaw_rate_time_constant = 0.0;  ///< s, first-order yaw-rate loop
  double command_delay = 0.0;           ///< s, transport delay of every command
  double vertical_delay = 0.0;          ///< s, more delay on u_z (the firmware's altitude loop)
  double altitude_max = 0.0;            ///< m, the firmware stops climbing here
  /// The firmware's hover (PCMD flag 0), on its own velocity estimate: it brakes at
  /// hover_velocity_gain (1/s) until under hover_fix_speed (m/s), then holds that point with
  /// hover_position_gain (1/s^2) on the estimate integrated.
  double hover_velocity_gain = 0.0;
  double hover_position_gain = 0.0;
  double hover_fix_speed = 0.0;
};

/// `sim.navdata`: sensor rates and noise (docs/simulator.md).
struct NavdataSimParams {
  double rate = 0.0;                     ///< Hz (200 full mode, 15 demo mode)
  double altitude_noise = 0.0;           ///< m, white, level
  double altitude_noise_tilt = 0.0;      ///< m/rad, growth of that noise with the tilt
  double altitude_offset = 0.0;          ///< m, stationary std of the sonar's slowly wandering offset
  double altitude_offset_time = 0.0;     ///< s, correlation time of that offset
  double altitude_outlier_probability = 0.0;  ///< per sample
  double altitude_outlier_size = 0.0;    ///< m, outliers are uniform in +-size
  double velocity_noise = 0.0;           ///< m/s, white, per body axis
  double velocity_bias = 0.0;            ///< m/s, stationary std of the wandering bias per axis
  double velocity_bias_time = 0.0;       ///< s, correlation time of that bias
  double yaw_noise = 0.0;                ///< rad, white
  double yaw_drift = 0.0;                ///< rad/s, stationary std of the slowly wandering yaw-rate bias
  double yaw_drift_time = 0.0;           ///< s, correlation time of that bias
  double attitude_noise = 0.0;           ///< rad, white, roll and pitch
  double loss_probability = 0.0;         ///< each packet lost independently with this probability
  double burst_rate = 0.0;               ///< 1/s, rate of degraded-link bursts (Wi-Fi scans)
  double burst_duration = 0.0;           ///< s
  double burst_packet_rate = 0.0;        ///< Hz, packets that still arrive during a burst
};

/// `sim.wind`: horizontal wind, mean plus first-order (Gauss-Markov) gusts.
struct WindParams {
  Vec2 mean_w = Vec2::Zero();  ///< m/s, world frame
  double gust_std = 0.0;       ///< m/s, stationary std per axis
  double gust_time = 0.0;      ///< s, correlation time
};

/// A scheduled push: a velocity impulse (paper experiment 1).
struct Push {
  double t = 0.0;             ///< s
  Vec3 dv_w = Vec3::Zero();   ///< m/s, world frame
};

/// `sim.camera`: image timing, rendering effects and the geometric fix model.
struct CameraSimParams {
  double rate = 0.0;              ///< Hz
  double latency = 0.0;           ///< s, capture to delivery
  double max_range = 0.0;         ///< m, blobs farther away are not seen
  double fix_noise = 0.0;         ///< m, std of the geometric (non-rendered) fix model
  double blur_sigma = 0.0;        ///< px, Gaussian blur (0: none)
  double pixel_noise = 0.0;       ///< grey levels, std of the sensor noise (0: none)
  double illumination_std = 0.0;  ///< relative, std of the per-frame brightness gain (0: constant)
  std::vector<Vec3> occluder_w;   ///< m, empty or the four corners of a flat occluder
};

/// Disturbances inside the firmware's loops (docs/simulator.md): smooth wanders of the height and
/// the heading about what the loops hold, each a critically damped second-order Gauss-Markov
/// process whose rate is added to the loop's set-point.
struct DisturbanceParams {
  double height_slow = 0.0;       ///< m, stationary std of the slow height wander
  double height_slow_time = 0.0;  ///< s, its time constant
  double height_fast = 0.0;       ///< m, the fast one
  double height_fast_time = 0.0;  ///< s
  double heading = 0.0;           ///< rad, stationary std of the heading wander
  double heading_time = 0.0;      ///< s
};

/// `sim`: everything the simulator needs beyond `model`, `camera` and `marker`.
struct SimParams {
  double step = 0.0;  ///< s, physics step
  ArdronePlantParams ardrone;
  NavdataSimParams navdata;
  WindParams wind;
  DisturbanceParams disturbance;
  CameraSimParams camera;
  std::vector<Push> pushes;
  std::optional<ParamIssue> validate() const;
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
  std::optional<SimParams> sim;
  MetaParams meta;
  std::string source = "<defaults>";  ///< file it was read from, for messages (not written)
};

/// A complete default file: the paper group's K (docs/math.md), the ardrone_autonomy front camera
/// calibration, the default mark, the simulator's defaults.
Params default_params();

/// The paper's group's constants (../paper NOTES: K1..K8 of their simulation, zero delays): where
/// identification starts, and `colibri params defaults --model paper`.
ModelParams paper_model();

/// The drone of a preset of sim.ardrone ("paper", "indoor"), or nothing for another name.
std::optional<ArdronePlantParams> ardrone_preset(const std::string& name);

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
