// What a mission hands the controller at each time: the desired pose and its derivatives.
#pragma once

#include "colibri/core/types.hpp"

namespace colibri::missions {

/// Desired pose X_d = [x, y, z, psi] (world frame, m and rad) with its first and second time
/// derivatives (feed-forward; analytic for parametric trajectories).
struct Reference {
  Vec4 x = Vec4::Zero();
  Vec4 xd = Vec4::Zero();
  Vec4 xdd = Vec4::Zero();
};

}  // namespace colibri::missions
