// The live view's intake (feed.hpp).
#include "colibri/view/feed.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>

namespace colibri::view {

namespace {

template <std::size_t N>
void copy_text(std::array<char, N>& to, std::string_view from) {
  const std::size_t n = std::min(from.size(), N - 1);
  std::memcpy(to.data(), from.data(), n);
  to[n] = '\0';
}

}  // namespace

double steady_now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Feed::Feed(std::size_t capacity) : ring_(std::max<std::size_t>(capacity, 2)) {}

void Feed::push(const Sample& s) {
  const std::uint64_t head = head_.load(std::memory_order_relaxed);
  if (head - tail_.load(std::memory_order_acquire) >= ring_.size()) {
    dropped_rows_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  ring_[head % ring_.size()] = s;
  head_.store(head + 1, std::memory_order_release);
}

void Feed::row(const LogRow& r) {
  Sample s;
  s.t = r.t;
  s.wall_s = steady_now_s();
  s.nav = r.has_nav;
  s.has_u = r.has_u;
  s.u = r.u;
  s.navdata = r.nav;
  s.has_vis = r.has_vis;
  s.vis = r.vis;
  s.has_est = r.has_est;
  s.est = r.est.head<4>();
  s.has_ref = r.has_ref;
  s.ref = r.ref;
  s.has_gt = r.has_gt;
  s.gt = r.gt.head<4>();
  s.has_link = r.has_link;
  s.seq = r.seq;
  if (status_ && status_->t == r.t) {
    s.has_status = true;
    s.status = *status_;
  }
  status_.reset();
  copy_text(s.state, r.state);
  copy_text(s.event, r.event);
  push(s);
}

void Feed::event(double t, std::string_view text) {
  Sample s;
  s.t = t;
  s.wall_s = steady_now_s();
  s.nav = false;
  copy_text(s.event, text);
  push(s);
}

void Feed::status(const CycleStatus& s) { status_ = s; }

void Feed::image(double t_capture, const cv::Mat& bgr, const vision::MarkObservation* obs) {
  std::unique_lock lk(frame_mutex_, std::try_to_lock);
  if (!lk.owns_lock() || frame_full_) {
    dropped_frames_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  frame_.t_capture = t_capture;
  frame_.wall_s = steady_now_s();
  bgr.copyTo(frame_.bgr);  // into the slot's own buffer: no allocation after the first
  frame_.looked = obs != nullptr;
  frame_.obs = obs ? *obs : vision::MarkObservation{};
  frame_full_ = true;
}

void Feed::drain(std::vector<Sample>& out) {
  const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
  const std::uint64_t head = head_.load(std::memory_order_acquire);
  for (std::uint64_t i = tail; i < head; ++i) out.push_back(ring_[i % ring_.size()]);
  tail_.store(head, std::memory_order_release);
}

std::optional<Frame> Feed::take_frame() {
  std::lock_guard lk(frame_mutex_);
  if (!frame_full_) return std::nullopt;
  Frame f;
  f.t_capture = frame_.t_capture;
  f.wall_s = frame_.wall_s;
  f.bgr = frame_.bgr.clone();
  f.looked = frame_.looked;
  f.obs = std::move(frame_.obs);
  frame_full_ = false;
  return f;
}

}  // namespace colibri::view
