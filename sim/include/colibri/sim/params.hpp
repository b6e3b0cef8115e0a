// The simulator's parameters, section `sim` of the parameter file (docs/formats.md): owned here,
// read from and written to the section core keeps as YAML (Params::sim).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "colibri/core/params.hpp"
#include "colibri/core/types.hpp"

namespace colibri::sim {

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
  /// Steps of the mean (key `steps`, optional): from time t (s) on, dw_w (m/s, world frame) more.
  struct Step {
    double t = 0.0;
    Vec2 dw_w = Vec2::Zero();
  };
  std::vector<Step> steps;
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

/// The drone of a preset of sim.ardrone ("paper", "indoor"), or nothing for another name.
std::optional<ArdronePlantParams> ardrone_preset(const std::string& name);

/// The simulator's defaults: the `paper` drone, and the navdata, air and camera the real flights
/// were measured to have (docs/simulator.md).
SimParams default_sim_params();

/// The `sim` section of p, read strictly (an error names p's file, the line and "sim.key"); throws
/// InputError "<file>: section 'sim' is missing (needed by <who>)" when there is none.
SimParams sim_params(const Params& p, std::string_view who);
/// Sets p's `sim` section (its YAML, units as comments, numbers exact).
void set_sim_params(Params& p, const SimParams& s);
/// p with the simulator's defaults as its `sim` section.
Params with_default_sim(Params p);

}  // namespace colibri::sim
