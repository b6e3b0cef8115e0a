// The simulated front camera: renders the orange four-blob mark into real BGR images, and a
// geometric fix model that skips rendering (for fast closed-loop runs; docs/simulator.md).
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include <opencv2/core.hpp>

#include "colibri/core/camera_geometry.hpp"
#include "colibri/core/params.hpp"
#include "colibri/sim/params.hpp"
#include "colibri/sim/random.hpp"

namespace colibri::sim {

/// The camera's pinhole matrix K and its plumb_bob coefficients, as OpenCV takes them.
cv::Mat camera_matrix(const CameraParams& c);
cv::Mat dist_coeffs(const CameraParams& c);

/// What the camera can see of the mark from a pose, without rendering.
struct MarkVisibility {
  std::array<bool, 4> seen{};           ///< blob i is in the image, in front, in range, unoccluded
  std::array<Vec2, 4> centre_px{};      ///< projected blob centres (valid where seen)
  int count = 0;
};

MarkVisibility mark_visibility(const CameraParams& cam, const MarkerParams& mark, const CameraSimParams& sim,
                               const CameraPose& pose);

/// A rendered image and where the blobs are in it.
struct RenderedFrame {
  double t_capture = 0.0;  ///< s
  cv::Mat bgr;             ///< width x height, CV_8UC3
  MarkVisibility visibility;
};

class MarkRenderer {
 public:
  MarkRenderer(const CameraParams& cam, const MarkerParams& mark, const CameraSimParams& sim, std::uint64_t seed);
  /// Renders what the camera sees from the vehicle state `truth` at time t (s).
  RenderedFrame render(double t, const TruthState& truth);
  /// The same into a caller's image (no allocation once `out` has the right size).
  MarkVisibility render_into(const TruthState& truth, cv::Mat& out);
  /// The wall behind the mark from now on: a real room's image (BGR, the camera's size), onto
  /// which the mark is then drawn. Throws InputError on another size or type.
  void set_wall(const cv::Mat& bgr);
  /// The stickers' colour (BGR, at a gain of 1) from now on: another user's stickers, another light.
  void set_sticker_colour(const cv::Scalar& bgr) { sticker_bgr_ = bgr; }

 private:
  CameraParams cam_;
  MarkerParams mark_;
  CameraSimParams sim_;
  Rng rng_;
  cv::Mat background_;               // the wall: a smooth, non-uniform texture
  cv::Scalar sticker_bgr_{0.0, 110.0, 255.0};  // orange
  cv::Mat noise_pos_, noise_neg_;    // a bank of sensor noise, 2W x 2H, cut at random offsets
  std::array<Vec3, 4> points_w_;
  Mat3 r_w_m_;
};

/// The geometric fix model: when all four blobs are seen, the world position of the vehicle plus
/// white noise of fix_noise (m) per axis; otherwise nothing.
class GeometricFixModel {
 public:
  GeometricFixModel(const CameraParams& cam, const MarkerParams& mark, const CameraSimParams& sim, Rng rng);
  std::optional<VisualFix> capture(double t, const TruthState& truth);

 private:
  CameraParams cam_;
  MarkerParams mark_;
  CameraSimParams sim_;
  Rng rng_;
};

}  // namespace colibri::sim
