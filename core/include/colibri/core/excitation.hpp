// Multi-level random steps on the four command channels: the identification flights' excitation,
// shared by the simulator's truth-held pilot and the runtime's `fly excite` (docs/ident.md).
#pragma once

#include <array>
#include <cstdint>
#include <random>

#include "colibri/core/types.hpp"

namespace colibri {

/// Throws InputError unless amplitude is in (0, 1] (its flag, --amplitude, named) and
/// 0 < hold_min_s <= hold_max_s: the design every pilot's options check.
void check_step_design(double amplitude, double hold_min_s, double hold_max_s);

/// Per channel, a level drawn from {-1, -0.5, 0.5, 1} x amplitude, held for a time drawn uniformly
/// in [hold_min_s, hold_max_s]; channels switch independently. One generator for the four, drawn
/// in channel order at each switch (level, then hold), so that a seed is one excitation.
class StepExcitation {
 public:
  /// amplitude: per channel, fraction of full scale, >= 0 (0: that channel is not excited).
  StepExcitation(const Vec4& amplitude, double hold_min_s, double hold_max_s, std::uint64_t seed);
  /// The levels in force at t (s; t never goes back between calls).
  Vec4 at(double t);
  /// Channel i's next level is drawn from the half of the levels with this sign (+1 or -1; 0:
  /// either): a caller that must bring a channel back steers the draw, not the hold times.
  void steer(std::size_t i, int sign) { steer_[i] = sign; }
  /// Sets channel i to zero now; its next level is drawn at once on the following call.
  void drop(std::size_t i) {
    level_[i] = 0.0;
    until_[i] = -1e300;
  }
  double level(std::size_t i) const { return level_[i]; }  ///< channel i's level in force

 private:
  Vec4 amplitude_;
  double hold_min_s_, hold_max_s_;
  std::mt19937_64 eng_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::array<double, 4> level_{};
  std::array<double, 4> until_{};
  std::array<int, 4> steer_{};
};

}  // namespace colibri
