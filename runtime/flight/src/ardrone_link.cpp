// The AR.Drone link (ardrone_link.hpp).
#include "colibri/flight/ardrone_link.hpp"

#include <chrono>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "colibri/ardrone/at_commands.hpp"
#include "colibri/ardrone/navdata.hpp"
#include "colibri/ardrone/pave.hpp"
#include "colibri/ardrone/socket.hpp"
#include "colibri/ardrone/video_decoder.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"

namespace colibri::flight {

using namespace colibri::ardrone;

namespace {
// navdata_options: the demo, time and raw-measures options (bits of their tags)
constexpr std::uint32_t kNavdataOptions = (1u << kTagDemo) | (1u << kTagTime) | (1u << kTagRawMeasures);
// This machine: where an emulator runs, and the only place lockstep may fly.
bool loopback(const std::string& host) { return host.rfind("127.", 0) == 0; }
}  // namespace

void ArdroneLinkOptions::validate() const {
  if (port_base < 1 || port_base > 65533) throw InputError("fly: --port-base must be in [1, 65533]");
  try {
    Endpoint::of(host, port_base);
  } catch (const std::runtime_error&) {
    throw InputError("fly: --drone: \"" + host + "\" is not an IPv4 address (such as 192.168.1.1; no host name, no :port: the ports are --port-base)");
  }
  if (!(connect_timeout_s > 0.0) || !(lockstep_timeout_s > 0.0)) throw InputError("fly: link timeouts must be > 0 s");
  if (!(stall_hover_s > 0.0) || !(stall_land_s > stall_hover_s)) throw InputError("fly: the stall bounds must be > 0 s, the landing's after the hover's");
  if (lockstep && !loopback(host))
    throw InputError("fly: --lockstep is for the emulator on this machine (a 127.x.x.x address), not " + host +
                     ": it turns off the keep-alive and the hover on navdata silence");
}

std::string navdata_counts(const ArdroneLinkStats& s) {
  return "navdata: " + std::to_string(s.navdata) + " used, " + std::to_string(s.lost) + " lost, " + std::to_string(s.late) + " late, " +
         std::to_string(s.duplicates) + " duplicated, " + std::to_string(s.navdata_rejected) + " rejected, " + std::to_string(s.off_run) +
         " off the run, " + std::to_string(s.resyncs) + " resynchronisations, " + std::to_string(s.foreign_navdata) +
         " from elsewhere";
}

double ArdroneLink::now() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

ArdroneLink::ArdroneLink(const ArdroneLinkOptions& o)
    : o_((o.validate(), o)), t0_(std::chrono::steady_clock::now()), drone_nav_(Endpoint::of(o.host, o.port_base)), drone_at_(Endpoint::of(o.host, o.port_base + 2)) {
  nav_sock_ = std::make_unique<UdpSocket>("0.0.0.0", 0);
  at_sock_ = std::make_unique<UdpSocket>("0.0.0.0", 0);
  at_ = std::make_unique<AtEncoder>(1);
  if (o_.lockstep) clock_offset_ = 0.0;  // the emulator's clock is ours: no wall time in it
  nav_thread_ = std::thread([this] { navdata_loop(); });
  try {
    connect();
  } catch (...) {
    stop_threads();  // a constructor that throws runs no destructor: the threads must end here
    throw;
  }
}

void ArdroneLink::connect() {
  const double deadline = now() + o_.connect_timeout_s;
  // Wake-up: the drone sends navdata to whoever sent to its navdata port.
  const std::uint8_t wake[4] = {1, 0, 0, 0};
  if (!repeat_until(deadline, 0.2, [&] { nav_sock_->send_to(drone_nav_, wake); }, [](const Nav&) { return true; })) {
    std::lock_guard lk(mutex_);
    const std::string elsewhere = stats_.foreign_navdata == 0 ? std::string()
                                                               : " (" + std::to_string(stats_.foreign_navdata) + " came from " + last_foreign_ +
                                                                     ", which is not the drone's navdata port: ignored)";
    throw std::runtime_error("AR.Drone at " + drone_nav_.str() + ": no navdata within " + format_double(o_.connect_timeout_s) +
                             " s of the wake-up packet" + elsewhere);
  }
  // Full navdata: demo mode off, the options colibri reads; the drone acknowledges in its state.
  const auto configure = [&] {
    std::string cmds = at_->config("general:navdata_demo", "FALSE");
    cmds += at_->config("general:navdata_options", std::to_string(kNavdataOptions));
    send_commands(cmds);
  };
  const double t_configure = now();
  const bool acknowledged = repeat_until(deadline, 0.2, configure, [](const Nav& n) { return (n.state & kStateCommandAck) != 0; });
  configuration_round_trip_s_ = now() - t_configure;
  if (!acknowledged)
    throw std::runtime_error("AR.Drone at " + o_.host + ": configuration not acknowledged" +
                             (o_.lockstep || !loopback(o_.host) ? "" : " (an emulator in lockstep answers fly --lockstep only)"));
  bool video_enabled = false;
  if (!repeat_until(deadline, 0.2, [&] { send_commands(at_->ctrl(5, 0)); }, [&](const Nav& n) {
        video_enabled = (n.state & kStateVideoEnabled) != 0;
        return !(n.state & kStateCommandAck) && !(n.state & kStateNavdataDemo);
      }))
    throw std::runtime_error("AR.Drone at " + o_.host + ": still in navdata demo mode after the acknowledgement");
  if (!o_.lockstep) keepalive_thread_ = std::thread([this] { keepalive_loop(); });
  // Lockstep waits for every frame announced, so it connects only to a drone that streams.
  video_ = o_.video && (video_enabled || !o_.lockstep);
  if (video_) {
    // Lockstep: connected before take-off, so that the emulator streams from the same step on
    // every run.
    std::optional<TcpStream> s;
    if (o_.lockstep) s.emplace(TcpStream::connect(o_.host, o_.port_base + 1, std::max(0.1, deadline - now())));
    video_thread_ = std::thread([this, s = std::move(s)]() mutable { video_loop(std::move(s)); });
  }
}

void ArdroneLink::sync() {
  if (!o_.lockstep || unsynced_ == 0) return;
  std::lock_guard lk(at_mutex_);
  send_commands(at_->sync(unsynced_));
  unsynced_ = 0;
}

bool ArdroneLink::repeat_until(double deadline, double every_s, const std::function<void()>& send,
                               const std::function<bool(const Nav&)>& done, const std::function<bool()>& abort) {
  std::vector<Nav> got;
  while (now() < deadline) {
    if (abort && abort()) return false;
    {
      std::lock_guard lk(at_mutex_);
      send();
    }
    // Lockstep, once the emulator has begun (it waits for an answer): one send per packet, not
    // per every_s of wall time. Before, the wake-up repeats.
    const bool per_packet = o_.lockstep && handed_on_;
    const double next = per_packet ? deadline : now() + every_s;
    while (now() < next && !(abort && abort()))
      if (wait_nav(next - now(), &got)) {
        for (const Nav& n : got)
          if (done(n)) return true;
        if (per_packet) break;
      }
  }
  return false;
}

ArdroneLink::~ArdroneLink() { stop_threads(); }

void ArdroneLink::stop_threads() {
  quit_ = true;
  cv_.notify_all();
  for (std::thread* t : {&nav_thread_, &video_thread_, &keepalive_thread_})
    if (t->joinable()) t->join();
}

void ArdroneLink::send_commands(const std::string& text) {
  for (const std::string& d : pack_datagrams({text})) {
    at_sock_->send_to(drone_at_, d);
    std::lock_guard lk(mutex_);
    ++stats_.at_datagrams;
  }
}

void ArdroneLink::send_pcmd_locked(double t) {
  std::string c = o_.motion ? at_->pcmd(pcmd_from_command(u_), hover_ || hover_only_ || stall_hover_) : std::string();
  if (stall_land_ && o_.motion) c += at_->ref(false);
  c += at_->comwdg();
  send_commands(c);
  last_sent_ = t;
}

bool ArdroneLink::wait_nav(double timeout_s, std::vector<Nav>* out) {
  sync();
  std::unique_lock lk(mutex_);
  out->clear();
  if (!cv_.wait_for(lk, std::chrono::duration<double>(timeout_s), [&] { return !nav_q_.empty() || quit_; }) || nav_q_.empty())
    return false;
  out->assign(nav_q_.begin(), nav_q_.end());
  nav_q_.clear();
  if (o_.lockstep) image_q_.clear();  // nobody flies on these (connecting, taking off, landing)
  unsynced_ = out->back().sequence;
  handed_on_ = true;
  return true;
}

LinkCheck ArdroneLink::check(double seconds, const std::function<void(const LinkInput::Image&)>& on_image) {
  LinkCheck c;
  std::vector<Nav> got, all;
  const double start = now();
  while (now() - start < seconds) {
    if (wait_nav(std::max(0.0, seconds - (now() - start)), &got)) all.insert(all.end(), got.begin(), got.end());
    if (!on_image) continue;
    std::deque<LinkInput::Image> images;
    {
      std::lock_guard lk(mutex_);
      images.swap(image_q_);
    }
    for (const LinkInput::Image& im : images) on_image(im);
  }
  c.seconds = now() - start;
  const ArdroneLinkStats st = stats();
  c.packets = all.size();
  c.lost = st.lost;
  c.rejected = st.navdata_rejected;
  c.images = st.images;
  c.video_errors = st.video_errors;
  c.configuration_round_trip_s = configuration_round_trip_s_;
  {
    std::lock_guard lk(mutex_);
    c.video = video_connected_;
  }
  if (all.empty()) return c;
  c.navdata_hz = all.size() > 1 ? static_cast<double>(all.size() - 1) / (all.back().arrival - all.front().arrival) : 0.0;
  std::vector<double> delays;
  for (const Nav& n : all) delays.push_back(n.arrival - n.t);
  std::sort(delays.begin(), delays.end());
  c.delay_p50_s = delays[delays.size() / 2];
  c.delay_p99_s = delays[std::min(delays.size() - 1, delays.size() * 99 / 100)];
  const Nav& n = all.back();
  c.state = n.state_name;
  c.battery_percent = n.battery;
  c.emergency = (n.state & kStateEmergency) != 0;
  c.low_battery = (n.state & kStateLowBattery) != 0;
  c.demo_mode = (n.state & kStateNavdataDemo) != 0;
  c.com_watchdog = (n.state & kStateComWatchdog) != 0;
  return c;
}

std::optional<FlightEnd> ArdroneLink::take_off(double timeout_s, const SampleSink& sink) {
  if (!o_.motion) throw std::logic_error("ArdroneLink::take_off: the link was opened without motion commands");
  // A drone that would land again at once, or cannot fly, is not taken off.
  std::vector<Nav> got;
  if (!wait_nav(o_.connect_timeout_s, &got)) throw std::runtime_error("AR.Drone at " + o_.host + ": no navdata before take-off");
  const Nav n0 = got.back();
  const std::string refuse = "AR.Drone at " + o_.host + ": not taking off: ";
  if (n0.state & kStateEmergency) throw std::runtime_error(refuse + "the drone is in its emergency state");
  if (n0.state & kStateLowBattery) throw std::runtime_error(refuse + "the drone reports a low battery (" + std::to_string(n0.battery) + " %)");
  if (static_cast<double>(n0.battery) < o_.low_battery_percent)
    throw std::runtime_error(refuse + "battery " + std::to_string(n0.battery) + " %, below the " + format_double(o_.low_battery_percent) +
                             " % at which a flight lands");
  if (sink)
    for (std::size_t i = 0; i < got.size(); ++i) sink(sample(got[i], i + 1 == got.size() ? "take-off" : ""));
  {
    std::lock_guard lk(at_mutex_);
    send_commands(at_->ftrim());
  }
  // From the first command on, Ctrl-C and the link's failsafes end the take-off: land() follows.
  std::optional<FlightEnd> why;
  double steady_since = -1.0, z_ref = 0.0, last_arrival = now();
  const auto steady = [&](const Nav& n) {
    last_arrival = n.arrival;
    why = drone_failsafe(n, " during take-off");
    bool ok = false;
    if (why) {
    } else if (!(n.state & kStateFlying) || n.s.z < 0.3) {
      steady_since = -1.0;
    } else {
      if (steady_since < 0 || std::abs(n.s.z - z_ref) > 0.05) steady_since = n.t, z_ref = n.s.z;
      ok = n.t - steady_since >= 1.0;
    }
    if (sink) sink(sample(n, ok && !why ? "flying" : ""));
    return ok || why.has_value();
  };
  const auto abort = [&] {
    if (emergency_) why = FlightEnd{EndCause::kEmergency, "emergency from the live view during take-off: motors cut"};
    else if (stop_)
      why = FlightEnd{EndCause::kStopped, land_asked_ ? "land asked from the live view during take-off" : "stopped (interrupt or terminate signal) during take-off"};
    else if (!o_.lockstep && now() - last_arrival > o_.navdata_land_s)
      why = FlightEnd{EndCause::kLinkLost, "navdata silent for " + format_double(o_.navdata_land_s) + " s during take-off"};
    return why.has_value();
  };
  const bool done = repeat_until(now() + timeout_s, kCommandPeriod, [&] { send_commands(at_->ref(true)); }, steady, abort);
  if (!done && !why) why = FlightEnd{EndCause::kTakeOff, "not flying steadily within " + format_double(timeout_s) + " s of take-off"};
  std::lock_guard lk(mutex_);
  if (!why) {
    nav_q_.clear();
    image_q_.clear();
  }
  return why;
}

void ArdroneLink::emergency() {
  if (emergency_.exchange(true)) return;  // the bit toggles the state: sent twice, it would undo itself
  {
    std::lock_guard lk(at_mutex_);
    if (o_.motion) send_commands(at_->ref(false, true));
  }
  cv_.notify_all();
}

bool ArdroneLink::land(double timeout_s, const SampleSink& sink) {
  {
    std::lock_guard lk(at_mutex_);
    u_.setZero();
    hover_ = true;
    cycle_t_.reset();  // the control loop has ended: land() sends on its own
    stall_hover_ = false;
  }
  bool first = true;
  const auto landed = [&](const Nav& n) {
    const bool down = !(n.state & kStateFlying);
    if (sink) sink(sample(n, down ? "landed" : first ? "landing" : ""));
    first = false;
    return down;
  };
  return repeat_until(now() + timeout_s, kCommandPeriod, [&] { send_commands(at_->ref(false)); }, landed);
}

std::optional<FlightEnd> ArdroneLink::drone_failsafe(const Nav& n, const std::string& when) const {
  if (n.state & kStateLowBattery)
    return FlightEnd{EndCause::kBattery, "low battery" + when + ": the drone's low-battery bit (" + std::to_string(n.battery) + " %)"};
  if (static_cast<double>(n.battery) < o_.low_battery_percent)
    return FlightEnd{EndCause::kBattery, "low battery" + when + ": " + std::to_string(n.battery) + " %, under the " +
                                             format_double(o_.low_battery_percent) + " % a flight lands at"};
  if (n.state & kStateEmergency) return FlightEnd{EndCause::kEmergency, "the drone reports an emergency" + when};
  return std::nullopt;
}

bool ArdroneLink::end_with(LinkInput& in, EndCause cause, std::string reason) {
  end_ = FlightEnd{cause, std::move(reason)};
  in = LinkInput{};
  in.t = o_.lockstep ? last_nav_.t : now();  // lockstep: the emulator's clock stands between packets
  in.event = std::move(pending_event_);
  pending_event_.clear();
  return false;
}

bool ArdroneLink::receive(LinkInput& in) {
  if (!realtime_asked_) {  // the control loop's own thread
    realtime_asked_ = true;
    if (!request_realtime()) realtime_ = false;
  }
  in = LinkInput{};
  sync();
  std::unique_lock lk(mutex_);
  // The link's end when the navdata have been silent for navdata_land_s, from either watchdog.
  const auto end_silent = [&] {
    return end_with(in, EndCause::kLinkLost, "navdata silent for " + format_double(o_.navdata_land_s) + " s");
  };
  for (;;) {
    if (emergency_) return end_with(in, EndCause::kEmergency, "emergency from the live view: motors cut");
    if (stop_) return end_with(in, EndCause::kStopped, land_asked_ ? "land asked from the live view" : "stopped (interrupt or terminate signal)");
    if (stall_land_) {
      // A loop that waited for navdata that never came did not stall: the silence is the cause
      // (both watchdogs run 2 s, and either may see its own first).
      if (!o_.lockstep && have_nav_ && now() - last_nav_.t >= o_.navdata_land_s) return end_silent();
      return end_with(in, EndCause::kStalled, "control loop stalled for " + format_double(o_.stall_land_s) + " s: land");
    }
    cv_.wait_for(lk, std::chrono::milliseconds(20), [&] { return !nav_q_.empty() || !image_q_.empty() || stop_.load() || emergency_.load(); });
    const double t = now();
    // Lockstep: a packet goes after the frames it announces (a frame still on its way holds it).
    if (o_.lockstep && image_q_.empty() && !nav_q_.empty() && video_ && nav_q_.front().frames > video_frame_) {
      const std::uint32_t frame = nav_q_.front().frames;
      if (t - nav_q_.front().arrival > o_.lockstep_timeout_s)
        return end_with(in, EndCause::kLinkEnded, "lockstep: video frame " + std::to_string(frame) + " never came");
      cv_.wait_for(lk, std::chrono::milliseconds(20), [&] { return video_frame_ >= frame || stop_.load(); });
      continue;
    }
    if (!image_q_.empty()) {
      in.t = t;
      in.image = std::move(image_q_.front());
      image_q_.pop_front();
      return true;
    }
    if (!nav_q_.empty()) {
      const Nav n = nav_q_.front();
      nav_q_.pop_front();
      unsynced_ = n.sequence;  // answered (lockstep) even when it ends the flight: landing follows
      if (auto why = drone_failsafe(n, "")) return end_with(in, why->cause, std::move(why->reason));
      if (hover_only_) {
        hover_only_ = false;
        add_event(pending_event_, "navdata back: resume");
      }
      in.t = n.t;
      in.nav = n.s;
      in.link = NavLinkInfo{n.sequence, n.arrival, n.state_name, static_cast<int>(n.battery)};
      delivered_arrival_ = n.arrival;
      in.event = std::move(pending_event_);
      pending_event_.clear();
      return true;
    }
    // Nothing came: the navdata failsafes. In lockstep the emulator waits for us, so silence only
    // means it has gone.
    if (o_.lockstep) {
      if (have_nav_ && t - last_nav_.arrival > o_.lockstep_timeout_s)
        return end_with(in, EndCause::kLinkEnded, "lockstep: no navdata from the emulator for " + format_double(o_.lockstep_timeout_s) + " s");
      cv_.wait_for(lk, std::chrono::milliseconds(20));
      continue;
    }
    const double silent = have_nav_ ? t - last_nav_.t : 0.0;
    if (silent > o_.navdata_land_s) return end_silent();
    if (silent > o_.navdata_hover_s && !hover_only_) {
      hover_only_ = true;
      ++stats_.silence_hovers;
      lk.unlock();
      {
        std::lock_guard al(at_mutex_);
        send_pcmd_locked(now());
      }
      lk.lock();
      // Handed on now, alone: the log has it when it happened, whether navdata come back or not.
      in.t = event_floor_ = now();
      add_event(pending_event_, "navdata silent: hover");
      in.event = std::move(pending_event_);
      pending_event_.clear();
      return true;
    }
  }
}

void ArdroneLink::send(double /*t*/, const Vec4& u, bool hover) {
  double arrival = -1.0;
  {
    std::lock_guard lk(mutex_);
    arrival = delivered_arrival_;
  }
  std::lock_guard lk(at_mutex_);
  u_ = u;
  hover_ = hover;
  cycle_t_ = now();
  if (stall_hover_ && !stall_land_) {
    stall_hover_ = false;
    std::lock_guard l2(mutex_);
    add_event(pending_event_, "control loop back: resume");
  }
  if (!stall_land_) send_pcmd_locked(*cycle_t_);
  if (arrival >= 0.0) {
    std::lock_guard l2(mutex_);
    latencies_.add(now() - arrival);
  }
}

LatencyHistogram ArdroneLink::cycle_latencies() const {
  std::lock_guard lk(mutex_);
  return latencies_;
}

LinkQueues ArdroneLink::take_queue_peaks() {
  std::lock_guard lk(mutex_);
  LinkQueues q{nav_peak_, kNavQueueBound, image_peak_, image_bound(), stats_.navdata_overflow, latencies_.count()};
  nav_peak_ = nav_q_.size();
  image_peak_ = image_q_.size();
  return q;
}

ArdroneLinkStats ArdroneLink::stats() const {
  std::lock_guard lk(mutex_);
  return stats_;
}

}  // namespace colibri::flight
