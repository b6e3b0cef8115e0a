// The excitation's levels and holds (excitation.hpp).
#include "colibri/core/excitation.hpp"

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"

namespace colibri {

void check_step_design(double amplitude, double hold_min_s, double hold_max_s) {
  if (!(amplitude > 0.0) || amplitude > 1.0) throw InputError("--amplitude: must be in (0, 1], got " + format_fixed(amplitude, 3));
  if (!(hold_min_s > 0.0) || !(hold_max_s >= hold_min_s)) throw InputError("excitation holds: need 0 < hold_min_s <= hold_max_s");
}

StepExcitation::StepExcitation(const Vec4& amplitude, double hold_min_s, double hold_max_s, std::uint64_t seed)
    : amplitude_(amplitude), hold_min_s_(hold_min_s), hold_max_s_(hold_max_s), eng_(seed) {
  until_.fill(-1.0);
}

Vec4 StepExcitation::at(double t) {
  static constexpr double kLevels[4] = {-1.0, -0.5, 0.5, 1.0};
  Vec4 out;
  for (std::size_t i = 0; i < 4; ++i) {
    if (t >= until_[i]) {
      auto pick = static_cast<std::size_t>(uniform_(eng_) * 4.0) % 4;
      // Steered: the draw's level mirrored into the wanted sign, so the magnitudes keep their odds.
      if (steer_[i] != 0 && (kLevels[pick] > 0.0) != (steer_[i] > 0)) pick = 3 - pick;
      level_[i] = amplitude_(static_cast<int>(i)) * kLevels[pick];
      until_[i] = t + hold_min_s_ + (hold_max_s_ - hold_min_s_) * uniform_(eng_);
    }
    out(static_cast<int>(i)) = level_[i];
  }
  return out;
}

}  // namespace colibri
