// The camera as a flight shows it: each image the vision looked at, with what it found there.
#pragma once

#include <opencv2/core.hpp>

#include "colibri/vision/marker.hpp"

namespace colibri::vision {

/// Called from the thread that looked at the image (the loop's or the vision's); must return
/// without waiting. The image is borrowed for the call only.
class ImageWatcher {
 public:
  virtual ~ImageWatcher() = default;
  /// obs: nullptr for an image nothing looked at (the emulator's camera).
  virtual void image(double t_capture, const cv::Mat& bgr, const MarkObservation* obs) = 0;
};

}  // namespace colibri::vision
