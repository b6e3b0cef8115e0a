// The camera as the live view shows it: what the vision found drawn on the image.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "colibri/view/feed.hpp"

namespace colibri::view {

/// A copy of f's image with the tracking window (cyan), every blob (yellow), the four matched to the
/// mark's points (green, numbered), the points reprojected from the pose (red) and the fix or the
/// reason there was none (text).
cv::Mat draw_observation(const Frame& f);

/// JPEG, quality 80, with OpenCV's codec.
std::string encode_jpeg(const cv::Mat& bgr);

}  // namespace colibri::view
