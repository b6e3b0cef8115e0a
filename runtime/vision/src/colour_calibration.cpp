// The colour thresholds from the user's images of the mark (colour_calibration.hpp).
#include "colibri/vision/colour_calibration.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include <opencv2/imgproc.hpp>

#include "colibri/core/error.hpp"
#include "colibri/vision/colour_table.hpp"
#include "colibri/vision/marker.hpp"

namespace colibri::vision {
namespace {

constexpr int kHueHalf = 10;      // the search's hue windows: +-10 around every 4th hue
constexpr int kHueStep = 4;
constexpr double kSearchS = 70;   // and saturation and value at least these
constexpr double kSearchV = 50;
constexpr double kMaxSearchRms = 1.0;  // px: the mark's shape, closely
// Margins beyond the stickers' quantiles, per unit of scale: hue, saturation, value.
constexpr double kMargin[3] = {3.0, 20.0, 25.0};

// No attitude or heading known: the camera about level (within 20 degrees, as a drone that
// hovers or a hand that holds it), no heading check; the blob sizes checked against the range.
VisionOptions loose() {
  VisionOptions o;
  o.attitude_tolerance_rad = 0.35;
  o.max_heading_error_rad = 0.0;
  return o;
}

double wrap_hue(double h) { return h < 0 ? h + 180 : h >= 180 ? h - 180 : h; }

struct Image {
  std::string name;
  cv::Mat hsv;
  std::optional<MarkObservation> obs;  // in the best window
  cv::Mat inner, background;           // the stickers' inner pixels; what is away from them
};

MarkerParams with_range(const MarkerParams& mark, const Vec3& lo, const Vec3& hi) {
  MarkerParams m = mark;
  m.hsv_low = lo;
  m.hsv_high = hi;
  return m;
}

// The search's window around hue c.
std::pair<Vec3, Vec3> window(int c) {
  return {Vec3(wrap_hue(c - kHueHalf), kSearchS, kSearchV), Vec3(wrap_hue(c + kHueHalf), 255, 255)};
}

// The four stickers' pixels in `mask`: the components under the matched blobs' centres.
cv::Mat stickers(const cv::Mat& mask, const MarkObservation& obs, int morph) {
  cv::Mat opened = mask.clone(), labels;
  remove_speckle(opened, morph);
  cv::connectedComponents(opened, labels, 8, CV_32S);
  cv::Mat out = cv::Mat::zeros(mask.size(), CV_8U);
  for (const int b : obs.blob_of_point) {
    const Vec2& c = obs.blobs[static_cast<std::size_t>(b)].centre_px;
    const int l = labels.at<int>(static_cast<int>(std::lround(c(1))), static_cast<int>(std::lround(c(0))));
    if (l > 0) out.setTo(255, labels == l);
  }
  return out;
}

double quantile(std::vector<double> v, double q) {
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// Of `where`'s pixels, the fraction inside lo..hi.
double fraction_in(const cv::Mat& hsv, const cv::Mat& where, const Vec3& lo, const Vec3& hi, cv::Mat* in = nullptr) {
  cv::Mat m;
  hsv_in_range(hsv, lo, hi, m);
  m &= where;
  const int n = cv::countNonZero(where);
  if (in) *in = m;
  return n > 0 ? cv::countNonZero(m) / static_cast<double>(n) : 0.0;
}

}  // namespace

ColourCalibration calibrate_colour(const std::vector<std::pair<std::string, cv::Mat>>& images, const CameraParams& cam,
                                   const MarkerParams& mark) {
  const VisionOptions o = loose();
  std::vector<Image> im;
  for (const auto& [name, bgr] : images) {
    if (bgr.type() != CV_8UC3) throw InputError(name + ": not a colour image");
    if (bgr.cols != cam.width || bgr.rows != cam.height)
      throw InputError(name + ": " + std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows) + " px, the camera's are " +
                       std::to_string(cam.width) + "x" + std::to_string(cam.height));
    Image x{name, {}, {}, {}, {}};
    cv::cvtColor(bgr, x.hsv, cv::COLOR_BGR2HSV);
    im.push_back(std::move(x));
  }
  // The hue window that finds the mark in the most images (the least summed error breaks ties),
  // and what it found in each: its mask and the mark's blobs.
  struct Found {
    cv::Mat mask;
    MarkObservation obs;
  };
  int best_c = -1, best_n = 0;
  double best_rms = 1e300;
  std::vector<std::optional<Found>> best_found(im.size());
  for (int c = 0; c < 180; c += kHueStep) {
    const auto [lo, hi] = window(c);
    const MarkerParams m = with_range(mark, lo, hi);
    int n = 0;
    double rms = 0.0;
    std::vector<std::optional<Found>> found(im.size());
    for (std::size_t i = 0; i < im.size(); ++i) {
      cv::Mat mask;
      hsv_in_range(im[i].hsv, lo, hi, mask);
      MarkObservation obs = locate_mark_in_mask(mask, 0.0, 0.0, 0.0, cam, m, o);
      if (obs.ok && obs.reprojection_rms_px < kMaxSearchRms) {
        ++n;
        rms += obs.reprojection_rms_px;
        found[i] = Found{std::move(mask), std::move(obs)};
      }
    }
    if (n > best_n || (n == best_n && n > 0 && rms < best_rms)) {
      best_c = c;
      best_n = n;
      best_rms = rms;
      best_found = std::move(found);
    }
  }
  if (best_n == 0) {
    std::string names;
    for (const Image& x : im) names += (names.empty() ? "" : ", ") + x.name;
    throw InputError("no image shows the mark's four blobs in one colour, at any hue (" + names + ")");
  }
  // The images are to show the mark: a colour found in fewer than half of them is the room's.
  if (2 * static_cast<std::size_t>(best_n) < im.size())
    throw InputError("the mark's four blobs were found in only " + std::to_string(best_n) + " of the " + std::to_string(im.size()) +
                     " images, at hue " + std::to_string(best_c) + ": give images with the whole mark in view");
  // The stickers' pixels in the best window, and the background away from them.
  std::vector<double> dh, s, v;
  for (std::size_t i = 0; i < im.size(); ++i) {
    if (!best_found[i]) continue;
    Image& x = im[i];
    auto& [mask, obs] = *best_found[i];
    const cv::Mat st = stickers(mask, obs, o.morphology_px);
    cv::erode(st, x.inner, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
    cv::Mat near;
    cv::dilate(st, near, cv::getStructuringElement(cv::MORPH_RECT, {15, 15}));
    x.background = ~near;
    x.obs = std::move(obs);
    for (int r = 0; r < x.inner.rows; ++r)
      for (int col = 0; col < x.inner.cols; ++col)
        if (x.inner.at<std::uint8_t>(r, col)) {
          const cv::Vec3b p = x.hsv.at<cv::Vec3b>(r, col);
          dh.push_back(std::fmod(p[0] - best_c + 270.0, 180.0) - 90.0);  // hue from the window's centre
          s.push_back(p[1]);
          v.push_back(p[2]);
        }
  }
  const double h_lo = best_c + quantile(dh, 0.005), h_hi = best_c + quantile(dh, 0.995);
  const double s_lo = quantile(s, 0.005), v_lo = quantile(v, 0.005);
  const auto range = [&](double k) {
    return std::pair<Vec3, Vec3>{Vec3(wrap_hue(std::floor(h_lo - k * kMargin[0])), std::max(0.0, std::floor(s_lo - k * kMargin[1])),
                                      std::max(0.0, std::floor(v_lo - k * kMargin[2]))),
                                 Vec3(wrap_hue(std::ceil(h_hi + k * kMargin[0])), 255, 255)};
  };
  const auto background = [&](double k) {
    const auto [lo, hi] = range(k);
    double in = 0.0, all = 0.0;
    for (const Image& x : im)
      if (x.obs) {
        const double n = cv::countNonZero(x.background);
        in += n * fraction_in(x.hsv, x.background, lo, hi);
        all += n;
      }
    return in / all;
  };
  // The widest margins (for light the images did not see) that take in no more than twice the
  // background the quantiles alone do, and at least a few pixels in a hundred thousand.
  const double bound = std::max(2.0 * background(0.0), 1e-5);
  double k = 0.0;
  for (const double kk : {0.5, 1.0, 1.5, 2.0})
    if (background(kk) <= bound) k = kk;
  ColourCalibration out;
  std::tie(out.hsv_low, out.hsv_high) = range(k);
  const MarkerParams fm = with_range(mark, out.hsv_low, out.hsv_high);
  double mark_in = 0.0, mark_all = 0.0, bg_in = 0.0, bg_all = 0.0;
  for (std::size_t i = 0; i < im.size(); ++i) {
    const Image& x = im[i];
    ColourImage r;
    r.name = x.name;
    if (!x.obs) {
      r.reason = "the mark's four blobs not found in one colour";
      out.images.push_back(r);
      continue;
    }
    // Found again with the thresholds chosen, through the runtime's own path.
    const MarkObservation again = locate_mark(images[i].second, 0.0, 0.0, 0.0, cam, fm, o);
    bool same = again.ok;
    for (std::size_t p = 0; same && p < 4; ++p)
      same = (again.blobs[static_cast<std::size_t>(again.blob_of_point[p])].centre_px -
              x.obs->blobs[static_cast<std::size_t>(x.obs->blob_of_point[p])].centre_px).norm() < 1.0;
    r.found = same;
    if (!same) r.reason = again.ok ? "found elsewhere with the thresholds chosen" : "not found with the thresholds chosen: " + again.reason;
    r.mark_px = static_cast<std::size_t>(cv::countNonZero(x.inner));
    r.mark_in_range = fraction_in(x.hsv, x.inner, out.hsv_low, out.hsv_high);
    cv::Mat bg;
    r.background_in_range = fraction_in(x.hsv, x.background, out.hsv_low, out.hsv_high, &bg);
    cv::Mat stats, centroids, labels;
    remove_speckle(bg, o.morphology_px);
    const int n = cv::connectedComponentsWithStats(bg, labels, stats, centroids, 8, CV_32S);
    for (int l = 1; l < n; ++l) r.background_blobs += stats.at<int>(l, cv::CC_STAT_AREA) >= mark.min_blob_area ? 1 : 0;
    mark_in += r.mark_in_range * static_cast<double>(r.mark_px);
    mark_all += static_cast<double>(r.mark_px);
    const double nb = cv::countNonZero(x.background);
    bg_in += r.background_in_range * nb;
    bg_all += nb;
    out.images.push_back(r);
  }
  out.mark_in_range = mark_in / mark_all;
  out.background_in_range = bg_in / bg_all;
  return out;
}

}  // namespace colibri::vision
