// Each parameter section's validate() (params.hpp), from the one table of ranges (param_tables.hpp).
#include <string>

#include "colibri/core/error.hpp"
#include "colibri/core/param_tables.hpp"

namespace colibri {

using namespace params_rules;

namespace {

std::optional<ParamIssue> check_axes(const Vec4& v, const char* key, const char* const names[4], const Range& r) {
  for (int i = 0; i < 4; ++i)
    if (auto why = r.check(v(i))) return ParamIssue{std::string(key) + "." + names[i], *why};
  return std::nullopt;
}

template <int N>
std::optional<ParamIssue> check_list(const Eigen::Matrix<double, N, 1>& v, const std::string& key, const Range& r) {
  for (int i = 0; i < N; ++i)
    if (auto why = r.check(v(i))) return ParamIssue{key + "[" + std::to_string(i) + "]", *why};
  return std::nullopt;
}

}  // namespace

void throw_missing_section(const Params& p, const char* section, std::string_view who) {
  throw InputError(p.source + ": section '" + section + "' is missing (needed by " + std::string(who) + ")");
}

void throw_if_invalid(const std::optional<ParamIssue>& issue, std::string_view section) {
  if (issue) throw InputError(std::string(section) + "." + issue->key + ": " + issue->why);
}

std::optional<ParamIssue> ModelParams::validate() const {
  for (int i = 0; i < 8; ++i)
    if (auto why = kPositive.check(K(i))) return ParamIssue{k_name(i), *why};
  for (int i = 0; i < 4; ++i)
    if (auto why = kDelay.check(delay_s(i))) return ParamIssue{kDelayKeys[i], *why};
  if (sigma_K)
    for (int i = 0; i < 8; ++i)
      if (auto why = kNonNeg.check((*sigma_K)(i))) return ParamIssue{"sigma." + k_name(i), *why};
  return std::nullopt;
}

std::optional<ParamIssue> FilterParams::validate() const {
  if (auto e = check_axes(process_accel, "process_accel", kXyz, kPositive)) return e;
  if (auto e = check_scalars(*this, kFilterKeys)) return e;
  if (auto e = check_scalars(*this, kFilterStateKeys, "states.")) return e;
  return check_scalars(*this, kMeasurementKeys, "measurement.");
}

std::optional<ParamIssue> ControllerParams::validate() const {
  if (auto e = check_axes(kp, "kp", kXyz, kPositive)) return e;
  if (auto e = check_axes(kd, "kd", kXyz, kPositive)) return e;
  return check_axes(u_max, "u_max", kUAxes, kFraction);
}

std::optional<ParamIssue> CameraParams::validate() const {
  if (width <= 0) return ParamIssue{"width", "must be > 0 px"};
  if (height <= 0) return ParamIssue{"height", "must be > 0 px"};
  if (auto why = kPositive.check(fx)) return ParamIssue{"fx", *why};
  if (auto why = kPositive.check(fy)) return ParamIssue{"fy", *why};
  return std::nullopt;
}

std::optional<ParamIssue> MarkerParams::validate() const {
  for (std::size_t i = 0; i < 4; ++i)
    for (std::size_t j = i + 1; j < 4; ++j)
      if ((points_m[i] - points_m[j]).norm() < 1e-3)
        return ParamIssue{"points", "points " + std::to_string(i) + " and " + std::to_string(j) + " coincide"};
  if (auto why = kPositive.check(blob_radius)) return ParamIssue{"blob_radius", *why};
  if (auto e = check_list<3>(hsv_low, "hsv_low", kHsv)) return e;
  if (auto e = check_list<3>(hsv_high, "hsv_high", kHsv)) return e;
  if (hsv_low(0) > 180 || hsv_high(0) > 180) return ParamIssue{"hsv_low", "hue must be in [0, 180] (OpenCV's scale)"};
  if (auto why = kNonNeg.check(min_blob_area)) return ParamIssue{"min_blob_area", *why};
  return std::nullopt;
}

}  // namespace colibri
