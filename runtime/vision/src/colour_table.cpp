// The mark's colour test as a lookup table (colour_table.hpp).
#include "colibri/vision/colour_table.hpp"

#include <algorithm>
#include <mutex>

#include <opencv2/imgproc.hpp>

namespace colibri::vision {

void hsv_range_mask(const cv::Mat& bgr, const MarkerParams& mark, cv::Mat& out) {
  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  hsv_in_range(hsv, mark.hsv_low, mark.hsv_high, out);
}

void hsv_in_range(const cv::Mat& hsv, const Vec3& lo, const Vec3& hi, cv::Mat& out) {
  if (lo(0) <= hi(0)) {
    cv::inRange(hsv, cv::Scalar(lo(0), lo(1), lo(2)), cv::Scalar(hi(0), hi(1), hi(2)), out);
  } else {
    // Hue wraps (red-orange straddles H = 0): [lo, 180) or [0, hi].
    cv::Mat a, b;
    cv::inRange(hsv, cv::Scalar(lo(0), lo(1), lo(2)), cv::Scalar(180, hi(1), hi(2)), a);
    cv::inRange(hsv, cv::Scalar(0, lo(1), lo(2)), cv::Scalar(hi(0), hi(1), hi(2)), b);
    cv::bitwise_or(a, b, out);
  }
}

ColourTable::ColourTable(const MarkerParams& mark) : lo_(mark.hsv_low), hi_(mark.hsv_high), table_(std::size_t{1} << 24) {
  // One blue level at a time: a 256 x 256 image of every green (rows) and red (columns).
  cv::Mat plane(256, 256, CV_8UC3), m;
  for (int b = 0; b < 256; ++b) {
    for (int g = 0; g < 256; ++g) {
      auto* p = plane.ptr<std::uint8_t>(g);
      for (int r = 0; r < 256; ++r, p += 3) {
        p[0] = static_cast<std::uint8_t>(b);
        p[1] = static_cast<std::uint8_t>(g);
        p[2] = static_cast<std::uint8_t>(r);
      }
    }
    hsv_range_mask(plane, mark, m);
    std::copy(m.ptr<std::uint8_t>(0), m.ptr<std::uint8_t>(0) + 65536, table_.begin() + (static_cast<std::ptrdiff_t>(b) << 16));
  }
}

void ColourTable::mask(const cv::Mat& bgr, const cv::Rect& roi, cv::Mat& out) const {
  CV_Assert(bgr.type() == CV_8UC3 && (roi & cv::Rect(0, 0, bgr.cols, bgr.rows)) == roi);
  out.create(roi.height, roi.width, CV_8U);
  const std::uint8_t* t = table_.data();
  for (int y = 0; y < roi.height; ++y) {
    const std::uint8_t* p = bgr.ptr<std::uint8_t>(roi.y + y) + 3 * roi.x;
    std::uint8_t* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < roi.width; ++x, p += 3)
      o[x] = t[(static_cast<std::uint32_t>(p[0]) << 16) | (static_cast<std::uint32_t>(p[1]) << 8) | p[2]];
  }
}

std::shared_ptr<const ColourTable> colour_table(const MarkerParams& mark) {
  // A flight has one set of thresholds; a calibration or a test tries a few.
  constexpr std::size_t kKept = 3;
  static std::mutex m;
  static std::vector<std::shared_ptr<const ColourTable>> kept;
  std::lock_guard lk(m);
  for (const auto& t : kept)
    if (t->built_for(mark)) return t;
  auto t = std::make_shared<const ColourTable>(mark);
  if (kept.size() == kKept) kept.erase(kept.begin());
  kept.push_back(t);
  return t;
}

}  // namespace colibri::vision
