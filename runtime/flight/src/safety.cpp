// The safety stage (safety.hpp).
#include "colibri/flight/safety.hpp"

#include <string>

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"

namespace colibri::flight {

void Box::validate() const {
  if (!(min.array() < max.array()).all()) throw InputError("--box: each min must be below its max");
}

void SafetyOptions::validate() const {
  if (!(max_position_std > 0)) throw InputError("flight: max_position_std must be > 0 m");
  if (!(land_after_hover_s > 0)) throw InputError("flight: land_after_hover_s must be > 0 s");
  if (box) box->validate();
}

SafetyVerdict Safety::check(double t, const Vec8& x, double position_std) {
  SafetyVerdict v;
  const bool finite = x.allFinite();
  v.lost = !finite || !(position_std <= o_.max_position_std);
  const bool hovering = hover_since_.has_value();  // since an earlier cycle
  if (v.lost) {
    ++hovers_;
    if (!hovering) {
      v.event = "hover: " + (finite ? "position std " + std::to_string(position_std) + " m above limit" : std::string("non-finite estimate"));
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
    v.end = "outside the box at (" + format_fixed(x(0), 2) + ", " + format_fixed(x(1), 2) + ", " + format_fixed(x(2), 2) + ") m: hover, land";
  }
  return v;
}

}  // namespace colibri::flight
