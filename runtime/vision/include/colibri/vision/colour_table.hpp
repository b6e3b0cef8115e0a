// The mark's colour test for every 8-bit BGR colour at once (docs/marker.md, "Speed").
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "colibri/core/params.hpp"
#include "colibri/core/types.hpp"

namespace colibri::vision {

/// One byte per (B, G, R), 2^24 of them: 255 where OpenCV's HSV conversion (COLOR_BGR2HSV) puts
/// the colour inside the marker's range (with the hue wrap when hsv_low H > hsv_high H), 0
/// elsewhere. Built with those very OpenCV calls, so a lookup gives exactly their mask without
/// converting the frame. 16 MB, about 0.2 s to build.
class ColourTable {
 public:
  explicit ColourTable(const MarkerParams& mark);
  /// The mask of `roi` of a CV_8UC3 image: CV_8U, roi's size, 255 or 0.
  void mask(const cv::Mat& bgr, const cv::Rect& roi, cv::Mat& out) const;
  bool built_for(const MarkerParams& mark) const { return mark.hsv_low == lo_ && mark.hsv_high == hi_; }

 private:
  Vec3 lo_, hi_;
  std::vector<std::uint8_t> table_;  // index (B << 16) | (G << 8) | R
};

/// The table for mark's thresholds, built the first time they are asked for and kept for the
/// process (the last few sets of thresholds); safe to call from several threads.
std::shared_ptr<const ColourTable> colour_table(const MarkerParams& mark);

/// The mask OpenCV's own calls give: HSV conversion of the whole roi, then inRange (the reference
/// the table is built with and tested against).
void hsv_range_mask(const cv::Mat& bgr, const MarkerParams& mark, cv::Mat& out);
/// inRange of an HSV image between lo and hi, with the hue wrap when lo H > hi H.
void hsv_in_range(const cv::Mat& hsv, const Vec3& lo, const Vec3& hi, cv::Mat& out);

}  // namespace colibri::vision
