// A drone that is not exactly the model: each of K1..K8 off by a factor and every input delay by an
// offset, applied to the plant the simulator flies while the runtime keeps the model it was given
// (gain tuning's model-error draws, `colibri tune robustness`; docs/tuning.md).
#pragma once

#include <cstdint>
#include <string>

#include "colibri/core/params.hpp"
#include "colibri/sim/params.hpp"

namespace colibri::sim {

struct ModelError {
  Vec8 k_factor = Vec8::Ones();  ///< the flown drone's K_i over the model's
  double delay_s = 0.0;          ///< s, added to every channel's input delay
  bool nominal() const { return k_factor == Vec8::Ones() && delay_s == 0.0; }
  /// "K x1.20 0.80 ... 1.20, delays +0.050 s" (or "nominal").
  std::string describe() const;
};

/// The `linear` plant's model under e: each K scaled, each delay shifted (not below 0).
ModelParams with_model_error(const ModelParams& m, const ModelError& e);

/// The `ardrone` plant under e, its firmware loops rescaled so that each constant of model (2) it
/// shows moves by its factor: the tilt limits' tangents (K1, K3: thrust tilted), the drag (K2; K4
/// through the lateral ratio), the vertical-speed and yaw-rate loops' time constants (K6, K8) and
/// their full-scale rates (K5 / K6, K7 / K8). The delay is the command's, shared by every channel.
ArdronePlantParams with_model_error(const ArdronePlantParams& a, const ModelError& e);

/// The largest relative error of each K a draw spans: `rel`, or three of the identified one-sigma
/// (model.sigma) where that is larger; at most kModelErrorSpanMax (a K stays positive).
inline constexpr double kModelErrorSpanMax = 0.9;
Vec8 model_error_span(const ModelParams& m, double rel);

/// Corner c (0 .. 511) of the box K_i (1 +- span_i), delay +- delay_s: bit i of c raises K_{i+1},
/// bit 8 delays; the others lower and advance.
ModelError model_error_corner(const Vec8& span, double delay_s, unsigned c);

/// A corner drawn from `seed` (each bit a fair coin): what gain tuning flies for a seed.
ModelError model_error_draw(const Vec8& span, double delay_s, std::uint64_t seed);

}  // namespace colibri::sim
