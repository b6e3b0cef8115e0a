// The paper's published tracking errors, the figures colibri's flights are held against.
#pragma once

#include "colibri/core/types.hpp"

namespace colibri::report {

/// One of the paper's tables: per axis x, y, z (m) and yaw (rad).
struct PaperTable {
  const char* name;   ///< "Table I"
  const char* title;  ///< "circle"
  const char* mission;  ///< the builtin mission flown: "circle"
  Vec4 rmse;
  Vec4 max;
};

/// Table I: the circle (experiment 3).
inline const PaperTable kTableI{"Table I", "circle", "circle", Vec4(0.0645, 0.0655, 0.0374, 0.0162),
                                Vec4(0.1481, 0.1404, 0.0944, 0.0296)};
/// Table II: the figure eight (experiment 4).
inline const PaperTable kTableII{"Table II", "figure eight", "eight", Vec4(0.0570, 0.0554, 0.0827, 0.0211),
                                 Vec4(0.1368, 0.2139, 0.1571, 0.0722)};

}  // namespace colibri::report
