// The parameter file's keys, units and ranges, once: the sections' validate(), the reader and the
// writer all read these tables, so a key is spelled, ranged and documented in one place.
#pragma once

#include <limits>
#include <optional>
#include <string>

#include "colibri/core/files.hpp"
#include "colibri/core/params.hpp"

namespace colibri::params_rules {

struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;
  const char* text = "";
  /// Why x is outside ("must be > 0, got -1"), or nothing.
  std::optional<std::string> check(double x) const {
    const bool below = lo_open ? !(x > lo) : !(x >= lo);
    const bool above = hi_open ? !(x < hi) : !(x <= hi);
    if (!below && !above) return std::nullopt;
    return std::string(text) + ", got " + format_double(x);
  }
};
inline const Range kAny{};
inline const Range kPositive{0.0, std::numeric_limits<double>::infinity(), true, false, "must be > 0"};
inline const Range kNonNeg{0.0, std::numeric_limits<double>::infinity(), false, false, "must be >= 0"};
inline const Range kProb{0.0, 1.0, false, true, "must be in [0, 1)"};
inline const Range kFraction{0.0, 1.0, true, false, "must be in (0, 1]"};
inline const Range kDelay{0.0, 1.0, false, false, "must be in [0, 1] s"};
inline const Range kHsv{0.0, 255.0, false, false, "must be in [0, 255]"};
inline const Range kStep{0.0, 0.1, true, false, "must be in (0, 0.1] s"};

/// One number of a flat section: its key, where it lives, its range and its unit (the written
/// file's comment, or null).
template <class S>
struct Scalar {
  const char* key;
  double S::*member;
  Range range;
  const char* unit;
};

inline constexpr const char* kXyz[4] = {"x", "y", "z", "yaw"};
inline constexpr const char* kUAxes[4] = {"vx", "vy", "z", "yaw"};
inline constexpr const char* kDelayKeys[4] = {"delay_vx", "delay_vy", "delay_z", "delay_yaw"};

/// "K1" .. "K8" (built by appending: GCC 12 warns falsely on "K" + std::string).
inline std::string k_name(int i) {
  std::string s(1, 'K');
  s += static_cast<char>('1' + i);
  return s;
}

inline const Scalar<FilterParams> kFilterKeys[] = {
    {"position_walk", &FilterParams::position_walk, kNonNeg, "m/sqrt(s), horizontal position random walk between fixes"},
    {"yaw_bias_walk", &FilterParams::yaw_bias_walk, kNonNeg, "rad/sqrt(s), random walk of the navdata yaw's offset"},
};

inline const Scalar<FilterParams> kMeasurementKeys[] = {
    {"z", &FilterParams::meas_z, kPositive, "m"},
    {"yaw", &FilterParams::meas_yaw, kPositive, "rad"},
    {"vx", &FilterParams::meas_vx, kPositive, "m/s, body frame"},
    {"vy", &FilterParams::meas_vy, kPositive, "m/s, body frame"},
    {"vis_x", &FilterParams::meas_vis_x, kPositive, "m, world frame"},
    {"vis_y", &FilterParams::meas_vis_y, kPositive, "m, world frame"},
    {"vis_yaw", &FilterParams::meas_vis_yaw, kPositive, "rad, heading from the mark's pose"},
};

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

/// The first scalar of `keys` outside its range, its key under `prefix` ("measurement.").
template <class S, std::size_t N>
std::optional<ParamIssue> check_scalars(const S& s, const Scalar<S> (&keys)[N], const std::string& prefix = "") {
  for (const auto& k : keys)
    if (auto why = k.range.check(s.*k.member)) return ParamIssue{prefix + k.key, *why};
  return std::nullopt;
}

}  // namespace colibri::params_rules
