// The camera's overlay (overlay.hpp).
#include "colibri/view/overlay.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace colibri::view {

namespace {

const cv::Scalar kCyan(255, 255, 0), kYellow(0, 230, 255), kGreen(60, 220, 60), kRed(40, 40, 255), kWhite(255, 255, 255);

cv::Point px(const Vec2& p) { return {static_cast<int>(std::lround(p(0))), static_cast<int>(std::lround(p(1)))}; }

// Text with a dark edge, legible on any background.
void label(cv::Mat& img, const std::string& s, cv::Point at, const cv::Scalar& colour) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv::LINE_AA);
}

}  // namespace

cv::Mat draw_observation(const Frame& f) {
  cv::Mat img = f.bgr.clone();
  if (!f.looked || img.empty()) return img;
  const vision::MarkObservation& o = f.obs;
  if (o.window) cv::rectangle(img, *o.window, kCyan, 1);
  for (const vision::Blob& b : o.blobs) {
    const int r = std::max(3, static_cast<int>(std::sqrt(b.area_px / std::numbers::pi)));
    cv::circle(img, px(b.centre_px), r, kYellow, 1, cv::LINE_AA);
  }
  char text[160];
  if (o.ok) {
    for (std::size_t k = 0; k < 4; ++k) {
      const int bi = o.blob_of_point[k];
      if (bi < 0 || static_cast<std::size_t>(bi) >= o.blobs.size()) continue;
      const vision::Blob& b = o.blobs[static_cast<std::size_t>(bi)];
      const int r = std::max(3, static_cast<int>(std::sqrt(b.area_px / std::numbers::pi))) + 4;
      cv::circle(img, px(b.centre_px), r, kGreen, 2, cv::LINE_AA);
      label(img, std::to_string(k + 1), px(b.centre_px) + cv::Point(r + 2, -r), kGreen);
      cv::drawMarker(img, px(o.reprojected_px[k]), kRed, cv::MARKER_CROSS, 10, 1);
    }
    std::snprintf(text, sizeof(text), "fix x %.2f y %.2f z %.2f m, %.1f px", o.p_w_b(0), o.p_w_b(1), o.p_w_b(2), o.reprojection_rms_px);
    label(img, text, {8, img.rows - 10}, kGreen);
  } else {
    std::snprintf(text, sizeof(text), "no fix: %.70s", o.reason.c_str());
    label(img, text, {8, img.rows - 10}, kRed);
  }
  std::snprintf(text, sizeof(text), "t %.2f s", f.t_capture);
  label(img, text, {8, 18}, kWhite);
  return img;
}

std::string encode_jpeg(const cv::Mat& bgr) {
  std::vector<unsigned char> buf;
  cv::imencode(".jpg", bgr, buf, {cv::IMWRITE_JPEG_QUALITY, 80});
  return std::string(buf.begin(), buf.end());
}

}  // namespace colibri::view
