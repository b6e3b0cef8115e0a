// The flight's tracking score (reference minus truth, as the paper's Tables I and II) and the
// builder of each cycle's log row: two of the flight loop's stages.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "colibri/core/consistency.hpp"
#include "colibri/core/flight_log.hpp"
#include "colibri/core/types.hpp"
#include "colibri/flight/runtime.hpp"

namespace colibri::flight {

/// Per axis x, y, z (m) and yaw (rad, wrapped): the RMSE and the largest error of the reference
/// against the truth, over the cycles added.
class TrackingScore {
 public:
  void add(const Vec4& ref, const TruthState& truth, bool saturated);
  Vec4 rmse() const;
  const Vec4& max() const { return max_; }
  std::uint64_t cycles() const { return n_; }
  std::uint64_t saturated() const { return saturated_; }  ///< of those, cycles with a saturated command

 private:
  Vec4 sq_ = Vec4::Zero(), max_ = Vec4::Zero();
  std::uint64_t n_ = 0, saturated_ = 0;
};

/// The filter's consistency against the truth: NEES over eq. (5)'s 8 states, e^T P^-1 e with e the
/// estimate minus the truth (yaw wrapped), sampled every `every_s` of time so that the samples are
/// nearly independent (a fix every 33 ms pulls the position error back within a second), which
/// their mean's 95 % band assumes; and per state the mean of e_i^2 / P_ii (1 when P_ii is right).
class EstimateScore {
 public:
  explicit EstimateScore(double every_s = 1.0) : every_s_(every_s) {}
  void add(double t, const estimation::FilterState& s, const TruthState& truth);
  Consistency nees() const { return nees_.get(); }
  Vec8 per_state() const { return n_ ? Vec8(sum_ / static_cast<double>(n_)) : Vec8::Zero(); }

 private:
  double every_s_;
  std::optional<double> next_t_;
  ConsistencyAccumulator nees_{8};
  Vec8 sum_ = Vec8::Zero();
  std::uint64_t n_ = 0;
};

/// What one cycle logs: every group the flight loop writes (flight_log_groups()); the vis group
/// when a fix came since the last row, gt when the link knows the truth.
struct CycleRecord {
  const NavSample& nav;
  const Vec4& u;
  const Vec8& est;
  const Vec4* ref;  ///< none: a cycle outside the mission (the brake before landing)
  const std::optional<VisualFix>& fix;
  const std::optional<double>& mark_yaw;  ///< rad, the heading from the mark's pose in the fix's image
  const std::optional<TruthState>& truth;
  const std::string& event;
  const std::optional<NavLinkInfo>& link;
};
LogRow log_row(const CycleRecord& c);

}  // namespace colibri::flight
