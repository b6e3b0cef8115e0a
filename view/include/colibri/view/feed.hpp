// The live view's intake (docs/view.md): what the flying thread hands over, held in fixed-size
// slots that it fills without waiting and the view's thread empties.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "colibri/core/watch.hpp"
#include "colibri/vision/watch.hpp"

namespace colibri::view {

/// One row as the view keeps it: the log row's figures, the cycle's margins, no allocation.
struct Sample {
  double t = 0.0;       ///< s, the row's time (the log's clock)
  double wall_s = 0.0;  ///< s, steady clock when the flying thread handed it over
  bool nav = true;      ///< false: an event row (t and event only)
  bool has_u = false, has_vis = false, has_est = false, has_ref = false, has_gt = false, has_link = false;
  Vec4 u = Vec4::Zero();
  NavSample navdata;
  VisualFix vis;
  Vec4 est = Vec4::Zero(), ref = Vec4::Zero(), gt = Vec4::Zero();  ///< [x, y, z, yaw], world frame
  std::uint32_t seq = 0;
  bool has_status = false;  ///< a cycle of the flight loop (not a take-off or landing row)
  CycleStatus status;
  std::array<char, 16> state{};   ///< the drone's state, NUL-terminated
  std::array<char, 200> event{};  ///< the row's event, cut to fit, NUL-terminated
};

/// An image and what the vision found in it.
struct Frame {
  double t_capture = 0.0;
  double wall_s = 0.0;
  cv::Mat bgr;
  bool looked = false;  ///< the vision looked at it (obs holds what it found)
  vision::MarkObservation obs;
};

/// Rows go through a single-producer, single-consumer ring of `capacity` slots: the flying thread
/// writes, the view's thread reads, and neither waits for the other (no Debian library offers
/// one without Boost, which colibri does not use). A full ring drops the row and counts it.
/// Images go through one slot, filled only when the view has taken the last one.
class Feed final : public FlightWatcher, public vision::ImageWatcher {
 public:
  explicit Feed(std::size_t capacity = 8192);
  void row(const LogRow& r) override;
  void event(double t, std::string_view text) override;
  void status(const CycleStatus& s) override;
  void image(double t_capture, const cv::Mat& bgr, const vision::MarkObservation* obs) override;

  /// The view's side: appends the rows that came since the last call.
  void drain(std::vector<Sample>& out);
  /// The image waiting, if any (the slot is then free again).
  std::optional<Frame> take_frame();
  std::uint64_t dropped_rows() const { return dropped_rows_.load(std::memory_order_relaxed); }
  std::uint64_t dropped_frames() const { return dropped_frames_.load(std::memory_order_relaxed); }

 private:
  void push(const Sample& s);
  std::vector<Sample> ring_;
  std::atomic<std::uint64_t> head_{0}, tail_{0};  // written by the producer, by the consumer
  std::atomic<std::uint64_t> dropped_rows_{0}, dropped_frames_{0};
  std::optional<CycleStatus> status_;  // producer's: the next row's margins
  std::mutex frame_mutex_;             // try_lock only on the producer's side
  Frame frame_;
  bool frame_full_ = false;
};

/// s on the steady clock: the time base of Sample::wall_s and Frame::wall_s.
double steady_now_s();

}  // namespace colibri::view
