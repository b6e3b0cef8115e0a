// The flight's tracking score (reference minus truth, as the paper's Tables I and II) and the
// builder of each cycle's log row: two of the flight loop's stages.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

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

/// What one cycle logs: every group the flight loop writes (flight_log_groups()); the vis group
/// when a fix came since the last row, gt when the link knows the truth.
struct CycleRecord {
  const NavSample& nav;
  const Vec4& u;
  const Vec8& est;
  const Vec4* ref;  ///< none: a cycle outside the mission (the brake before landing)
  const std::optional<VisualFix>& fix;
  const std::optional<TruthState>& truth;
  const std::string& event;
  const std::optional<NavLinkInfo>& link;
};
LogRow log_row(const CycleRecord& c);

}  // namespace colibri::flight
