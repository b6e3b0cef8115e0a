// The parameter file's keys, units and ranges, once: the sections' validate(), the reader and the
// writer all read these tables, so a key is spelled, ranged and documented in one place. Core's
// sections and the simulator's (colibri/sim/params.hpp) are read and written through them.
#pragma once

#include <limits>
#include <optional>
#include <string>

#include <yaml-cpp/yaml.h>

#include "colibri/core/files.hpp"
#include "colibri/core/params.hpp"
#include "colibri/core/yaml_reader.hpp"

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

/// `filter.states`: written only when one is on, so files from before them read and write as they did.
inline const Scalar<FilterParams> kFilterStateKeys[] = {
    {"velocity_bias", &FilterParams::velocity_bias, kNonNeg, "m/s, stationary std of the navdata body-velocity bias; 0: off"},
    {"velocity_bias_time", &FilterParams::velocity_bias_time, kPositive, "s, its correlation time"},
    {"disturbance_xy", &FilterParams::disturbance_xy, kNonNeg, "m/s^2/sqrt(s), horizontal disturbance random walk; 0: off"},
    {"disturbance_z", &FilterParams::disturbance_z, kNonNeg, "m/s^2/sqrt(s), vertical disturbance random walk; 0: off"},
    {"disturbance_z_time", &FilterParams::disturbance_z_time, kNonNeg, "s, its decay time constant; 0: it walks"},
    {"altitude_offset", &FilterParams::altitude_offset, kNonNeg, "m, stationary std of the navdata altitude's offset; 0: off"},
    {"altitude_offset_time", &FilterParams::altitude_offset_time, kPositive, "s, its correlation time"},
    {"heading_offset", &FilterParams::heading_offset, kNonNeg, "rad, the navdata yaw's offset as a state: its std before the mark; 0: off"},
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

/// The first scalar of `keys` outside its range, its key under `prefix` ("measurement.").
template <class S, std::size_t N>
std::optional<ParamIssue> check_scalars(const S& s, const Scalar<S> (&keys)[N], const std::string& prefix = "") {
  for (const auto& k : keys)
    if (auto why = k.range.check(s.*k.member)) return ParamIssue{prefix + k.key, *why};
  return std::nullopt;
}

/// Reads every scalar of `keys` from `m`.
template <class S, std::size_t N>
void read_scalars(YamlMap& m, S& out, const Scalar<S> (&keys)[N]) {
  for (const auto& k : keys) out.*k.member = m.num(k.key);
}

/// A section read whole: its values judged by its validate(), an issue reported at its key's line.
template <class S>
S judged(const YamlMap& m, S s) {
  if (const auto issue = s.validate()) m.fail_at(yaml_node_at(m.node(), issue->key), m.join(issue->key), issue->why);
  return s;
}

/// `key: value  # unit`, the value exact (format_double).
inline void emit_number(YAML::Emitter& e, const char* key, double v, const char* unit = nullptr) {
  e << YAML::Key << key << YAML::Value << format_double(v);
  if (unit) e << YAML::Comment(unit);
}

/// `key: [a, b, c]  # unit`.
template <int N>
void emit_list(YAML::Emitter& e, const char* key, const Eigen::Matrix<double, N, 1>& v, const char* unit = nullptr) {
  e << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < N; ++i) e << format_double(v(i));
  e << YAML::EndSeq;
  if (unit) e << YAML::Comment(unit);
}

template <class S, std::size_t N>
void emit_scalars(YAML::Emitter& e, const S& in, const Scalar<S> (&keys)[N]) {
  for (const auto& k : keys) emit_number(e, k.key, in.*k.member, k.unit);
}

}  // namespace colibri::params_rules
