// The safety stage (safety.hpp).
#include "colibri/flight/safety.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"

namespace colibri::flight {

void Box::validate() const {
  if (!(min.array() < max.array()).all()) throw InputError("--box: each min must be below its max");
}

std::optional<std::string> mission_outside_box(const Box& box, const missions::Mission& m, double duration_s) {
  auto at = [](const Vec3& p) {
    std::string s = "(";
    s += format_fixed(p(0), 2);
    for (int k = 1; k < 3; ++k) s.append(", ").append(format_fixed(p(k), 2));
    return s.append(") m");
  };
  const Vec3 start = m.at(0.0).x.head<3>();
  if (!box.contains(start)) return "the mission's start point " + at(start) + " is outside the box";
  const int steps = static_cast<int>(std::ceil(duration_s / 0.05));
  for (int i = 1; i <= steps; ++i) {
    const double t = std::min(duration_s, 0.05 * i);
    const Vec3 p = m.at(t).x.head<3>();
    if (!box.contains(p)) return "the mission's reference leaves the box at " + format_fixed(t, 2) + " s, at " + at(p);
  }
  return std::nullopt;
}

void SafetyOptions::validate() const {
  if (!(max_position_std > 0)) throw InputError("flight: max_position_std must be > 0 m");
  if (!(land_after_hover_s > 0)) throw InputError("flight: land_after_hover_s must be > 0 s");
  if (!(max_fixless_s >= 0)) throw InputError("flight: max_fixless_s must be >= 0 s (0: off)");
  if (box) box->validate();
}

std::string LandingWatch::add(const NavSample& n) {
  const Vec2 p = odo_.add(n);
  const bool inside = (p.array() >= box_.min.head<2>().array()).all() && (p.array() <= box_.max.head<2>().array()).all() &&
                      n.z <= box_.max(2);
  if (inside || told_) return {};
  told_ = true;
  return "landing outside the box at (" + format_fixed(p(0), 2) + ", " + format_fixed(p(1), 2) + ", " + format_fixed(n.z, 2) +
         ") m, dead reckoned";
}

SafetyVerdict Safety::check(double t, const Vec8& x, double position_std, double since_fix_s) {
  SafetyVerdict v;
  const bool finite = x.allFinite();
  const bool uncertain = !(position_std <= o_.max_position_std);
  const bool fixless = o_.max_fixless_s > 0.0 && since_fix_s > o_.max_fixless_s;
  v.lost = !finite || uncertain || fixless;
  const bool hovering = hover_since_.has_value();  // since an earlier cycle
  if (v.lost) {
    ++hovers_;
    if (!hovering) {
      v.event = "hover: " + (!finite      ? std::string("non-finite estimate")
                             : uncertain ? "position std " + std::to_string(position_std) + " m above limit"
                                         : "no visual fix for " + format_fixed(o_.max_fixless_s, 1) + " s (the mark lost)");
      hover_since_ = t;
    }
    if (t - *hover_since_ >= o_.land_after_hover_s) v.end = "hovered " + format_fixed(o_.land_after_hover_s, 1) + " s on a lost estimate: land";
  } else {
    if (hovering) v.event = "resume: estimate recovered";
    hover_since_.reset();
  }
  v.hover = v.lost;
  if (o_.box && finite && !o_.box->contains(x.head<3>())) {
    v.hover = true;
    v.end_box = true;
    v.end = "outside the box at (" + format_fixed(x(0), 2) + ", " + format_fixed(x(1), 2) + ", " + format_fixed(x(2), 2) + ") m: land";
  }
  return v;
}

}  // namespace colibri::flight
