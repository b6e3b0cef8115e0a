// `colibri simulate`: the bundled simulator: missions through the whole runtime, excitation flights, rendered images.
#include "commands.hpp"

#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "colibri/calibration/calibrate.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/core/flight_log.hpp"
#include "colibri/flight/runtime.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/sim/camera.hpp"
#include "colibri/sim/excite.hpp"
#include "colibri/sim/plant.hpp"
#include "colibri/sim/replay.hpp"
#include "colibri/sim/simulator.hpp"
#include "colibri/simflight/simulate.hpp"
#include "view_session.hpp"

namespace colibri::apps {
namespace {

std::string excite_summary_text(const sim::ExciteSummary& s, const std::string& out, const char* plant) {
  std::ostringstream o;
  o << "flight           " << out << " (plant " << plant << ")\n";
  o << "duration         " << fmt(s.duration_s, 2) << " s, " << s.rows << " navdata rows\n";
  o << "navdata lost     " << s.packets_lost << " of " << s.packets_sent << " packets ("
    << fmt(100.0 * static_cast<double>(s.packets_lost) / static_cast<double>(std::max<std::uint64_t>(1, s.packets_sent)), 2)
    << " %)\n";
  o << "visual fixes     " << s.fixes << " (" << fmt(static_cast<double>(s.fixes) / std::max(1e-9, s.duration_s), 1)
    << " per s)\n";
  o << "true x range     " << fmt(s.min_w(0), 2) << " .. " << fmt(s.max_w(0), 2) << " m\n";
  o << "true y range     " << fmt(s.min_w(1), 2) << " .. " << fmt(s.max_w(1), 2) << " m\n";
  o << "true z range     " << fmt(s.min_w(2), 2) << " .. " << fmt(s.max_w(2), 2) << " m\n";
  o << "command rms      u_vx " << fmt(s.u_rms(0)) << "  u_vy " << fmt(s.u_rms(1)) << "  u_z " << fmt(s.u_rms(2))
    << "  u_yaw " << fmt(s.u_rms(3)) << "\n";
  o << "dead reckoning   " << fmt(s.dead_reckoning_error_m, 3) << " m off the truth at the end\n";
  return o.str();
}

struct ExciteArgs {
  std::string plant = "ardrone";
  double duration = 180.0;
  std::uint64_t seed = 1;
  std::string out;
  std::string params;
  double amplitude = 0.4;
  bool no_wind = false;
  double navdata_rate = 0.0;
  // --pilot runtime: the flight runtime holds the excite mission on its estimate.
  std::string pilot = "truth";
  double hold_gain = flight::ExcitationOptions{}.hold_gain;
  bool geometric = false;
  std::vector<double> vision_off, box;
};

// --vision-off FROM,TO as the window of mission time the mark is hidden; none when not given.
std::optional<flight::TimeWindow> hidden_window(const std::vector<double>& v) {
  if (v.empty()) return std::nullopt;
  if (!(v[1] > v[0])) throw InputError("--vision-off: TO must be after FROM");
  return flight::TimeWindow{v[0], v[1]};
}

// --navdata-rate HZ (when given) into p's simulator; the sim section is required either way.
void set_navdata_rate(Params& p, double hz) {
  sim::SimParams s = sim::sim_params(p, "simulate excite");
  if (hz <= 0.0) return;
  s.navdata.rate = hz;
  sim::set_sim_params(p, s);
}

// `simulate excite --pilot runtime`: `fly excite` in the simulator, through the whole runtime.
void run_runtime_excite(const ExciteArgs& a, bool amplitude_given) {
  Params p = load_params(a.params);
  set_navdata_rate(p, a.navdata_rate);
  const auto mission = missions::builtin("excite");
  flight::FlightOptions fo;
  fo.duration_s = a.duration;
  flight::ExcitationOptions eo;
  if (amplitude_given) eo.amplitude = a.amplitude;
  eo.hold_gain = a.hold_gain;
  eo.seed = sim::derive_seed(a.seed, sim::Source::kExcitation);
  fo.excitation = eo;
  fo.vision_off = hidden_window(a.vision_off);
  fo.safety.box = checked_box(a.box, *mission, fo.duration_s, "not flown");
  fo.validate();
  simflight::SimulateOptions so;
  so.plant = a.plant;
  so.seed = a.seed;
  so.wind = !a.no_wind;
  so.render = !a.geometric;
  ensure_parent_dir(a.out);
  LogWriter w(a.out, flight::flight_log_groups());
  simflight::SimLanding landing;
  const auto sum = simflight::simulate_mission(p, *mission, so, fo, &w, &landing);
  w.close();
  std::cout << "flew excite for " << fmt(sum.flown_s, 1) << " s on the runtime's hold: " << sum.cycles << " cycles, "
            << sum.filter.fixes << " visual fixes, " << sum.safety_hovers << " cycles of safety hover; wrote " << a.out << "\n";
  std::cout << excitation_text(sum, a.out) << "\n";
  if (fo.safety.box)
    std::cout << "the truth " << (landing.outside_box_m > 0.0 ? "went " + fmt(landing.outside_box_m, 2) + " m outside" : std::string("stayed inside"))
              << " the box\n";
  if (sum.end_cause != flight::EndCause::kCompleted && sum.end_cause != flight::EndCause::kLinkEnded)
    throw CommandExit{exit_status(sum.end_cause), "ended early: " + sum.end_reason};
}

sim::ExciteSummary run_excite(const ExciteArgs& a) {
  const sim::PlantKind kind = sim::parse_plant(a.plant);
  Params p = load_params(a.params);
  set_navdata_rate(p, a.navdata_rate);
  sim::ExciteOptions eo;
  eo.duration_s = a.duration;
  eo.amplitude = a.amplitude;
  eo.validate();
  sim::SimOptions so;
  so.plant = kind;
  so.seed = a.seed;
  so.wind = !a.no_wind;
  sim::Simulator simulator(p, so);
  ensure_parent_dir(a.out);
  LogWriter w(a.out, sim::excitation_log_groups());
  const auto sum = sim::fly_excitation(simulator, eo, a.seed, w);
  w.close();
  return sum;
}

void add_excite_flags(CLI::App* c, ExciteArgs& a, bool out_required) {
  c->add_option("--plant", a.plant, "linear (eq. (3) exactly) or ardrone (firmware loops)")
      ->capture_default_str();
  c->add_option("--duration", a.duration, "flight length, s")->capture_default_str();
  c->add_option("--seed", a.seed, "master seed of every noise source")->capture_default_str();
  auto* o = c->add_option("--out", a.out, "flight log to write (CSV, docs/formats.md)");
  if (out_required) o->required();
  c->add_option("--params", a.params, "parameter file (default: colibri params defaults)");
  c->add_option("--amplitude", a.amplitude, "peak excitation per command channel, in (0, 1]")->capture_default_str();
  c->add_flag("--no-wind", a.no_wind, "still air (no mean wind, no gusts)");
  c->add_option("--navdata-rate", a.navdata_rate, "override sim.navdata.rate, Hz (200 full mode, 15 demo mode)");
  c->add_option("--pilot", a.pilot, "truth (a pilot that sees the truth holds the room) or runtime (fly excite: the runtime's "
                                    "controller holds the excite mission on its estimate)")
      ->capture_default_str();
  c->add_option("--hold-gain", a.hold_gain, "runtime pilot: the hold's stiffness against the controller's, in (0, 2]")->capture_default_str();
  c->add_flag("--geometric", a.geometric, "runtime pilot: the simulator's geometric fixes, no rendering (fast)");
  c->add_option("--vision-off", a.vision_off, "runtime pilot: hide the mark from FROM to TO s of mission time")->expected(2)->delimiter(',');
  add_box_option(c, a.box);
}

struct ReplayArgs {
  std::string log, out, params, plant = "ardrone";
  std::uint64_t seed = 1;
  bool no_wind = false;
};

// The log's commands, with the line of each row for messages. A tail of rows without a command
// (the landing of a flight `fly` logged) is left out; a row without one before others is an error.
struct LoggedCommands {
  std::vector<sim::RecordedCommand> commands;
  LogRow first;
  double end_t = 0.0;
  std::size_t tail_left_out = 0;
};

LoggedCommands read_commands(const std::string& path) {
  LogReader reader(path);
  LoggedCommands c;
  LogRow row;
  std::size_t rows = 0, gap_line = 0;
  while (reader.next(row)) {
    if (!row.has_nav) continue;
    if (rows++ == 0) c.first = row;
    if (!row.has_u) {
      if (!gap_line) gap_line = reader.line();
      ++c.tail_left_out;
      continue;
    }
    if (gap_line)
      throw InputError(path + ":" + std::to_string(gap_line) + ": column 'u_vx': no command in this row, and rows with "
                       "commands follow (simulate replay flies the log's commands; only a tail without them is left out)");
    c.commands.push_back({row.t, row.u, row.has_link && row.state == "hovering"});
    c.end_t = row.t;
  }
  if (rows == 0) throw InputError(path + ": no navdata rows to replay");
  if (c.commands.empty())
    throw InputError(path + ":2: column 'u_vx': no command in any row (a log without commands cannot be replayed; a "
                     "column map can give zero commands where they are known to be zero)");
  return c;
}

struct SimulateCommands {
  std::string cmdline;
  CLI::App* simulate = nullptr;
  std::string mission_name, fly_params, fly_out;
  simflight::SimulateOptions fly_sim;
  flight::FlightOptions fly_opt;
  bool fly_no_wind = false, no_gate = false, no_late = false, no_model = false, no_heading = false, geometric = false, no_cancel = false;
  std::string delay_comp = "vertical";
  std::vector<double> vision_off, box;
  ViewFlags view;
  ExciteArgs ex;
  CLI::App* excite = nullptr;
  ReplayArgs rp;
  CLI::App* replay = nullptr;
  std::vector<std::string> cal_hovers, cal_pulses;
  std::string cal_params, cal_seeds = "1-5", cal_plant = "ardrone", cal_markdown;
  CLI::App* calibrate = nullptr;
  std::vector<double> pose;
  std::string render_out, render_params;
  std::uint64_t render_seed = 1;
  CLI::App* render = nullptr;
  void add(CLI::App& app);
  void add_fly(CLI::App& app);
  void add_excite();
  void add_replay();
  void add_calibrate();
  void add_render();
};

void SimulateCommands::add(CLI::App& app) {
  add_fly(app);
  add_excite();
  add_replay();
  add_calibrate();
  add_render();
}

// `simulate MISSION`: the whole runtime against the simulator.
void SimulateCommands::add_fly(CLI::App& app) {
  simulate = app.add_subcommand("simulate", "Fly the bundled simulator (docs/simulator.md)");
  simulate->require_subcommand(0, 1);
  simulate->add_option("MISSION", mission_name,
                       "fly a mission through the whole runtime: hover, waypoints, circle, eight, or a mission file "
                       "(docs/missions.md)");
  simulate->add_option("--params", fly_params, "parameter file (default: colibri params defaults)");
  simulate->add_option("--seed", fly_sim.seed, "master seed of every noise source")->capture_default_str();
  simulate->add_option("--out", fly_out, "flight log to write (CSV, every column group)");
  simulate->add_option("--duration", fly_opt.duration_s, "mission time flown, s (default: the mission's length)");
  simulate->add_option("--plant", fly_sim.plant, "linear or ardrone")->capture_default_str();
  simulate->add_flag("--no-wind", fly_no_wind, "still air");
  simulate->add_flag("--no-gate", no_gate, "fuse every visual fix (no chi-square gate)");
  simulate->add_flag("--no-late-fusion", no_late, "fuse fixes as if captured now (the paper)");
  simulate->add_flag("--no-model-prediction", no_model, "constant-velocity prediction (the paper's eq. (6))");
  add_flight_mode(simulate, delay_comp, no_cancel);
  simulate->add_flag("--no-heading-bias", no_heading, "navdata yaw as reported, not corrected from the mark's heading (the paper)");
  simulate->add_flag("--geometric", geometric, "no rendering: the simulator's geometric fixes instead of the marker vision (fast)");
  simulate->add_option("--vision-off", vision_off, "hide the mark from FROM to TO s of mission time")->expected(2)->delimiter(',');
  add_box_option(simulate, box);
  add_view_options(simulate, view);
  simulate->callback([&] {
    if (!simulate->get_subcommands().empty()) return;
    if (mission_name.empty()) throw InputError("simulate: name a MISSION (hover, waypoints, circle, eight or a file) or a subcommand");
    if (fly_out.empty()) throw InputError("simulate " + mission_name + ": --out FLIGHT.csv is required");
    const Params p = load_params(fly_params);
    const auto mission = missions::load(mission_name);
    if (simulate->count("--duration") == 0) fly_opt.duration_s = mission->duration();
    fly_sim.wind = !fly_no_wind;
    fly_opt.estimator.filter.gate = !no_gate;
    fly_opt.estimator.filter.late_fusion = !no_late;
    fly_opt.estimator.filter.model_prediction = !no_model;
    fly_opt.delay_compensation = flight::parse_delay_compensation(delay_comp);
    fly_opt.estimator.heading_bias = !no_heading;
    fly_opt.cancel_disturbance = !no_cancel;
    fly_sim.render = !geometric;
    fly_opt.vision_off = hidden_window(vision_off);
    fly_opt.safety.box = checked_box(box, *mission, fly_opt.duration_s, "not flown");
    ensure_parent_dir(fly_out);
    ViewSession vs(view, mission_view_info("simulate " + mission->name(), "simulate", p, *mission, fly_opt.duration_s,
                                           fly_opt.safety.box, true, fly_sim.render));
    fly_sim.realtime = vs.on();  // a flight watched is flown as a drone flies it
    fly_opt.watch = vs.feed();
    fly_opt.image_watch = vs.feed();
    LogWriter w(fly_out, flight::flight_log_groups());
    simflight::SimLanding landing;
    const auto sum = simflight::simulate_mission(p, *mission, fly_sim, fly_opt, &w, &landing);
    w.close();
    std::cout << "flew " << mission->name() << " for " << fmt(sum.cycles ? sum.flown_s : 0.0, 1) << " s: " << sum.cycles << " cycles, "
              << sum.filter.fixes << " visual fixes (" << sum.filter.fixes_rejected << " gated out), " << sum.saturated
              << " cycles saturated, " << sum.safety_hovers << " safety hovers";
    if (fly_sim.render)
      std::cout << "; " << sum.images << " images, " << sum.bad_observations << " without a fix, " << sum.windowed
                << " fixed in the tracking window";
    std::cout << "; wrote " << fly_out << "\n";
    if (sum.end_cause != flight::EndCause::kLinkEnded) {
      std::cout << (landing.landed ? "landed " : "not landed within ") << fmt(landing.duration_s, 1) << " s after the land command, "
                << fmt((landing.touchdown_w - landing.start_w).norm(), 2) << " m from where it began"
                << (sum.brake_s > 0.0 ? " (braked " + fmt(sum.brake_s, 2) + " s before)" : std::string());
      if (fly_opt.safety.box)
        std::cout << "; the truth " << (landing.outside_box_m > 0.0 ? "went " + fmt(landing.outside_box_m, 2) + " m outside" : std::string("stayed inside"))
                  << " the box";
      std::cout << "\n";
    }
    if (sum.nees.n > 0) {
      // The filter against the truth (docs/runtime.md): the estimate's error in units of its own P.
      std::cout << "filter against the truth: NEES mean " << fmt(sum.nees.mean, 2) << " over " << sum.nees.n
                << " samples a second apart (95 % band " << fmt(sum.nees.mean_lo, 2) << "-" << fmt(sum.nees.mean_hi, 2)
                << "); per state, error^2 / variance:";
      const char* names[8] = {"x", "y", "z", "yaw", "vx", "vy", "vz", "yaw rate"};
      for (int i = 0; i < 8; ++i) std::cout << " " << names[i] << " " << fmt(sum.nees_per_state(i), 2);
      std::cout << "\n";
    }
    std::cout.flush();
    vs.linger();
    // An early end says so, with the status `fly` would give.
    if (sum.end_cause != flight::EndCause::kCompleted) throw CommandExit{exit_status(sum.end_cause), "ended early: " + sum.end_reason};
  });
}

void SimulateCommands::add_excite() {
  excite = simulate->add_subcommand("excite", "Identification flight: a pilot holds the room, excitation on all four commands");
  add_excite_flags(excite, ex, true);
  excite->callback([&] {
    if (ex.pilot == "runtime") return run_runtime_excite(ex, excite->count("--amplitude") > 0);
    if (ex.pilot != "truth") throw InputError("--pilot: unknown value \"" + ex.pilot + "\" (expected truth or runtime)");
    for (const char* o : {"--hold-gain", "--geometric", "--vision-off", "--box"})
      if (excite->count(o) > 0) throw InputError(std::string(o) + ": only with --pilot runtime");
    const auto sum = run_excite(ex);
    std::cout << excite_summary_text(sum, ex.out, ex.plant.c_str());
    if (sim::parse_plant(ex.plant) == sim::PlantKind::kArdrone) {
      // What identifying this flight should find on z and yaw (docs/ident.md, "Against the plant").
      const sim::ExactVerticalYaw k = sim::exact_vertical_yaw(sim::sim_params(load_params(ex.params), "simulate excite").ardrone);
      std::cout << "plant z, yaw     K5 " << fmt(k.k5, 4) << "  K6 " << fmt(k.k6, 4) << "  K7 " << fmt(k.k7, 4) << "  K8 " << fmt(k.k8, 4)
                << ", delays " << fmt(k.delay_z_s) << " s and " << fmt(k.delay_yaw_s) << " s (first-order loops: exact)\n";
    }
  });
}

void SimulateCommands::add_replay() {
  replay = simulate->add_subcommand("replay", "Fly a log's commands at their times from its first state: the simulator against a real flight");
  replay->add_option("LOG", rp.log, "flight log with commands (u_*)")->required();
  replay->add_option("--out", rp.out, "flight log to write, with the simulator's truth (gt_*)")->required();
  replay->add_option("--params", rp.params, "parameter file (default: colibri params defaults)");
  replay->add_option("--plant", rp.plant, "linear or ardrone")->capture_default_str();
  replay->add_option("--seed", rp.seed, "master seed of every noise source")->capture_default_str();
  replay->add_flag("--no-wind", rp.no_wind, "still air");
  replay->callback([&] {
    const LoggedCommands c = read_commands(rp.log);
    sim::SimOptions so;
    so.plant = sim::parse_plant(rp.plant);
    so.seed = rp.seed;
    so.wind = !rp.no_wind;
    sim::Simulator simulator(load_params(rp.params), so);
    ensure_parent_dir(rp.out);
    LogWriter w(rp.out, sim::replay_log_groups());
    const sim::ReplaySummary sum = sim::fly_replay(simulator, c.commands, sim::start_state(c.first), c.end_t,
                                                         [&](const LogRow& r) { w.write(r); });
    w.close();
    std::cout << "replayed " << c.commands.size() << " commanded rows of " << rp.log << " (" << fmt(sum.t0, 3) << "-"
              << fmt(c.end_t, 3) << " s" << (c.first.has_gt ? ", from its truth" : ", from its navdata") << ")";
    if (c.tail_left_out) std::cout << ", " << c.tail_left_out << " rows without a command at the end left out";
    std::cout << "; plant " << rp.plant << ", seed " << rp.seed << ": " << sum.rows << " navdata rows; wrote " << rp.out << "\n";
  });
}

void SimulateCommands::add_calibrate() {
  calibrate = simulate->add_subcommand(
      "calibrate", "Hold the simulator against real flights: each statistic on the real logs and on simulated ones");
  calibrate->add_option("--hover", cal_hovers, "real hover flights with ground truth (flight logs, gt_*)");
  calibrate->add_option("--pulse", cal_pulses, "real single-axis pulse runs with commands and ground truth");
  calibrate->add_option("--params", cal_params, "parameter file of the simulator (default: colibri params defaults)");
  calibrate->add_option("--seeds", cal_seeds, "simulated flights per real one: A-B or a comma list")->capture_default_str();
  calibrate->add_option("--plant", cal_plant, "linear or ardrone")->capture_default_str();
  calibrate->add_option("--markdown", cal_markdown, "also write the table (Markdown) to this file");
  calibrate->callback([&] {
    calibration::CalibrationOptions o;
    o.seeds = parse_seeds(cal_seeds);
    o.plant = cal_plant;
    sim::parse_plant(cal_plant);
    std::vector<FlightLog> hovers, pulses;
    for (const auto& f : cal_hovers) hovers.push_back(read_log(f));
    for (const auto& f : cal_pulses) pulses.push_back(read_log(f));
    const calibration::Calibration c = calibration::calibrate(load_params(cal_params), hovers, pulses, o);
    const std::string table = calibration::markdown(c);
    std::cout << table;
    std::size_t outside = 0;
    for (const auto& s : c.rows) outside += s.inside() ? 0 : 1;
    std::cout << outside << " of " << c.rows.size() << " statistics outside their band\n";
    if (!cal_markdown.empty()) {
      ensure_parent_dir(cal_markdown);
      write_file_atomic(cal_markdown, table);
    }
  });
}

void SimulateCommands::add_render() {
  render = simulate->add_subcommand("render", "Render one front-camera image of the mark from a pose");
  render->add_option("--pose", pose, "x,y,z,roll,pitch,yaw of the drone (m, rad, world frame)")
      ->required()
      ->delimiter(',')
      ->expected(6);
  render->add_option("--out", render_out, "image to write (PNG)")->required();
  render->add_option("--params", render_params, "parameter file (default: colibri params defaults)");
  render->add_option("--seed", render_seed, "seed of the image noise")->capture_default_str();
  render->callback([&] {
    Params p = load_params(render_params);
    const auto& cam = require_section(p.camera, p, "camera", "simulate render");
    const auto& mark = require_section(p.marker, p, "marker", "simulate render");
    const sim::SimParams s = sim::sim_params(p, "simulate render");
    TruthState t;
    t.s << pose[0], pose[1], pose[2], pose[5], 0, 0, 0, 0;
    t.roll = pose[3];
    t.pitch = pose[4];
    sim::MarkRenderer r(cam, mark, s.camera, sim::derive_seed(render_seed, sim::Source::kCameraImage));
    const auto f = r.render(0.0, t);
    ensure_parent_dir(render_out);
    std::vector<uchar> png;
    if (!cv::imencode(".png", f.bgr, png)) throw std::runtime_error("PNG encoding failed");
    write_file_atomic(render_out, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
    std::cout << render_out << ": " << f.visibility.count << " of 4 blobs in view";
    for (std::size_t i = 0; i < 4; ++i)
      if (f.visibility.seen[i])
        std::cout << "; blob " << i << " at (" << fmt(f.visibility.centre_px[i](0), 1) << ", "
                  << fmt(f.visibility.centre_px[i](1), 1) << ") px";
    std::cout << "\n";
  });
}

}  // namespace

std::shared_ptr<void> add_simulate_commands(CLI::App& app, const std::string& cmdline) { return make_group<SimulateCommands>(app, cmdline); }

}  // namespace colibri::apps
