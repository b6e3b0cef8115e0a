// The paper's visual fix (section III-B): the orange four-blob mark found in a front-camera image,
// matched to its known points, its pose from cv::solvePnP (IPPE), and the vehicle's world position
// from it with the navdata attitude (docs/marker.md).
#pragma once

#include <array>
#include <optional>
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
  /// Largest difference between the heading the pose gives and the navdata yaw, rad: a pose off
  /// by more matched a wrong blob or took the wrong one of IPPE's two poses. 0: not checked (a yaw
  /// not known yet). docs/marker.md has the figures behind 0.22.
  double max_heading_error_rad = 0.22;
  /// Whether the runtime, while it has fixes, looks first in a window around where its estimate
  /// puts the mark (locate_mark's `window`; docs/runtime.md, "Vision").
  bool track = true;
  /// Largest factor between a blob's area and the area its sticker projects to from the pose: a
  /// pose made of the wrong four puts them at a range their sizes deny. 0: not checked.
  /// docs/runtime.md has the figures behind 2.
  double max_size_ratio = 2.0;
  /// m: a mark farther away gives no fix. Its stickers cover a few pixels there, and IPPE's pose
  /// is poor (the paper flies 0.5-3.5 m). 0: not checked.
  double max_range_m = 4.0;
  void validate() const;  ///< throws InputError naming the bad field
};

struct Blob {
  Vec2 centre_px = Vec2::Zero();  ///< area centroid, distorted image coordinates
  double area_px = 0.0;
  double fill = 0.0;        ///< area over its bounding box's (a disc: pi/4)
  double elongation = 1.0;  ///< the bounding box's long side over its short one
  bool at_edge = false;     ///< touches the image's border (it may be cut)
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
  double size_ratio = 0.0;                  ///< the largest factor between a blob's area and its sticker's from the pose
  Vec3 p_w_b = Vec3::Zero();                ///< m, world frame
  double yaw_from_mark = 0.0;               ///< rad, the body's heading from the pose alone
  std::optional<cv::Rect> window;           ///< px: the window the mark was found in (tracking)
  bool window_missed = false;               ///< a window was given, the mark not found in it: the whole frame searched
};

/// Finds the mark in a BGR image taken with attitude roll, pitch, yaw (rad, navdata at capture):
/// HSV threshold (hue wrap-around when hsv_low H > hsv_high H; colour_table.hpp), opening, connected components
/// (CCL_BBDT) and the area threshold. Four blobs are the candidates; of more, the 8 largest round
/// ones, any four of them alike in size (an orange thing is noise, where the paper refused the
/// image). Each four is matched to the points through the assignments that keep the mark's
/// cyclic order as a view from the front does (4 of 24; all 24 for a mark or blobs not convex)
/// with IPPE (two poses each), and
/// the pose of least reprojection error wins among those in front of the camera, facing it,
/// upright within attitude_tolerance of the navdata roll and pitch, and heading within
/// max_heading_error of the navdata yaw: correct for any roll and yaw at which the mark is seen,
/// with nothing assumed about the blobs' order in the image (docs/runtime.md, "Vision").
///
/// With a `window` (px; predict_window), the search reads only that part of the image, and blobs
/// cut by its sides are dropped; when it gives no fix there, the whole image is searched.
MarkObservation locate_mark(const cv::Mat& bgr, double roll, double pitch, double yaw, const CameraParams& cam,
                            const MarkerParams& mark, const VisionOptions& o = {},
                            const std::optional<cv::Rect>& window = std::nullopt);

/// Opens a mask in place with a morph_px x morph_px square (1: unchanged): the speckle removal of
/// every mask of the mark's colour, before its blobs are counted.
void remove_speckle(cv::Mat& mask, int morph_px);

/// locate_mark on a mask of the whole image made by the caller (CV_8U, 255 where the colour is the
/// mark's), the opening and all that follows as locate_mark does them: for a search over
/// thresholds (the colour calibration).
MarkObservation locate_mark_in_mask(const cv::Mat& mask, double roll, double pitch, double yaw, const CameraParams& cam,
                                    const MarkerParams& mark, const VisionOptions& o = {});

/// px: where the mark should be seen from the body at p_w_b (m, world frame) with attitude roll,
/// pitch, yaw (rad): the box of its projected points grown on each side by half its size and by
/// margin_px, within the image; nothing when a point is behind the camera or the box misses the
/// image.
std::optional<cv::Rect> predict_window(const CameraParams& cam, const MarkerParams& mark, const Vec3& p_w_b, double roll, double pitch,
                                       double yaw, double margin_px = 24.0);

/// Draws the blobs, each matched point's id, and the reprojected points (crosses) onto `bgr`.
void annotate(cv::Mat& bgr, const MarkObservation& obs);

}  // namespace colibri::vision
