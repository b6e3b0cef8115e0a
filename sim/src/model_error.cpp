// Model error applied to the plants (model_error.hpp).
#include "colibri/sim/model_error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "colibri/sim/random.hpp"

namespace colibri::sim {

std::string ModelError::describe() const {
  if (nominal()) return "nominal";
  std::string s = "K x";
  char buf[32];
  for (int i = 0; i < 8; ++i) {
    std::snprintf(buf, sizeof buf, i ? " %.2f" : "%.2f", k_factor(i));
    s += buf;
  }
  std::snprintf(buf, sizeof buf, ", delays %+.3f s", delay_s);
  return s + buf;
}

ModelParams with_model_error(const ModelParams& m, const ModelError& e) {
  ModelParams out = m;
  out.K = m.K.cwiseProduct(e.k_factor);
  out.delay_s = (m.delay_s.array() + e.delay_s).cwiseMax(0.0).matrix();
  return out;
}

ArdronePlantParams with_model_error(const ArdronePlantParams& a, const ModelError& e) {
  ArdronePlantParams out = a;
  const Vec8& f = e.k_factor;
  // a_x = g tan(theta): K1 scales with tan of the pitch limit, K3 with tan of the roll limit.
  const double roll_max = a.euler_angle_max * a.lateral_tilt_ratio;
  out.euler_angle_max = std::atan(f(0) * std::tan(a.euler_angle_max));
  out.lateral_tilt_ratio = std::atan(f(2) * std::tan(roll_max)) / out.euler_angle_max;
  // Drag: K2 along x_b; y_b's is lateral_drag_ratio times it (K4).
  out.drag_linear = a.drag_linear * f(1);
  out.drag_quadratic = a.drag_quadratic * f(1);
  out.lateral_drag_ratio = a.lateral_drag_ratio * f(3) / f(1);
  // zddot = (u vz_max - zdot) / tau: K6 = 1 / tau, K5 = vz_max / tau; the same for yaw (K7, K8).
  out.vz_time_constant = a.vz_time_constant / f(5);
  out.control_vz_max = a.control_vz_max * f(4) / f(5);
  out.yaw_rate_time_constant = a.yaw_rate_time_constant / f(7);
  out.control_yaw = a.control_yaw * f(6) / f(7);
  out.command_delay = std::max(0.0, a.command_delay + e.delay_s);
  return out;
}

Vec8 model_error_span(const ModelParams& m, double rel) {
  Vec8 span = Vec8::Constant(rel);
  if (m.sigma_K)
    for (int i = 0; i < 8; ++i) span(i) = std::max(rel, 3.0 * (*m.sigma_K)(i) / m.K(i));
  return span.cwiseMin(kModelErrorSpanMax);
}

ModelError model_error_corner(const Vec8& span, double delay_s, unsigned c) {
  ModelError e;
  for (int i = 0; i < 8; ++i) e.k_factor(i) = (c >> i) & 1u ? 1.0 + span(i) : 1.0 - span(i);
  e.delay_s = (c >> 8) & 1u ? delay_s : -delay_s;
  return e;
}

ModelError model_error_draw(const Vec8& span, double delay_s, std::uint64_t seed) {
  // Its own stream, apart from the flight's noise of the same seed.
  Rng rng(seed ^ 0x6d6f64656c657272ull);
  return model_error_corner(span, delay_s, static_cast<unsigned>(rng.bits() & 0x1ffu));
}

}  // namespace colibri::sim
