// The drone emulator (emulator.hpp): one real-time loop at the simulator's 200 Hz step.
#include "colibri/emulator/emulator.hpp"

#include <algorithm>
#include <chrono>
#include <optional>
#include <thread>

#include "colibri/ardrone/at_commands.hpp"
#include "colibri/ardrone/navdata.hpp"
#include "colibri/ardrone/socket.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/flight_log.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/sim/camera.hpp"
#include "colibri/sim/random.hpp"
#include "colibri/sim/simulator.hpp"
#include "channels.hpp"
#include "firmware.hpp"

namespace colibri::emulator {

using namespace colibri::ardrone;

void Faults::validate() const {
  auto prob = [](double v, const char* name) {
    if (!(v >= 0.0 && v <= 1.0)) throw InputError(std::string("emulate: ") + name + " must be in [0, 1]");
  };
  prob(navdata_loss, "--navdata-loss");
  prob(navdata_reorder, "--navdata-reorder");
  prob(navdata_corrupt, "--navdata-corrupt");
  if (!(navdata_latency_s >= 0.0) || !(navdata_jitter_s >= 0.0)) throw InputError("emulate: latency and jitter must be >= 0 s");
  if (!(burst_every_s >= 0.0) || !(burst_s >= 0.0) || !(burst_rate_hz > 0.0))
    throw InputError("emulate: bursts need every >= 0 s, length >= 0 s and a rate > 0 Hz");
  if (!(video_freeze_every_s >= 0.0) || !(video_freeze_s >= 0.0) || (video_freeze_every_s > 0.0 && !(video_freeze_s < video_freeze_every_s)))
    throw InputError("emulate: periodic freezes need every >= 0 s and a length >= 0 s shorter than it");
  auto window = [](double from, double to, const char* name) {
    if (from >= 0.0 && !(to > from)) throw InputError(std::string("emulate: ") + name + ": TO must be after FROM");
  };
  window(navdata_silent_from_s, navdata_silent_to_s, "--navdata-silent");
  window(video_freeze_from_s, video_freeze_to_s, "--video-freeze");
}

void EmulatorOptions::validate() const {
  faults.validate();
  if (port_base < 1 || port_base > 65533) throw InputError("emulate: --port-base must be in [1, 65533]");
  if (!(battery_percent > 0.0 && battery_percent <= 100.0)) throw InputError("emulate: --battery must be in (0, 100] %");
  if (!(battery_drain_per_s >= 0.0)) throw InputError("emulate: --battery-drain must be >= 0 % per s");
  if (!(watchdog_hover_s > 0.0) || !(watchdog_land_s > 0.0)) throw InputError("emulate: watchdog times must be > 0 s");
  if (!(duration_s >= 0.0)) throw InputError("emulate: --duration must be >= 0 s");
  // Lockstep waits, each step, for the answer to the newest packet it delivered. A lost packet is
  // never waited for, and one swapped with the next is answered through it; a packet the client
  // drops unanswered (corrupt, renumbered) or one delivered steps later (latency) is not.
  if (lockstep && (faults.navdata_latency_s > 0.0 || faults.navdata_jitter_s > 0.0 || faults.navdata_corrupt > 0.0 ||
                   faults.sequence_jump_at_s >= 0.0 || faults.sequence_restart_at_s >= 0.0))
    throw InputError("emulate: --lockstep waits for the answer to every navdata packet: no --navdata-latency, -jitter, "
                     "-corrupt, -seq-jump or -seq-restart with it (loss and reordering are fine)");
  if (!(lockstep_timeout_s > 0.0)) throw InputError("emulate: the lockstep timeout must be > 0 s");
}

namespace {

// One AT datagram received at drone time te (s); returns the largest navdata sequence a
// COLIBRI_SYNC in it names (0: none).
std::uint32_t apply_datagram(const std::vector<std::uint8_t>& d, AtSequence& sequence, Firmware& fw, EmulatorStats& st, double te) {
  std::uint32_t synced = 0;
  const AtParse parsed = parse_at(std::string_view(reinterpret_cast<const char*>(d.data()), d.size()));
  st.at_errors += parsed.errors.size();
  for (const AtCommand& c : parsed.commands) {
    ++st.at_commands;
    if (c.name == "PCMD" || c.name == "PCMD_MAG") ++st.pcmd;
    if (!sequence.accept(c.sequence)) {  // the drone ignores it, and its watchdog does not see it
      ++st.at_out_of_sequence;
      continue;
    }
    try {
      synced = std::max(synced, fw.apply(c, te));
    } catch (const InputError&) {
      ++st.at_errors;
    }
  }
  return synced;
}

// The navdata packet of a navdata sample: the firmware's state, the demo option, the time and the battery.
NavdataContent packet(const Firmware& fw, const NavSample& nav, std::uint32_t sequence, std::uint32_t frames, bool video) {
  NavdataContent c;
  c.sequence = sequence;
  c.state = fw.state_word(video);
  c.demo = demo_from_nav_sample(nav);
  c.demo.control_state = fw.control_state();
  c.demo.battery_percent = static_cast<std::uint32_t>(fw.battery());
  c.demo.num_frames = frames;
  c.drone_time_s = fw.sim_t0() + nav.t;
  c.battery_mv = static_cast<std::uint32_t>(9000 + 33 * fw.battery());
  return c;
}

// Who the emulator serves: the wake-up's sender (navdata go there) and the first AT source after
// it (the commands flown). Datagrams from elsewhere are counted, and said once a second at most.
class Clients {
 public:
  Clients(bool lockstep, EmulatorStats& st, const std::function<void(const std::string&)>& say)
      : lockstep_(lockstep), st_(st), say_(say) {}

  // Whether a datagram from `from` at te (s, emulator clock) is the client's (a wake-up: `wake`).
  bool accept(const Endpoint& from, bool wake, double te) {
    std::optional<Endpoint>& who = wake ? client : at_client;
    if (!who || gone(te)) {
      if (wake) at_client.reset();  // a new client: its commands come from its own socket
      who = from;
    }
    if (from == *who) {
      heard_ = te;
      return true;
    }
    ++(wake ? st_.wakeups_foreign : st_.at_foreign);
    if (say_ && te - told_ >= 1.0) {
      say_(std::string(wake ? "a navdata wake-up" : "AT commands") + " from " + from.str() + " ignored: the client is " +
           who->str() + " (" + std::to_string(st_.at_foreign + st_.wakeups_foreign) + " datagrams from elsewhere so far)");
      told_ = te;
    }
    return false;
  }
  void drop() {
    client.reset();
    at_client.reset();
  }

  std::optional<Endpoint> client;     // the wake-up's sender
  std::optional<Endpoint> at_client;  // the first AT source after it

 private:
  // Silent longer than the com watchdog's 2 s, and a margin: a new client may wake the drone.
  bool gone(double te) const { return !lockstep_ && te - heard_ > 2.5; }

  bool lockstep_;
  EmulatorStats& st_;
  const std::function<void(const std::string&)>& say_;
  double heard_ = 0.0;    // s, emulator clock: the client was last heard
  double told_ = -1e300;  // s, emulator clock: the last word about another source
};

// A navdata packet sent this step: its number and the drone's state in it.
struct Sent {
  std::uint32_t seq = 0;
  std::string state;
};

// The injected sequence faults, each once: a restart of the numbering, a stray jump ahead.
class SequenceFaults {
 public:
  explicit SequenceFaults(const Faults& f) : f_(f) {}
  std::uint32_t next(NavdataChannel& navdata, double te) {
    if (f_.sequence_restart_at_s >= 0.0 && te >= f_.sequence_restart_at_s && !restarted_) {
      navdata.restart_sequence();
      restarted_ = true;
    }
    std::uint32_t seq = navdata.next_sequence();
    if (f_.sequence_jump_at_s >= 0.0 && te >= f_.sequence_jump_at_s && !jumped_) {
      seq += Faults::kSequenceJump;
      jumped_ = true;
    }
    return seq;
  }

 private:
  const Faults& f_;
  bool jumped_ = false, restarted_ = false;
};

// The simulator behind the protocol: its images rendered (the client runs the vision), no fixes.
sim::SimOptions simulator_options(const EmulatorOptions& o) {
  sim::SimOptions so;
  so.plant = sim::parse_plant(o.plant);
  so.seed = o.seed;
  so.wind = o.wind;
  so.geometric_fixes = false;
  so.render = o.video;
  return so;
}

// The truth log's columns: the ground truth, and the link group for the sequence number of the
// packet a sample went out in (where a client's log meets this one).
LogGroups truth_log_groups() {
  LogGroups g;
  g.gt = true;
  g.link = true;
  return g;
}

// The real drone streams its camera while it stands too (what `link check` looks for): a
// renderer of its own, so that the simulator's draws are untouched.
class GroundCamera {
 public:
  GroundCamera(const CameraParams& cam, const MarkerParams& mark, const sim::CameraSimParams& s, std::uint64_t seed)
      : renderer_(cam, mark, s, sim::derive_seed(seed, sim::Source::kGroundCamera)), period_s_(1.0 / s.rate) {}
  // A frame when one is due at te (s, emulator clock), stamped on the simulator's clock.
  std::optional<sim::CameraFrame> frame(double te, const TruthState& truth, double sim_t0) {
    if (te < next_) return std::nullopt;
    next_ = te + period_s_;
    sim::RenderedFrame f = renderer_.render(te, truth);
    return sim::CameraFrame{f.t_capture - sim_t0, std::move(f.bgr)};
  }

 private:
  sim::MarkRenderer renderer_;
  double period_s_;
  double next_ = 0.0;  // s, emulator clock
};

// The truth at a sample the drone makes, sent or not (a silent link still flies).
LogRow truth_row(const Firmware& fw, const NavSample& nav, const Vec4& u_applied, const TruthState& truth,
                 const std::optional<Sent>& sent, double te) {
  LogRow r;
  r.t = fw.sim_t0() + nav.t;  // the drone's time, as its packets carry it
  r.u = u_applied;
  r.nav = nav;
  r.nav.t = r.t;
  r.has_gt = true;
  r.gt = truth.s;
  if (sent) {
    r.has_link = true;
    r.seq = sent->seq;
    r.t_rx = te;  // sent, emulator clock
    r.state = sent->state;
  }
  return r;
}

}  // namespace

EmulatorStats run_emulator(const Params& p, const EmulatorOptions& o, const std::atomic<bool>& stop,
                           const std::function<void()>& listening, const std::function<void(const std::string&)>& say) {
  o.validate();
  const sim::SimParams sp = sim::sim_params(p, "emulate");
  sim::Simulator sim(p, sp, simulator_options(o));
  EmulatorStats st;
  UdpSocket nav_sock(o.host, o.port_base);
  UdpSocket at_sock(o.host, o.port_base + 2);
  const CameraParams& cam = require_section(p.camera, p, "camera", "emulate");
  VideoChannel video(o, cam, st);
  // Not in lockstep, whose flights must not change.
  std::optional<GroundCamera> ground_camera;
  if (o.video && !o.lockstep && p.marker) ground_camera.emplace(cam, *p.marker, sp.camera, o.seed);
  if (listening) listening();
  std::optional<LogWriter> truth_log;
  if (!o.truth_log.empty()) truth_log.emplace(o.truth_log, truth_log_groups());
  NavdataChannel navdata(o.faults, o.seed, st);
  Firmware fw(o, sim, st);
  double te = 0.0;  // s, emulator (drone) clock of the current step
  Clients clients(o.lockstep, st, say);
  const auto from_client = [&](const Endpoint& from, bool wake) { return clients.accept(from, wake, te); };
  AtSequence sequence;
  const std::vector<Push> pushes = missions::sorted_pushes(o.pushes);
  std::size_t next_push = 0;

  SequenceFaults sequence_faults(o.faults);
  bool cut = false;  // the emergency, once
  auto handle_datagram = [&](const std::vector<std::uint8_t>& d) { return apply_datagram(d, sequence, fw, st, te); };

  const double dt = sim.dt();
  const auto t_start = std::chrono::steady_clock::now();
  for (std::int64_t k = 0; !stop.load(); ++k) {
    te = static_cast<double>(k) * dt;
    if (o.duration_s > 0.0 && te >= o.duration_s) break;
    if (!o.lockstep) {
      std::this_thread::sleep_until(t_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(te)));
    } else {
      // No client, no time: wait for a wake-up packet.
      for (Endpoint from; !clients.client && !stop.load();)
        if (nav_sock.receive(0.05, &from)) from_client(from, true);
      if (stop.load()) break;
    }

    // Commands: in real time, whatever came since the last step; in lockstep they came in answer
    // to the last navdata packet, read at the end of the step that sent it.
    Endpoint from;
    if (!o.lockstep)
      while (auto d = at_sock.receive(0.0, &from))
        if (from_client(from, false)) handle_datagram(*d);
    while (nav_sock.receive(0.0, &from)) from_client(from, true);  // the wake-up packet names the client
    video.accept();
    fw.check_watchdog(te);
    if (o.faults.emergency_at_s >= 0.0 && te >= o.faults.emergency_at_s && !cut) {
      fw.cut_motors();
      cut = true;
    }

    // Physics.
    std::optional<NavSample> nav;
    std::optional<sim::CameraFrame> frame;
    Vec4 u_applied = Vec4::Zero();
    TruthState truth;
    if (!fw.airborne()) {
      truth = fw.grounded();
      if (ground_camera) frame = ground_camera->frame(te, truth, fw.sim_t0());
      NavSample n;
      n.t = te + dt - fw.sim_t0();  // a step's packet has the time at its end, flying or not
      n.yaw = truth.s(kPsi);
      nav = n;
    } else {
      u_applied = fw.command();
      sim::SimOutput out = sim.step(u_applied, fw.hover());
      const double mission_t0 = fw.mission_t0();
      for (; mission_t0 >= 0.0 && next_push < pushes.size() && mission_t0 + pushes[next_push].t <= fw.sim_t0() + out.t + 1e-9; ++next_push)
        sim.push(pushes[next_push].dv_w);
      truth = sim.truth();
      nav = out.nav;
      if (out.frame) frame = std::move(out.frame);
      fw.stepped(truth, dt);
    }

    if (frame) video.send(*frame, fw.sim_t0() + frame->t_capture, te);
    if (frame && o.image_watch) o.image_watch->image(fw.sim_t0() + frame->t_capture, frame->bgr, nullptr);

    // Navdata (after the step's video frame, whose number it carries), through the injected faults.
    std::optional<Sent> sent;
    if (nav && clients.client && navdata.due(te, fw.demo_mode())) {
      const NavdataContent c = packet(fw, *nav, sequence_faults.next(navdata, te), video.frames(), o.video);
      fw.packet_made(c.drone_time_s);
      navdata.post(te, encode_navdata(c), c.sequence);
      sent = Sent{c.sequence, drone_state_name(c.state, c.demo.control_state)};
    }
    if (nav && ((truth_log && clients.client) || o.watch)) {
      const LogRow r = truth_row(fw, *nav, u_applied, truth, sent, te);
      if (truth_log && clients.client) truth_log->write(r);
      if (o.watch) o.watch->row(r);
    }
    // The newest packet sent this step.
    const std::uint32_t awaited = clients.client ? navdata.deliver(te, nav_sock, *clients.client) : 0;

    // Lockstep: the client's answer to this step's packet, up to its sync, acts before the next
    // step. No sync for lockstep_timeout_s: the client has gone (the next wake-up brings one back).
    if (o.lockstep && awaited > 0) {
      te = static_cast<double>(k + 1) * dt;  // they act from the next step, as in real time: its time
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                                   std::chrono::duration<double>(o.lockstep_timeout_s));
      for (std::uint32_t synced = 0; synced < awaited && !stop.load();) {
        if (auto d = at_sock.receive(0.05, &from)) {
          if (from_client(from, false)) synced = std::max(synced, handle_datagram(*d));
        } else if (std::chrono::steady_clock::now() > give_up) {
          clients.drop();
          video.drop();
          break;
        }
      }
    }
  }
  if (truth_log) truth_log->close();
  return st;
}

}  // namespace colibri::emulator
