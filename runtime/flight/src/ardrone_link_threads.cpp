// The AR.Drone link's threads (ardrone_link.hpp): the navdata receiver, the video receiver and
// decoder, and the AT keep-alive.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "colibri/ardrone/at_commands.hpp"
#include "colibri/ardrone/navdata.hpp"
#include "colibri/ardrone/pave.hpp"
#include "colibri/ardrone/socket.hpp"
#include "colibri/ardrone/video_decoder.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/flight/ardrone_link.hpp"

namespace colibri::flight {

using namespace colibri::ardrone;

void ArdroneLink::navdata_loop() {
  if (!request_realtime()) realtime_ = false;
  NavdataStream stream;
  DroneClock clock;
  ClockOffset offset;
  while (!quit_) {
    Endpoint from;
    auto d = nav_sock_->receive(0.05, &from);
    if (!d) continue;
    const double arrival = now();
    if (!(from == drone_nav_)) {
      std::lock_guard lk(mutex_);
      ++stats_.foreign_navdata;
      last_foreign_ = from.str();
      // Told at once, then at most once a second: a flood must not flood the log.
      if (arrival - foreign_told_t_ >= 1.0) {
        add_event(pending_event_, "navdata from " + from.str() + " ignored: not the drone (" +
                                      std::to_string(stats_.foreign_navdata - foreign_told_) + " since the last word)");
        foreign_told_ = stats_.foreign_navdata;
        foreign_told_t_ = arrival;
      }
      continue;
    }
    const std::optional<NavdataPacket> p = stream.accept(*d);
    std::lock_guard lk(mutex_);
    const NavdataStreamStats& ns = stream.stats();
    stats_.navdata_rejected = ns.rejected;
    stats_.lost = ns.sequence.lost;
    stats_.late = ns.sequence.late;
    stats_.duplicates = ns.sequence.duplicates;
    stats_.off_run = ns.sequence.off_run;
    if (ns.sequence.resyncs > stats_.resyncs && p) {
      // A new run (the drone rebooted): its clock starts again too, and is mapped afresh.
      add_event(pending_event_, "navdata resynchronised: a new run of sequence numbers from " + std::to_string(p->sequence));
      clock = DroneClock{};
      offset = ClockOffset{};
      if (!o_.lockstep) clock_offset_ = 1e300;
    }
    stats_.resyncs = ns.sequence.resyncs;
    if (!p) continue;
    ++stats_.navdata;
    // Drone time to link time: the offset of the least-delayed packet, following the clocks' drift.
    double t = arrival;
    if (p->drone_time_s) {
      const double drone = clock.unwrap(*p->drone_time_s);
      if (!o_.lockstep) clock_offset_ = offset.update(arrival, drone);
      // Microseconds, the drone clock's resolution: no float noise in the log's times.
      t = std::round((drone + clock_offset_) * 1e6) / 1e6;
    }
    if (have_nav_ && !(t > last_nav_.t)) t = last_nav_.t + 1e-6;
    if (!(t > event_floor_)) t = event_floor_ + 1e-6;  // late after a silence: after its event
    Nav n{arrival, t, to_nav_sample(*p->demo, t), p->state, p->demo->battery_percent, p->sequence, p->demo->num_frames,
          drone_state_name(p->state, p->demo->control_state)};
    last_nav_ = n;
    have_nav_ = true;
    nav_q_.push_back(n);
    for (; nav_q_.size() > kNavQueueBound; ++stats_.navdata_overflow) nav_q_.pop_front();  // nobody reading: keep 2 s
    nav_peak_ = std::max(nav_peak_, nav_q_.size());
    cv_.notify_all();
  }
}

void ArdroneLink::video_loop(std::optional<TcpStream> s) {
  lower_priority();  // decoding must not delay a control cycle on a busy machine
  const double deadline = now() + o_.connect_timeout_s;
  while (!quit_ && !s && now() < deadline) {
    try {
      s.emplace(TcpStream::connect(o_.host, o_.port_base + 1, 0.5));
    } catch (const std::runtime_error&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  if (!s) return;  // no video: the flight goes on without fixes, and the safety sees it
  {
    std::lock_guard lk(mutex_);
    video_connected_ = true;
  }
  PaveParser parser;
  H264Decoder decoder;
  while (!quit_) {
    auto b = s->receive(1 << 16, 0.05);
    if (!b) return;  // the drone closed the stream
    if (b->empty()) continue;
    parser.feed(*b);
    while (auto f = parser.next()) {
      const double arrival = now();
      auto img = decoder.decode(*f, arrival);
      std::lock_guard lk(mutex_);
      stats_.video_errors = decoder.errors();
      video_frame_ = f->frame_number;
      cv_.notify_all();  // lockstep: a packet may be waiting for this frame, decoded or not
      if (!img || clock_offset_ > 1e299) continue;
      ++stats_.images;
      image_q_.push_back({1e-3 * static_cast<double>(img->timestamp_ms) + clock_offset_, std::move(img->bgr)});
      // Late images are worth less than the newest; in lockstep each is handed on before the
      // packet that announces it, so none waits long.
      while (image_q_.size() > image_bound()) image_q_.pop_front();
      image_peak_ = std::max(image_peak_, image_q_.size());
    }
  }
}

void ArdroneLink::keepalive_loop() {
  while (!quit_) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::lock_guard lk(at_mutex_);
    const double t = now();
    // A control loop that has stopped sending: hover at once, land when it lasts.
    const double stalled = cycle_t_ ? t - *cycle_t_ : 0.0;
    std::string said;
    if (stalled > o_.stall_hover_s && !stall_hover_) {
      stall_hover_ = true;
      said = "control loop stalled: hover";
      send_pcmd_locked(t);
    }
    if (stalled > o_.stall_land_s && !stall_land_) {
      stall_land_ = true;
      said = "control loop stalled for " + format_double(o_.stall_land_s) + " s: land";
      send_pcmd_locked(t);
    }
    if (!said.empty()) {
      std::lock_guard l2(mutex_);
      if (stall_hover_ && !stall_land_) ++stats_.stall_hovers;
      add_event(pending_event_, said);
    }
    if (t - last_sent_ >= kCommandPeriod) send_pcmd_locked(t);
  }
}

}  // namespace colibri::flight
