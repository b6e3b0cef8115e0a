// The marker section's colour thresholds from the user's own images of the mark, against their
// room (docs/marker.md, "Calibrating the colour").
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "colibri/core/params.hpp"
#include "colibri/core/types.hpp"

namespace colibri::vision {

/// What one image gave.
struct ColourImage {
  std::string name;
  bool found = false;          ///< the mark's four blobs were found (in the search, and again with the thresholds chosen)
  std::string reason;          ///< why not, when !found
  std::size_t mark_px = 0;     ///< the stickers' inner pixels
  double mark_in_range = 0.0;  ///< of those, the fraction inside the thresholds chosen
  double background_in_range = 0.0;  ///< of the rest of the image (away from the stickers), the fraction inside
  int background_blobs = 0;    ///< blobs of the background inside the thresholds, min_blob_area or larger
};

struct ColourCalibration {
  Vec3 hsv_low = Vec3::Zero();   ///< OpenCV HSV; a low H above the high H wraps around red
  Vec3 hsv_high = Vec3::Zero();
  std::vector<ColourImage> images;
  double mark_in_range = 0.0;        ///< over every image where the mark was found
  double background_in_range = 0.0;  ///< the same for the background
};

/// Finds the mark in each (name, image) pair without knowing its colour: hue windows of 20 (in
/// OpenCV's 0..180) around every fourth hue, the mark's shape, its blobs' sizes and its pose
/// deciding (the camera within 20 degrees of level, no heading known). The window that finds it in the most images gives the stickers' pixels; the
/// thresholds are their 0.5 % and 99.5 % quantiles widened by margins, the margins as wide as the
/// background allows (no more than twice the background the quantiles alone take in). Throws
/// InputError naming every image when the mark is found in none, when it is found in fewer than
/// half of them (a colour of the room's, then), and when an image's size is not the camera's.
ColourCalibration calibrate_colour(const std::vector<std::pair<std::string, cv::Mat>>& images, const CameraParams& cam,
                                   const MarkerParams& mark);

}  // namespace colibri::vision
