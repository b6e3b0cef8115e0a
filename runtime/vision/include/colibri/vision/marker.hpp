// The paper's visual fix (section III-B): the orange four-blob mark found in a front-camera image,
// matched to its known points, its pose from cv::solvePnP (IPPE), and the vehicle's world position
// from it with the navdata attitude (docs/marker.md).
#pragma once

#include <array>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "colibri/core/params.hpp"
#include "colibri/core/types.hpp"

namespace colibri::vision {

struct VisionOptions {
  int morphology_px = 3;                 ///< side of the square opening that removes speckle, px (odd, >= 1)
  double max_reprojection_px = 3.0;      ///< RMS reprojection error above which a pose is refused, px
  /// Largest angle between "up" from the pose (the mark is vertical) and from the navdata roll and
  /// pitch, rad: rejects assignments of blobs to points that fit the image only when tilted.
  double attitude_tolerance_rad = 0.26;
  void validate() const;  ///< throws InputError naming the bad field
};

struct Blob {
  Vec2 centre_px = Vec2::Zero();  ///< area centroid, distorted image coordinates
  double area_px = 0.0;
};

/// What one image says. When ok, p_w_b is the body's position (world frame, m): x_w, y_w feed the
/// filter; z and the mark's heading are diagnostics.
struct MarkObservation {
  bool ok = false;
  std::string reason;                       ///< why not, when !ok
  std::vector<Blob> blobs;                  ///< orange blobs at least min_blob_area px large
  std::array<int, 4> blob_of_point{-1, -1, -1, -1};  ///< blob index matched to each mark point
  std::array<Vec2, 4> reprojected_px{};     ///< the mark's points projected from the pose
  double reprojection_rms_px = 0.0;
  Vec3 p_w_b = Vec3::Zero();                ///< m, world frame
  double yaw_from_mark = 0.0;               ///< rad, the body's heading from the pose alone
};

/// Finds the mark in a BGR image taken with attitude roll, pitch, yaw (rad, navdata at capture):
/// HSV threshold (hue wrap-around when hsv_low H > hsv_high H), opening, connected components
/// (CCL_BBDT), the area threshold, and the paper's rule: exactly four blobs, else no fix. The
/// blobs are matched to the points by trying all 24 assignments with IPPE (two poses each) and
/// keeping the one of least reprojection error among those in front of the camera, facing it, and
/// upright within attitude_tolerance of the navdata roll and pitch: correct for any roll and yaw
/// at which the mark is seen, with nothing assumed about the blobs' order in the image.
MarkObservation locate_mark(const cv::Mat& bgr, double roll, double pitch, double yaw, const CameraParams& cam,
                            const MarkerParams& mark, const VisionOptions& o = {});

/// Draws the blobs, each matched point's id, and the reprojected points (crosses) onto `bgr`.
void annotate(cv::Mat& bgr, const MarkObservation& obs);

}  // namespace colibri::vision
