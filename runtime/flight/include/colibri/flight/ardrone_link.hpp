// The AR.Drone 2.0 behind the Link interface, over its Wi-Fi protocol (or the emulator on
// loopback): the navdata handshake, AT commands at 30 Hz or more, the video stream decoded on its
// own thread, the link's clock mapped onto the drone's, and the link-level failsafes
// (docs/real-drone.md).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "colibri/ardrone/socket.hpp"
#include "colibri/flight/latency.hpp"
#include "colibri/flight/runtime.hpp"
#include "colibri/flight/scheduling.hpp"

namespace colibri::ardrone {
class AtEncoder;
}  // namespace colibri::ardrone

namespace colibri::flight {

/// s: the drone wants a command at least this often (the keep-alive and the take-off repeat at it).
inline constexpr double kCommandPeriod = 0.03;

struct ArdroneLinkOptions {
  std::string host = "192.168.1.1";
  int port_base = 5554;            ///< navdata on it, video on +1, AT commands on +2
  bool video = true;
  /// false: never an AT*PCMD, an AT*REF or an AT*FTRIM (link check): the keep-alive sends
  /// AT*COMWDG alone, and take_off() refuses.
  bool motion = true;
  double connect_timeout_s = 5.0;  ///< s for the handshake and the video connection
  double navdata_hover_s = 0.25;   ///< navdata silent this long: hover (PCMD flag 0)
  double navdata_land_s = 2.0;     ///< and this long: land
  /// The control loop silent this long (no send() since its last): the keep-alive sends hover
  /// instead of the last command; this long, land. A stalled loop must not fly its last command.
  double stall_hover_s = 0.1;
  double stall_land_s = 2.0;
  double low_battery_percent = 15.0;  ///< land below it (or on the drone's low-battery bit)
  /// Lockstep with `colibri emulate --lockstep` on this machine (a 127.x.x.x host only): every
  /// navdata packet is answered, its commands then AT*COLIBRI_SYNC naming it; a packet waits for
  /// the video frames it announces (its demo option's frame index); the drone's clock is the
  /// link's; no keep-alive and no hover on silence (the emulator stands still while we think).
  /// The same flight on every run, as fast as both sides compute.
  bool lockstep = false;
  double lockstep_timeout_s = 10.0;  ///< s of wall time without the emulator's navdata or frame: end
  void validate() const;  ///< throws InputError naming the bad field
};

/// Link statistics, for the flight's summary.
struct ArdroneLinkStats {
  std::uint64_t navdata = 0, navdata_rejected = 0, lost = 0, late = 0, duplicates = 0, resyncs = 0, off_run = 0;
  std::uint64_t images = 0, video_errors = 0, at_datagrams = 0;
  std::uint64_t silence_hovers = 0;  ///< hovers commanded on navdata silence
  /// Navdata datagrams from anywhere but the drone's navdata port: dropped unread (the protocol
  /// has no authentication; the source is all there is to go by).
  std::uint64_t foreign_navdata = 0;
  std::uint64_t stall_hovers = 0;  ///< hovers the keep-alive sent for a stalled control loop
  /// Navdata packets dropped unread because the loop had let kNavQueueBound of them wait.
  std::uint64_t navdata_overflow = 0;
};

/// What waits between the link's threads and the control loop: each queue at its largest since
/// the last reading, and its bound (a long flight's watch, `colibri fly --gauges`).
struct LinkQueues {
  std::size_t navdata_peak = 0, navdata_bound = 0;  ///< packets received, not yet handed on
  std::size_t images_peak = 0, images_bound = 0;    ///< decoded images, not yet handed on
  std::uint64_t navdata_overflow = 0;               ///< ArdroneLinkStats::navdata_overflow
  std::uint64_t latency_cycles = 0;                 ///< control cycles in the latency record
};

/// The navdata counts of a link's stats, as the summary prints them and the log's last event
/// records them: "navdata: N used, L lost, D late, ..." (the same text in both).
std::string navdata_counts(const ArdroneLinkStats& s);

/// What `colibri link check` reports of a drone: its navdata over a few seconds, its state, the
/// configuration's round trip and its video, all without a motion command.
struct LinkCheck {
  double seconds = 0.0;            ///< s listened
  std::uint64_t packets = 0, lost = 0, rejected = 0;
  double navdata_hz = 0.0;
  double delay_p50_s = 0.0, delay_p99_s = 0.0;  ///< arrival over the least-delayed packet (the link's jitter)
  std::string state;               ///< kDroneStates, of the last packet
  std::uint32_t battery_percent = 0;
  bool emergency = false, low_battery = false, demo_mode = false, com_watchdog = false;
  double configuration_round_trip_s = 0.0;  ///< from the first AT*CONFIG to the acknowledgement seen
  bool video = false;              ///< the video stream connected
  std::uint64_t images = 0, video_errors = 0;
};

/// One navdata packet outside the mission (taking off, landing), for the log: the sample on the
/// link's clock, how it came, and what happened with it (empty, or "take-off", "landed", ...).
struct LinkSample {
  NavSample nav;
  NavLinkInfo link;
  std::string event;
};
using SampleSink = std::function<void(const LinkSample&)>;

class ArdroneLink : public Link {
 public:
  /// Connects: wake-up packet to the navdata port, navdata_demo FALSE and the full navdata
  /// options, the acknowledgement (AT*CTRL=5), and the video stream. Throws std::runtime_error
  /// naming the step that timed out.
  explicit ArdroneLink(const ArdroneLinkOptions& o);
  ~ArdroneLink() override;

  /// Flat trim, then take-off; returns nothing once the drone reports flying and holds its height
  /// for 1 s. Else returns why, at once, without waiting for the flight: stop() (Ctrl-C), the
  /// drone's emergency or low battery, navdata silent for navdata_land_s, or no steady flight
  /// within timeout_s; land() follows. Every packet goes to `sink` (the log). Throws
  /// std::runtime_error, sending nothing, when the drone is in its emergency state, reports a low
  /// battery or has less than low_battery_percent before take-off.
  std::optional<FlightEnd> take_off(double timeout_s = 15.0, const SampleSink& sink = {});
  /// Listens for `seconds` and reports; sends nothing that moves the drone. Each decoded image is
  /// handed to on_image (when given) as it is taken from the queue, on the caller's thread.
  LinkCheck check(double seconds, const std::function<void(const LinkInput::Image&)>& on_image = {});
  /// Lands: sends land until the drone reports landed (true) or timeout_s passes (false: the
  /// landing is not confirmed). Not interrupted by stop(). Every packet goes to `sink`.
  bool land(double timeout_s = 10.0, const SampleSink& sink = {});

  bool receive(LinkInput& in) override;  ///< false once a failsafe or stop() ends the flight
  void send(double t, const Vec4& u, bool hover) override;

  /// Ends the flight at the next receive() (safe from a signal handler).
  void stop() { stop_ = true; }
  /// Cuts the motors at once (AT*REF's emergency bit: the drone falls) and ends the flight at the
  /// next receive(), or the take-off, with kEmergency. From any thread; once a link.
  void emergency();
  /// The live view's Land: stop(), the reason saying who asked.
  void request_land() {
    land_asked_ = true;
    stop_ = true;
  }
  /// Why receive() returned false (kCompleted and empty while flying).
  FlightEnd end() const override { return end_; }
  ArdroneLinkStats stats() const;
  /// Whether the navdata and control threads got real-time scheduling (see request_realtime).
  bool realtime() const { return realtime_; }
  /// s: the link's clock (seconds since construction).
  double now() const;
  /// Per control cycle: from the arrival of the navdata packet the cycle ran on to its AT*PCMD
  /// leaving the socket, every cycle of the link's life.
  LatencyHistogram cycle_latencies() const;
  /// The queues' peaks since the last call (which starts them again).
  LinkQueues take_queue_peaks();
  /// Packets a loop that stopped reading lets wait (2 s at 200 Hz); older ones are dropped.
  static constexpr std::size_t kNavQueueBound = 400;
  /// Decoded images waiting: in real time the newest 2 (an older image is worth less than a newer
  /// one); in lockstep each is handed on before the packet announcing it, so a few at most.
  static constexpr std::size_t kImageQueueBound = 2, kLockstepImageQueueBound = 8;
  /// The local port the drone's navdata come to (a test's forger sends there).
  int navdata_port() const { return nav_sock_->port(); }

 private:
  struct Nav {
    double arrival;   // link clock, when the packet came
    double t;         // link clock
    NavSample s;
    std::uint32_t state;
    std::uint32_t battery;
    std::uint32_t sequence;
    std::uint32_t frames;  // the last video frame sent before it (lockstep)
    std::string state_name;  // kDroneStates
  };
  LinkSample sample(const Nav& n, std::string event) const { return {n.s, {n.sequence, n.arrival, n.state_name, static_cast<int>(n.battery)}, std::move(event)}; }
  /// The drone's own reasons to end a flight in packet n (low battery, emergency), `when` appended
  /// to the event ("" in flight, " during take-off"); nothing when it may fly on.
  std::optional<FlightEnd> drone_failsafe(const Nav& n, const std::string& when) const;
  /// receive()'s end: why, and what the caller learns with it.
  bool end_with(LinkInput& in, EndCause cause, std::string reason);
  ArdroneLinkOptions o_;
  std::chrono::steady_clock::time_point t0_;
  ardrone::Endpoint drone_nav_, drone_at_;  // the drone's navdata and AT ports
  std::unique_ptr<ardrone::UdpSocket> nav_sock_, at_sock_;
  std::unique_ptr<ardrone::AtEncoder> at_;
  std::mutex at_mutex_;  // the encoder and the AT socket
  mutable std::mutex mutex_;  // what follows, shared with the threads
  std::condition_variable cv_;
  std::deque<Nav> nav_q_;
  std::deque<LinkInput::Image> image_q_;
  Nav last_nav_{};
  bool have_nav_ = false;
  double clock_offset_ = 1e300;  // link clock minus drone clock (s): ClockOffset's, the least-delayed packet's
  std::uint32_t video_frame_ = 0;  // number of the last PaVE frame read
  std::uint32_t unsynced_ = 0;     // lockstep: the navdata packet handed on but not yet answered (consumer's thread)
  bool handed_on_ = false;         // a packet has been handed on (consumer's thread)
  bool video_ = false;             // the video stream is read (set by connect())
  bool video_connected_ = false;   // its connection succeeded
  ArdroneLinkStats stats_;
  std::atomic<bool> stop_{false}, quit_{false}, emergency_{false}, land_asked_{false};
  std::atomic<bool> hover_only_{false};
  Vec4 u_ = Vec4::Zero();
  bool hover_ = true;
  double last_sent_ = -1.0;
  // The control loop's stamp: link time of its last send() (none outside a flight), and what the
  // keep-alive did about its silence (under at_mutex_).
  std::optional<double> cycle_t_;
  bool stall_hover_ = false;
  std::atomic<bool> stall_land_{false};
  FlightEnd end_;
  std::string pending_event_;
  std::uint64_t foreign_told_ = 0;  // foreign navdata counted in the last event about them
  double foreign_told_t_ = -1e300;  // link time of that event
  std::string last_foreign_;        // where the last of them came from
  double event_floor_ = -1e300;  // link time of the last event handed on alone: later samples come after it
  double delivered_arrival_ = -1.0;  // arrival of the navdata receive() handed on last
  LatencyHistogram latencies_;
  std::size_t nav_peak_ = 0, image_peak_ = 0;  // the queues' largest since take_queue_peaks()
  std::size_t image_bound() const { return o_.lockstep ? kLockstepImageQueueBound : kImageQueueBound; }
  bool realtime_asked_ = false;
  double configuration_round_trip_s_ = 0.0;
  std::atomic<bool> realtime_{true};
  std::thread nav_thread_, video_thread_, keepalive_thread_;

  /// The handshake: wake-up, full navdata, acknowledgement; then the keep-alive and video threads.
  void connect();
  /// Ends and joins every thread the link started.
  void stop_threads();
  void send_commands(const std::string& text);
  void send_pcmd_locked(double t);
  void navdata_loop();
  /// Reads the video stream (connecting first when s is empty), decodes, and queues images.
  void video_loop(std::optional<ardrone::TcpStream> s);
  /// Lockstep: the answer to the packet handed on last is complete.
  void sync();
  void keepalive_loop();
  /// Waits for navdata: every packet queued since the last call, oldest first.
  bool wait_nav(double timeout_s, std::vector<Nav>* out);
  /// Calls send (under the AT lock) every every_s until a navdata sample satisfies done (each
  /// packet is given to done, in order); false when deadline (link clock) passes first, or
  /// `abort` says so.
  bool repeat_until(double deadline, double every_s, const std::function<void()>& send, const std::function<bool(const Nav&)>& done,
                    const std::function<bool()>& abort = {});
};

}  // namespace colibri::flight
