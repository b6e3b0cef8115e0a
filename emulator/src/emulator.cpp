// The drone emulator (emulator.hpp): one real-time loop at the simulator's 200 Hz step.
#include "colibri/emulator/emulator.hpp"

#include <algorithm>
#include <chrono>
#include <deque>
#include <optional>
#include <random>
#include <thread>

#include "colibri/ardrone/at_commands.hpp"
#include "colibri/ardrone/navdata.hpp"
#include "colibri/ardrone/pave.hpp"
#include "colibri/ardrone/socket.hpp"
#include "colibri/ardrone/video_decoder.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/flight_log.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/sim/simulator.hpp"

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
  if (!(watchdog_hover_s > 0.0) || !(watchdog_land_s > 0.0)) throw InputError("emulate: watchdog times must be > 0 s");
  if (!(duration_s >= 0.0)) throw InputError("emulate: --duration must be >= 0 s");
  if (lockstep && (faults.navdata_loss > 0.0 || faults.navdata_latency_s > 0.0 || faults.navdata_jitter_s > 0.0 ||
                   faults.navdata_reorder > 0.0 || faults.navdata_corrupt > 0.0))
    throw InputError("emulate: --lockstep waits for the answer to every navdata packet: no --navdata-loss, -latency, -jitter, "
                     "-reorder or -corrupt with it");
  if (!(lockstep_timeout_s > 0.0)) throw InputError("emulate: the lockstep timeout must be > 0 s");
}

namespace {

enum class Phase { kLanded, kTakingOff, kFlying, kLanding, kEmergency };

// The major control state of the demo option (high 16 bits).
std::uint32_t control_state(Phase ph, bool hovering) {
  switch (ph) {
    case Phase::kLanded: return 2u << 16;
    case Phase::kTakingOff: return 6u << 16;
    case Phase::kFlying: return (hovering ? 4u : 3u) << 16;
    case Phase::kLanding: return 8u << 16;
    default: return 0u;
  }
}

constexpr double kTakeOffHeight = 1.0;  // m, where the firmware's take-off ends
constexpr double kClimb = 0.8, kDescent = -0.6;  // u_z of the firmware's own take-off and landing

}  // namespace

EmulatorStats run_emulator(const Params& p, const EmulatorOptions& o, const std::atomic<bool>& stop,
                           const std::function<void()>& listening) {
  o.validate();
  sim::SimOptions so;
  so.plant = sim::parse_plant(o.plant);
  so.seed = o.seed;
  so.wind = o.wind;
  so.geometric_fixes = false;
  so.render = o.video;
  sim::Simulator sim(p, so);
  UdpSocket nav_sock(o.host, o.port_base);
  UdpSocket at_sock(o.host, o.port_base + 2);
  std::optional<TcpListener> video_listen;
  if (o.video) video_listen.emplace(o.host, o.port_base + 1);
  if (listening) listening();
  std::optional<TcpStream> video;
  std::optional<H264Encoder> encoder;
  const CameraParams& cam = require_section(p.camera, p, "camera", "emulate");
  std::optional<LogWriter> truth_log;
  if (!o.truth_log.empty()) {
    LogGroups g;
    g.gt = true;
    truth_log.emplace(o.truth_log, g);
  }

  EmulatorStats st;
  std::mt19937_64 rng(o.seed * 0x9E3779B97F4A7C15ull + 17);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  struct Pending {
    double due;
    std::vector<std::uint8_t> bytes;
    std::uint32_t sequence;
  };
  std::deque<Pending> out_q;
  std::optional<Pending> held;  // a packet held back to arrive after the next one
  std::optional<Endpoint> client;
  AtSequence sequence;

  Phase phase = Phase::kLanded;
  Vec4 u_cmd = Vec4::Zero();
  bool cmd_hover = true, watchdog = false, demo_mode = true, bootstrap = true, ack = false, emergency_bit = false;
  double last_cmd_t = 0.0, sim_t0 = 0.0, battery = o.battery_percent, next_packet_t = 0.0;
  std::uint32_t nav_seq = 0, frame_no = 0;
  double last_packet_time = 0.0;  // s, drone time of the last navdata packet made
  double mission_t0 = -1.0;       // s, drone time the mission began (its first command that is not a hover)
  const std::vector<Push> pushes = missions::sorted_pushes(o.pushes);
  std::size_t next_push = 0;
  TruthState ground;
  ground.s(kX) = o.start_x;
  ground.s(kY) = o.start_y;
  ground.s(kPsi) = o.start_yaw;
  TruthState truth = ground;

  // One AT datagram; returns the largest navdata sequence a COLIBRI_SYNC in it names (0: none).
  double te = 0.0;  // s, emulator (drone) clock of the current step
  auto handle_datagram = [&](const std::vector<std::uint8_t>& d) {
    std::uint32_t synced = 0;
    const AtParse parsed = parse_at(std::string_view(reinterpret_cast<const char*>(d.data()), d.size()));
    st.at_errors += parsed.errors.size();
    for (const AtCommand& c : parsed.commands) {
      ++st.at_commands;
      if (!sequence.accept(c.sequence)) {  // the drone ignores it, and its watchdog does not see it
        ++st.at_out_of_sequence;
        continue;
      }
      last_cmd_t = te;
      watchdog = false;
      try {
        if (c.name == "REF") {
          const auto v = static_cast<std::uint32_t>(c.int_arg(0));
          const bool em = (v & kRefEmergency) != 0;
          if (em && !emergency_bit) {  // the bit toggles the emergency state on its rising edge
            if (phase == Phase::kEmergency) phase = Phase::kLanded;
            else if (phase != Phase::kLanded) phase = Phase::kEmergency, ground = truth, ground.s(kZ) = 0.0, truth = ground;
          }
          emergency_bit = em;
          const bool up = (v & kRefTakeOff) != 0;
          if (up && phase == Phase::kLanded && battery > 5.0) {
            TruthState s0 = ground;
            s0.s(kZ) = 0.05;
            sim.reset(s0);
            sim_t0 = te;
            phase = Phase::kTakingOff;
            ++st.take_offs;
          } else if (!up && (phase == Phase::kFlying || phase == Phase::kTakingOff)) {
            phase = Phase::kLanding;
          }
        } else if (c.name == "PCMD" || c.name == "PCMD_MAG") {
          const PcmdCommand pc = read_pcmd(c);
          u_cmd = command_from_pcmd(pc.p);
          cmd_hover = pc.hover;
          // The mission's clock starts with the first command flown on: it answers the last packet.
          if (!pc.hover && phase == Phase::kFlying && mission_t0 < 0.0) mission_t0 = last_packet_time;
        } else if (c.name == "CONFIG") {
          if (c.args.size() >= 2 && c.args[0] == "general:navdata_demo") demo_mode = c.args[1] == "TRUE";
          bootstrap = false;
          ack = true;
        } else if (c.name == "CTRL") {
          if (c.int_arg(0) == 5) ack = false;
        } else if (c.name == "COLIBRI_SYNC") {
          synced = std::max(synced, static_cast<std::uint32_t>(c.int_arg(0)));
        }
      } catch (const InputError&) {
        ++st.at_errors;
      }
    }
    return synced;
  };

  const double dt = sim.dt();
  const auto t_start = std::chrono::steady_clock::now();
  for (std::int64_t k = 0; !stop.load(); ++k) {
    te = static_cast<double>(k) * dt;
    if (o.duration_s > 0.0 && te >= o.duration_s) break;
    if (!o.lockstep) {
      std::this_thread::sleep_until(t_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(te)));
    } else {
      // No client, no time: wait for a wake-up packet.
      for (Endpoint from; !client && !stop.load();)
        if (nav_sock.receive(0.05, &from)) client = from;
      if (stop.load()) break;
    }

    // Commands: in real time, whatever came since the last step; in lockstep they came in answer
    // to the last navdata packet, read at the end of the step that sent it.
    if (!o.lockstep)
      while (auto d = at_sock.receive(0.0)) handle_datagram(*d);
    Endpoint from;
    while (nav_sock.receive(0.0, &from)) client = from;  // the wake-up packet names the client
    if (video_listen && !video) video = video_listen->accept(0.0);

    // The drone's own watchdog: no command for a while, hover; for longer, land.
    if ((phase == Phase::kFlying || phase == Phase::kTakingOff) && te - last_cmd_t > o.watchdog_hover_s) {
      if (!watchdog) ++st.watchdog_hovers;
      watchdog = true;
      if (te - last_cmd_t > o.watchdog_hover_s + o.watchdog_land_s) {
        phase = Phase::kLanding;
        ++st.watchdog_landings;
      }
    }

    // Physics.
    std::optional<NavSample> nav;
    std::optional<sim::CameraFrame> frame;
    Vec4 u_applied = Vec4::Zero();
    if (phase == Phase::kLanded || phase == Phase::kEmergency) {
      truth = ground;
      NavSample n;
      n.t = te + dt - sim_t0;  // a step's packet has the time at its end, flying or not
      n.yaw = ground.s(kPsi);
      nav = n;
    } else {
      Vec4 u = Vec4::Zero();
      if (phase == Phase::kTakingOff) u(2) = kClimb;
      else if (phase == Phase::kLanding) u(2) = kDescent;
      else if (!cmd_hover && !watchdog) u = u_cmd;
      sim::SimOutput out = sim.step(u);
      u_applied = u;
      for (; mission_t0 >= 0.0 && next_push < pushes.size() && mission_t0 + pushes[next_push].t <= sim_t0 + out.t + 1e-9; ++next_push)
        sim.push(pushes[next_push].dv_w);
      truth = sim.truth();
      nav = out.nav;
      if (out.frame) frame = std::move(out.frame);
      if (phase == Phase::kTakingOff && truth.s(kZ) >= kTakeOffHeight) phase = Phase::kFlying;
      if (phase == Phase::kLanding && truth.s(kZ) <= 0.05) {
        phase = Phase::kLanded;
        ground = truth;
        ground.s(kZ) = 0.0;
        ++st.landings;
      }
      battery = std::max(0.0, battery - o.battery_drain_per_s * dt);
    }

    // Video.
    const bool frozen = te >= o.faults.video_freeze_from_s && te < o.faults.video_freeze_to_s;
    if (frame && video && !frozen) {
      if (!encoder) encoder.emplace(cam.width, cam.height, 30);
      bool idr = false;
      PaveFrame pf;
      pf.version = 2;
      pf.codec = kPaveCodecH264;
      pf.payload = encoder->encode(frame->bgr, &idr);
      pf.encoded_width = pf.display_width = static_cast<std::uint16_t>(cam.width);
      pf.encoded_height = pf.display_height = static_cast<std::uint16_t>(cam.height);
      pf.frame_number = frame_no + 1;
      pf.timestamp_ms = static_cast<std::uint32_t>(std::llround(1e3 * (sim_t0 + frame->t_capture)));
      pf.frame_type = idr ? kPaveFrameIdr : 3;
      pf.total_chunks = 1;
      if (!pf.payload.empty()) {
        if (video->send_all(encode_pave(pf))) ++st.frames_sent, ++frame_no;
        else video.reset(), encoder.reset();  // the client went away; a new one starts at an IDR frame
      }
    }

    // Navdata (after the step's video frame, whose number it carries), through the injected faults.
    const Faults& f = o.faults;
    const bool silent = te >= f.navdata_silent_from_s && te < f.navdata_silent_to_s;
    const bool in_burst = f.burst_every_s > 0.0 && std::fmod(te, f.burst_every_s) >= f.burst_every_s - f.burst_s;
    const double period = demo_mode ? 1.0 / 15.0 : (in_burst ? 1.0 / f.burst_rate_hz : 0.0);
    if (nav && client && !silent && te + 1e-9 >= next_packet_t) {
      next_packet_t = te + period;
      NavdataContent c;
      c.sequence = ++nav_seq;
      const bool flying = phase == Phase::kTakingOff || phase == Phase::kFlying || phase == Phase::kLanding;
      c.state = (flying ? kStateFlying : 0u) | (demo_mode ? kStateNavdataDemo : 0u) | (bootstrap ? kStateBootstrap : 0u) |
                (ack ? kStateCommandAck : 0u) | (watchdog ? kStateComWatchdog : 0u) | (battery < 20.0 ? kStateLowBattery : 0u) |
                (phase == Phase::kEmergency ? kStateEmergency : 0u) | (o.video ? kStateVideoEnabled : 0u);
      c.demo = demo_from_nav_sample(*nav);
      c.demo.control_state = control_state(phase, cmd_hover || watchdog);
      c.demo.battery_percent = static_cast<std::uint32_t>(battery);
      c.demo.num_frames = frame_no;
      c.drone_time_s = sim_t0 + nav->t;
      last_packet_time = c.drone_time_s;
      c.battery_mv = static_cast<std::uint32_t>(9000 + 33 * battery);
      std::vector<std::uint8_t> b = encode_navdata(c);
      if (truth_log) {
        LogRow r;
        r.t = c.drone_time_s;
        r.u = u_applied;
        r.nav = *nav;
        r.nav.t = r.t;
        r.has_gt = true;
        r.gt = truth.s;
        truth_log->write(r);
      }
      if (unit(rng) < f.navdata_corrupt) b[16 + static_cast<std::size_t>(unit(rng) * static_cast<double>(b.size() - 24))] ^= 0x5A;
      if (unit(rng) < f.navdata_loss) {
        ++st.navdata_dropped;
      } else {
        Pending pk{te + f.navdata_latency_s + f.navdata_jitter_s * unit(rng), std::move(b), c.sequence};
        if (held) {
          out_q.push_back(std::move(pk));
          out_q.push_back(std::move(*held));
          held.reset();
        } else if (unit(rng) < f.navdata_reorder) {
          held = std::move(pk);
        } else {
          out_q.push_back(std::move(pk));
        }
      }
    }
    std::uint32_t awaited = 0;  // the packet sent last this step
    for (auto it = out_q.begin(); it != out_q.end();) {
      if (it->due <= te + 1e-9 && client) {
        nav_sock.send_to(*client, it->bytes);
        ++st.navdata_sent;
        awaited = it->sequence;
        it = out_q.erase(it);
      } else {
        ++it;
      }
    }

    // Lockstep: the client's answer to this step's packet, up to its sync, acts before the next
    // step. No sync for lockstep_timeout_s: the client has gone (the next wake-up brings one back).
    if (o.lockstep && awaited > 0) {
      te = static_cast<double>(k + 1) * dt;  // they act from the next step, as in real time: its time
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                                   std::chrono::duration<double>(o.lockstep_timeout_s));
      for (std::uint32_t synced = 0; synced < awaited && !stop.load();) {
        if (auto d = at_sock.receive(0.05)) synced = std::max(synced, handle_datagram(*d));
        else if (std::chrono::steady_clock::now() > give_up) {
          client.reset();
          video.reset();
          encoder.reset();
          break;
        }
      }
    }

  }
  if (truth_log) truth_log->close();
  return st;
}

}  // namespace colibri::emulator
