// Subcommand definitions: parse flags, load files, call a library function, write the result.
#include "colibri/apps/cli.hpp"

#include <CLI/CLI.hpp>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <span>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "colibri/apps/marker_svg.hpp"
#include "colibri/emulator/emulator.hpp"
#include "colibri/flight/ardrone_link.hpp"
#include "colibri/capture/capture.hpp"
#include "colibri/ardrone/navdata.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/core/flight_log.hpp"
#include "colibri/core/params.hpp"
#include "colibri/report/demo_report.hpp"
#include "colibri/report/flight_figures.hpp"
#include "colibri/report/flight_report.hpp"
#include "colibri/flight/runtime.hpp"
#include "colibri/simflight/simulate.hpp"
#include "colibri/ident/identify.hpp"
#include "colibri/report/ident_report.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/tuning/filter_tuning.hpp"
#include "colibri/tuning/gain_tuning.hpp"
#include "colibri/vision/marker.hpp"
#include "colibri/sim/excite.hpp"
#include "colibri/sim/simulator.hpp"

namespace colibri::apps {
namespace {

std::string command_line(int argc, char** argv) {
  std::string s = "colibri";
  for (int i = 1; i < argc; ++i) {
    s += ' ';
    s += argv[i];
  }
  return s;
}

Params load_params(const std::string& path) { return path.empty() ? default_params() : read_params(path); }

void ensure_parent_dir(const std::filesystem::path& out) {
  if (out.has_parent_path() && !std::filesystem::exists(out.parent_path()))
    throw InputError(out.string() + ": directory " + out.parent_path().string() + " does not exist");
}

// A JSON string literal (quotes, backslashes and control characters escaped).
std::string json_string(const std::string& v) {
  std::string o = "\"";
  for (const char ch : v) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      o += '\\';
      o += ch;
    } else if (c < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else {
      o += ch;
    }
  }
  return o + "\"";
}

// A fresh `meta` for a parameter file this command writes: its time, command line and inputs.
MetaParams new_meta(const std::string& command, std::vector<InputRecord> inputs) {
  MetaParams m;
  m.created = utc_timestamp_now();
  m.command = command;
  m.inputs = std::move(inputs);
  return m;
}

// The figures every tuner records: candidates tried and the objective before and after.
void add_tuning_figures(MetaParams& m, int evaluations, double cost_before, double cost_after) {
  m.figures.emplace_back("tune_evaluations", evaluations);
  m.figures.emplace_back("tune_cost_before", cost_before);
  m.figures.emplace_back("tune_cost_after", cost_after);
}

// "1-4" or "1,3,7".
std::vector<std::uint64_t> parse_seeds(const std::string& s) {
  std::vector<std::uint64_t> out;
  auto num = [&](const std::string& t) {
    if (t.empty() || t.find_first_not_of("0123456789") != std::string::npos)
      throw InputError("--seeds: \"" + s + "\" is not A-B or a comma list of seeds");
    return std::stoull(t);
  };
  const auto dash = s.find('-');
  if (dash != std::string::npos) {
    const auto a = num(s.substr(0, dash)), b = num(s.substr(dash + 1));
    if (b < a || b - a > 1000) throw InputError("--seeds: bad range \"" + s + "\"");
    for (auto k = a; k <= b; ++k) out.push_back(k);
  } else {
    std::stringstream ss(s);
    for (std::string t; std::getline(ss, t, ',');) out.push_back(num(t));
  }
  if (out.empty()) throw InputError("--seeds: no seeds in \"" + s + "\"");
  return out;
}

std::string fmt(double v, int prec = 3) { return format_fixed(v, prec); }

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
};

sim::ExciteSummary run_excite(const ExciteArgs& a) {
  const sim::PlantKind kind = sim::parse_plant(a.plant);
  Params p = load_params(a.params);
  require_section(p.sim, p, "sim", "simulate excite");
  if (a.navdata_rate > 0.0) p.sim->navdata.rate = a.navdata_rate;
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
}

// When the demo began: its progress lines show the time since.
std::chrono::steady_clock::time_point demo_start = std::chrono::steady_clock::now();

// "demo [m:ss]: ", the demo's progress prefix.
std::string demo_prefix() {
  const auto s = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::steady_clock::now() - demo_start).count();
  char b[32];
  std::snprintf(b, sizeof b, "demo [%lld:%02lld]: ", static_cast<long long>(s / 60), static_cast<long long>(s % 60));
  return b;
}

// Runs one colibri command line as if typed (the demo chains the real commands, not copies).
void run_step(const std::vector<std::string>& args) {
  std::vector<std::string> a{"colibri"};
  a.insert(a.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& x : a) argv.push_back(x.data());
  std::string line;
  for (const auto& x : a) line += (line.empty() ? "" : " ") + x;
  std::cerr << demo_prefix() << line << "\n";
  if (run(static_cast<int>(argv.size()), argv.data()) != 0) throw std::runtime_error("demo: step failed: " + line);
}

void run_demo(const std::string& dir_s, std::uint64_t seed, bool in_process, const std::string& cmdline) {
  demo_start = std::chrono::steady_clock::now();
  const std::filesystem::path dir(dir_s);
  std::filesystem::create_directories(dir);
  auto path = [&](const std::string& f) { return (dir / f).string(); };
  // 1. identification flights on the ardrone plant (one to fit, one held out)
  run_step({"simulate", "excite", "--plant", "ardrone", "--duration", "90", "--seed", "1", "--out", path("excite_train.csv")});
  run_step({"simulate", "excite", "--plant", "ardrone", "--duration", "60", "--seed", "2", "--out", path("excite_valid.csv")});
  // 2. identification, with the Fig. 2 report
  run_step({"ident", path("excite_train.csv"), "--validate", path("excite_valid.csv"), "--out", path("model.yaml"), "--report",
            path("ident")});
  // 3. tuning: the filter's noise from a flight's innovations (no truth needed), then the gains in
  // closed-loop simulation of the identified model (shorter flights and fewer candidates than the
  // command's defaults, to keep the demo within minutes)
  run_step({"simulate", "circle", "--params", path("model.yaml"), "--geometric", "--seed", "101", "--out", path("filter_flight.csv")});
  run_step({"tune", "filter", path("filter_flight.csv"), "--params", path("model.yaml"), "--objective", "nll", "--max-evals", "150",
            "--out", path("filter.yaml")});
  run_step({"tune", "gains", "--params", path("filter.yaml"), "--duration", "30", "--max-evals", "100", "--out", path("tuned.yaml")});
  // 4. the paper's four experiments with the tuned parameter file, each reported; the circle and
  // the eight also with the untuned one. Each flies `colibri fly` against the emulator in lockstep
  // (the AR.Drone's protocol on loopback: AT commands, navdata, H.264 video), the emulator's truth
  // then joined to the log; or, with in_process, `colibri simulate` (the same runtime, no protocol).
  const std::string seed_s = std::to_string(seed);
  auto fly_experiment = [&](const std::string& m, const std::string& params, const std::string& out) {
    if (in_process) {
      run_step({"simulate", m, "--params", params, "--seed", seed_s, "--out", path(out + ".csv")});
      return;
    }
    emulator::EmulatorOptions eo;
    eo.port_base = 31000 + static_cast<int>(::getpid() % 1000) * 3;
    eo.set_mission(*missions::builtin(m));
    eo.seed = seed;
    eo.lockstep = true;
    eo.truth_log = path(out + "_truth.csv");
    std::cerr << demo_prefix() << "colibri emulate --lockstep --mission " << m << " --seed " << seed_s << " --port-base " << eo.port_base
              << " --truth " << eo.truth_log << " (on a thread)\n";
    std::atomic<bool> stop{false};
    std::exception_ptr drone_failed, fly_failed;
    const Params ep = read_params(params);
    std::thread drone([&] {
      try {
        emulator::run_emulator(ep, eo, stop);
      } catch (...) {
        drone_failed = std::current_exception();
      }
    });
    try {
      run_step({"fly", m, "--params", params, "--drone", "127.0.0.1", "--port-base", std::to_string(eo.port_base), "--lockstep",
                "--out", path(out + "_link.csv")});
    } catch (...) {
      fly_failed = std::current_exception();
    }
    stop = true;
    drone.join();
    // The emulator's failure (a port taken, say) is the cause of the flight's.
    for (const std::exception_ptr& e : {drone_failed, fly_failed})
      if (e) std::rethrow_exception(e);
    run_step({"log", "add-truth", path(out + "_link.csv"), "--truth", eo.truth_log, "--out", path(out + ".csv")});
  };
  const std::vector<std::string> experiments = {"hover", "waypoints", "circle", "eight"};
  std::map<std::string, report::FlightFigures> figs;
  for (const auto& m : experiments) {
    fly_experiment(m, path("tuned.yaml"), m);
    run_step({"report", path(m + ".csv"), "--out", path(m)});
    figs[m] = report::analyse(read_log(path(m + ".csv")), 5.0);
  }
  for (const std::string m : {"circle", "eight"}) {
    fly_experiment(m, path("model.yaml"), m + "_untuned");
    figs[m + "_untuned"] = report::analyse(read_log(path(m + "_untuned.csv")), 5.0);
  }
  // 4. the report that joins them
  std::cout << report::write_demo_report(dir, figs, in_process, cmdline) << "report: " << (dir / "report.md").string() << "\n";
  std::cerr << demo_prefix() << "done\n";
}

}  // namespace

int run(int argc, char** argv) {
  CLI::App app{"colibri: identify, tune and fly velocity-commanded quadrotors (AR.Drone 2.0)", "colibri"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Print help for every subcommand");
  const std::string cmdline = command_line(argc, argv);

  // params
  auto* params = app.add_subcommand("params", "Parameter files (docs/formats.md)");
  params->require_subcommand(1);
  std::string defaults_out;
  auto* defaults = params->add_subcommand("defaults", "Print (or write) a complete default parameter file");
  defaults->add_option("--out", defaults_out, "write here (atomically) instead of printing");
  defaults->callback([&] {
    Params p = default_params();
    p.meta.created = utc_timestamp_now();
    p.meta.command = cmdline;
    if (defaults_out.empty()) std::cout << emit_params(p);
    else write_params(defaults_out, p);
  });
  std::string check_file;
  auto* pcheck = params->add_subcommand("check", "Validate a parameter file and list its sections");
  pcheck->add_option("FILE", check_file, "parameter file")->required();
  pcheck->callback([&] {
    const Params p = read_params(check_file);
    std::cout << check_file << ": valid " << p.meta.schema << "; sections:";
    if (p.model) std::cout << " model";
    if (p.filter) std::cout << " filter";
    if (p.controller) std::cout << " controller";
    if (p.camera) std::cout << " camera";
    if (p.marker) std::cout << " marker";
    if (p.sim) std::cout << " sim";
    std::cout << " meta\n";
  });

  // log
  auto* log = app.add_subcommand("log", "Flight logs (docs/formats.md)");
  log->require_subcommand(1);
  std::vector<std::string> log_files;
  auto* lcheck = log->add_subcommand("check", "Validate flight logs and print a summary of each");
  lcheck->add_option("FILE", log_files, "flight log(s)")->required();
  lcheck->callback([&] {
    for (const auto& f : log_files) {
      LogReader r(f);
      LogRow row;
      std::size_t n = 0;
      double t0 = 0, t1 = 0, max_gap = 0, prev = 0;
      std::size_t fixes = 0;
      while (r.next(row)) {
        if (n == 0) t0 = row.t;
        else max_gap = std::max(max_gap, row.t - prev);
        prev = t1 = row.t;
        fixes += row.has_vis ? 1 : 0;
        ++n;
      }
      const auto& g = r.groups();
      std::cout << f << ": " << n << " rows, " << fmt(t1 - t0, 3) << " s, "
                << fmt(n > 1 ? static_cast<double>(n - 1) / (t1 - t0) : 0.0, 1) << " Hz mean, largest gap "
                << fmt(max_gap, 3) << " s, " << fixes << " visual fixes; groups:" << (g.vis ? " vis" : "")
                << (g.est ? " est" : "") << (g.ref ? " ref" : "") << (g.gt ? " gt" : "") << (g.event ? " event" : "")
                << "\n";
    }
  });

  std::string join_log, join_truth, join_out;
  auto* ljoin = log->add_subcommand("add-truth", "Add the emulator's ground truth (emulate --truth) to a log flown against it");
  ljoin->add_option("FILE", join_log, "flight log `colibri fly` wrote")->required();
  ljoin->add_option("--truth", join_truth, "the emulator's own log of that flight")->required();
  ljoin->add_option("--out", join_out, "flight log to write (atomically), with the gt columns")->required();
  ljoin->callback([&] {
    // 0.5 ms: navdata carries its time to the microsecond, and packets are 5 ms apart.
    const FlightLog joined = with_truth(read_log(join_log), read_log(join_truth), 5e-4);
    ensure_parent_dir(join_out);
    write_log(join_out, joined);
    std::cout << "wrote " << join_out << ": " << joined.rows.size() << " rows with ground truth\n";
  });

  // simulate
  auto* simulate = app.add_subcommand("simulate", "Fly the bundled simulator (docs/simulator.md)");
  simulate->require_subcommand(0, 1);
  std::string mission_name, fly_params, fly_out;
  simflight::SimulateOptions fly_sim;
  flight::FlightOptions fly_opt;
  bool fly_no_wind = false, no_gate = false, no_late = false, no_model = false, no_heading = false, geometric = false;
  std::string delay_comp = "vertical";
  std::vector<double> vision_off;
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
  simulate->add_option("--delay-compensation", delay_comp,
                       "predict over the input delays for: none (the paper's law as printed), vertical (z and yaw) or all")
      ->capture_default_str();
  simulate->add_flag("--no-heading-bias", no_heading, "navdata yaw as reported, not corrected from the mark's heading (the paper)");
  simulate->add_flag("--geometric", geometric, "no rendering: the simulator's geometric fixes instead of the marker vision (fast)");
  simulate->add_option("--vision-off", vision_off, "hide the mark from FROM to TO s of mission time")->expected(2)->delimiter(',');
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
    if (delay_comp == "none") fly_opt.delay_compensation = {.horizontal = false, .z = false, .yaw = false};
    else if (delay_comp == "vertical") fly_opt.delay_compensation = {.horizontal = false, .z = true, .yaw = true};
    else if (delay_comp == "all") fly_opt.delay_compensation = {.horizontal = true, .z = true, .yaw = true};
    else throw InputError("--delay-compensation: unknown value \"" + delay_comp + "\" (expected none, vertical or all)");
    fly_opt.estimator.heading_bias = !no_heading;
    fly_sim.render = !geometric;
    if (!vision_off.empty()) {
      if (!(vision_off[1] > vision_off[0])) throw InputError("--vision-off: TO must be after FROM");
      fly_opt.vision_off = flight::TimeWindow{vision_off[0], vision_off[1]};
    }
    ensure_parent_dir(fly_out);
    LogWriter w(fly_out, flight::flight_log_groups());
    const auto sum = simflight::simulate_mission(p, *mission, fly_sim, fly_opt, &w);
    w.close();
    std::cout << "flew " << mission->name() << " for " << fmt(fly_opt.duration_s, 1) << " s: " << sum.cycles << " cycles, "
              << sum.filter.fixes << " visual fixes (" << sum.filter.fixes_rejected << " gated out), " << sum.saturated
              << " cycles saturated, " << sum.safety_hovers << " safety hovers";
    if (fly_sim.render) std::cout << "; " << sum.images << " images, " << sum.bad_observations << " without a fix";
    std::cout << "; wrote " << fly_out << "\n";
  });
  ExciteArgs ex;
  auto* excite = simulate->add_subcommand("excite", "Identification flight: a pilot holds the room, excitation on all four commands");
  add_excite_flags(excite, ex, true);
  excite->callback([&] {
    const auto sum = run_excite(ex);
    std::cout << excite_summary_text(sum, ex.out, ex.plant.c_str());
  });

  std::vector<double> pose;
  std::string render_out, render_params;
  std::uint64_t render_seed = 1;
  auto* render = simulate->add_subcommand("render", "Render one front-camera image of the mark from a pose");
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
    const auto& s = require_section(p.sim, p, "sim", "simulate render");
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

  // ident
  std::vector<std::string> ident_logs, validate_logs;
  std::string ident_out, ident_params, ident_report, ident_loss = "huber", ident_start = "paper";
  ident::IdentOptions io;
  auto* idc = app.add_subcommand("ident", "Identify K1..K8 and the input delays of model (2)/(3) from flight logs (docs/ident.md)");
  idc->add_option("LOG", ident_logs, "training flight logs (fitted jointly)")->required();
  idc->add_option("--out", ident_out, "parameter file to write (atomically): --params with its model section replaced")->required();
  idc->add_option("--params", ident_params, "base parameter file (default: colibri params defaults)");
  idc->add_option("--validate", validate_logs, "held-out flight logs to compute the figures on");
  idc->add_option("--report", ident_report, "directory for report.md and the Fig. 2 plots (PNG, SVG; needs gnuplot)");
  idc->add_option("--loss", ident_loss, "robust loss on each sample: huber, cauchy or none")->capture_default_str();
  idc->add_option("--loss-scale", io.loss_scale, "robust loss scale, in noise standard deviations")->capture_default_str();
  idc->add_option("--window", io.window_s, "multiple-shooting window, s")->capture_default_str();
  idc->add_option("--delay-max", io.delay_max_s, "largest input delay searched, s")->capture_default_str();
  idc->add_option("--start", ident_start, "where K1..K8 start: paper (its values), ones (all 1) or params (the --params file's)")
      ->capture_default_str();
  idc->callback([&] {
    io.loss = ident::parse_loss(ident_loss);
    Params p = load_params(ident_params);
    if (ident_start == "ones") io.k_start = Vec8::Ones();
    else if (ident_start == "params") {
      if (ident_params.empty()) throw InputError("--start params needs --params FILE (the constants to start from)");
      if (!p.model) throw InputError(ident_params + ": --start params needs a model section");
      io.k_start = p.model->K;
    }
    else if (ident_start != "paper")
      throw InputError("--start: unknown start \"" + ident_start + "\" (expected paper, ones or params)");
    io.validate();
    // Read and hash every input before any work, so bad input fails before anything is written.
    std::vector<FlightLog> train, valid;
    std::vector<InputRecord> inputs;
    for (const auto& f : ident_logs) {
      train.push_back(read_log(f));
      inputs.push_back({f, sha256_file(f)});
    }
    for (const auto& f : validate_logs) {
      valid.push_back(read_log(f));
      inputs.push_back({f, sha256_file(f)});
    }
    ensure_parent_dir(ident_out);
    const auto r = ident::identify(train, io);
    std::optional<ident::Figures> vf;
    std::vector<ident::Segment> vsegs;
    if (!valid.empty()) {
      vsegs = ident::make_segments(valid, io.eval_gap_s, 0.0, 10);
      vf = ident::evaluate(vsegs, r.model);
    }
    for (const auto& w : r.warnings) std::cerr << "colibri: warning: " << w << "\n";
    ModelParams m = r.model;
    ModelGains<double> sg;
    for (int i = 0; i < 8; ++i) sg(i) = r.sigma_K[static_cast<std::size_t>(i)];
    m.sigma_K = sg;
    p.model = m;
    p.meta = new_meta(cmdline, inputs);
    static const char* ch[4] = {"vx", "vy", "z", "yaw"};
    for (std::size_t a = 0; a < 4; ++a) {
      p.meta.figures.emplace_back(std::string("fit_pct_train_") + ch[a], r.train[a].nrmse_fit_pct);
      if (vf) p.meta.figures.emplace_back(std::string("fit_pct_validate_") + ch[a], (*vf)[a].nrmse_fit_pct);
      if (r.train[a].has_10s) p.meta.figures.emplace_back(std::string("fit10s_pct_train_") + ch[a], r.train[a].fit_10s_pct);
      if (vf && (*vf)[a].has_10s)
        p.meta.figures.emplace_back(std::string("fit10s_pct_validate_") + ch[a], (*vf)[a].fit_10s_pct);
    }
    if (!ident_report.empty()) {
      const auto segs = vsegs.empty() ? ident::make_segments(train, io.eval_gap_s, 0.0, 10) : vsegs;
      std::size_t longest = 0;
      for (std::size_t i = 1; i < segs.size(); ++i)
        if (segs[i].t.size() > segs[longest].t.size()) longest = i;
      const std::string label = std::string(vsegs.empty() ? "training flight " : "validation flight ") +
                                std::filesystem::path(segs[longest].source).filename().string();
      report::write_ident_report(ident_report, r, vf, segs[longest], label, cmdline);
    }
    write_params(ident_out, p);
    std::cout << report::ident_table(r, vf);
    std::cout << "wrote " << ident_out << (ident_report.empty() ? "" : " and " + ident_report + "/report.md") << "\n";
  });

  // tune
  auto* tune = app.add_subcommand("tune", "Tune the parameter file with NLopt (docs/tuning.md)");
  tune->require_subcommand(1);
  std::vector<std::string> tune_logs;
  std::string tune_params, tune_out, tune_objective = "truth";
  tuning::FilterTuningOptions tfo;
  auto* tfilter = tune->add_subcommand("filter", "Tune the filter's standard deviations by replaying logs through the runtime's filter");
  tfilter->add_option("LOG", tune_logs, "flight logs (the runtime's, or any with navdata, commands and fixes)")->required();
  tfilter->add_option("--params", tune_params, "parameter file to start from (model and filter sections)")->required();
  tfilter->add_option("--out", tune_out, "parameter file to write (atomically): --params with its filter section tuned")->required();
  tfilter->add_option("--objective", tune_objective, "truth (RMSE against gt_* columns) or nll (innovations' likelihood)")
      ->capture_default_str();
  tfilter->add_option("--algorithm", tfo.algorithm, "NLopt derivative-free algorithm")->capture_default_str();
  tfilter->add_option("--max-evals", tfo.max_evaluations, "largest number of candidates")->capture_default_str();
  tfilter->add_option("--consistency-weight", tfo.consistency_weight,
                      "truth objective: m per squared log ratio of the planar navdata's and the fixes' NIS (0: the RMSE alone)")
      ->capture_default_str();
  tfilter->callback([&] {
    tfo.objective = tuning::parse_objective(tune_objective);
    tfo.validate();
    Params p = read_params(tune_params);
    std::vector<FlightLog> logs;
    std::vector<InputRecord> inputs{{tune_params, sha256_file(tune_params)}};
    for (const auto& f : tune_logs) {
      logs.push_back(read_log(f));
      inputs.push_back({f, sha256_file(f)});
    }
    ensure_parent_dir(tune_out);
    const auto r = tuning::tune_filter(logs, p, tfo);
    auto line = [](const char* name, const tuning::ReplayFigures& f) {
      std::ostringstream o;
      o << name << ": ";
      if (f.has_truth)
        o << "position RMSE " << fmt(f.position_rmse, 4) << " m, z " << fmt(f.z_rmse, 4) << " m, yaw " << fmt(f.yaw_rmse, 4)
          << " rad; NEES mean " << fmt(f.nees.mean, 2) << " (95 % band " << fmt(f.nees.mean_lo, 2) << "-" << fmt(f.nees.mean_hi, 2)
          << ", " << fmt(100 * f.nees.share_in_band, 1) << " % of samples in band); ";
      o << "navdata NIS mean " << fmt(f.nav_nis.mean, 2) << " (band " << fmt(f.nav_nis.mean_lo, 2) << "-" << fmt(f.nav_nis.mean_hi, 2)
        << ", " << fmt(100 * f.nav_nis.share_in_band, 1) << " % in band; z " << fmt(f.nav_z_nis.mean, 2) << " of 1, yaw and velocity "
        << fmt(f.nav_planar_nis.mean, 2) << " of 3), visual NIS mean " << fmt(f.fix_nis.mean, 2) << " (band "
        << fmt(f.fix_nis.mean_lo, 2) << "-" << fmt(f.fix_nis.mean_hi, 2) << ", " << fmt(100 * f.fix_nis.share_in_band, 1)
        << " % in band); nll " << fmt(f.nll, 4) << "\n";
      return o.str();
    };
    p.filter = r.tuned;
    p.meta = new_meta(cmdline, inputs);
    add_tuning_figures(p.meta, r.evaluations, r.cost_before, r.cost_after);
    if (tfo.objective == tuning::Objective::kTruth) p.meta.figures.emplace_back("consistency_weight", tfo.consistency_weight);
    p.meta.figures.emplace_back("navdata_nis_mean_after", r.after.nav_nis.mean);
    p.meta.figures.emplace_back("fix_nis_mean_after", r.after.fix_nis.mean);
    for (const auto& v : tuning::filter_tuning_values()) {
      p.meta.figures.emplace_back(std::string("bound_lo_") + v.name, v.lo);
      p.meta.figures.emplace_back(std::string("bound_hi_") + v.name, v.hi);
    }
    write_params(tune_out, p);
    std::cout << line("before", r.before) << line("after", r.after) << "objective " << tune_objective << ": "
              << fmt(r.cost_before, 5) << " -> " << fmt(r.cost_after, 5) << " in " << r.evaluations << " candidates, " << r.replays << " replays ("
              << tfo.algorithm << "); wrote " << tune_out << "\n";
  });

  std::string gains_params, gains_out, gains_missions = "circle,eight,waypoints", gains_seeds = "1-4";
  tuning::GainTuningOptions tgo;
  auto* tgains = tune->add_subcommand("gains", "Tune kp and kd in closed-loop simulation over missions and seeds");
  tgains->add_option("--params", gains_params, "parameter file to start from (model and controller sections)")->required();
  tgains->add_option("--out", gains_out, "parameter file to write (atomically): --params with its controller tuned")->required();
  tgains->add_option("--missions", gains_missions, "comma-separated builtins or mission files")->capture_default_str();
  tgains->add_option("--seeds", gains_seeds, "seeds, as A-B or a comma list (every candidate flies the same ones)")
      ->capture_default_str();
  tgains->add_option("--plant", tgo.plant, "linear (the model in --params) or ardrone")->capture_default_str();
  tgains->add_option("--algorithm", tgo.algorithm, "NLopt derivative-free algorithm (LN_* local, GN_* global)")->capture_default_str();
  tgains->add_option("--max-evals", tgo.max_evaluations, "largest number of candidates")->capture_default_str();
  tgains->add_option("--duration", tgo.duration_s, "s flown per mission and seed")->capture_default_str();
  tgains->callback([&] {
    tgo.missions.clear();
    std::stringstream ms(gains_missions);
    for (std::string m; std::getline(ms, m, ',');)
      if (!m.empty()) tgo.missions.push_back(m);
    tgo.seeds = parse_seeds(gains_seeds);
    tgo.validate();
    Params p = read_params(gains_params);
    const InputRecord input{gains_params, sha256_file(gains_params)};  // hashed as read, before the minutes of tuning
    ensure_parent_dir(gains_out);
    static std::atomic<bool> stop{false};
    tgo.stop = &stop;
    std::signal(SIGINT, [](int) { stop = true; });
    const auto r = tuning::tune_gains(p, tgo, [](const tuning::GainTuningProgress& pr) {
      std::cerr << "\rtune gains: " << pr.evaluations << "/" << pr.max_evaluations << " candidates, best " << fmt(pr.best, 5)
                << ", " << fmt(pr.elapsed_s, 0) << " s elapsed, about " << fmt(pr.remaining_s, 0) << " s left   " << std::flush;
    });
    std::signal(SIGINT, SIG_DFL);
    std::cerr << "\n";
    p.controller = r.tuned;
    p.meta = new_meta(cmdline, {input});
    add_tuning_figures(p.meta, r.evaluations, r.cost_before, r.cost_after);
    p.meta.figures.emplace_back("absolute_cost_before", r.absolute_before);
    p.meta.figures.emplace_back("absolute_cost_after", r.absolute_after);
    for (std::size_t i = 0; i < tgo.seeds.size(); ++i)
      p.meta.figures.emplace_back("seed_" + std::to_string(i + 1), static_cast<double>(tgo.seeds[i]));
    p.meta.figures.emplace_back("bound_kp_min", tuning::kKpMin);
    p.meta.figures.emplace_back("bound_kp_max", tuning::kKpMax);
    p.meta.figures.emplace_back("bound_kd_min", tuning::kKdMin);
    p.meta.figures.emplace_back("bound_kd_max", tuning::kKdMax);
    write_params(gains_out, p);
    std::cout << (r.stopped ? "stopped; best so far: " : "") << "cost " << fmt(r.cost_before, 5) << " -> " << fmt(r.cost_after, 5)
              << " (mean flight cost " << fmt(r.absolute_before, 5) << " -> " << fmt(r.absolute_after, 5) << ") in " << r.evaluations << " candidates (" << tgo.algorithm << "); kp " << fmt(r.tuned.kp(0), 2) << ", "
              << fmt(r.tuned.kp(1), 2) << ", " << fmt(r.tuned.kp(2), 2) << ", " << fmt(r.tuned.kp(3), 2) << "; kd "
              << fmt(r.tuned.kd(0), 2) << ", " << fmt(r.tuned.kd(1), 2) << ", " << fmt(r.tuned.kd(2), 2) << ", "
              << fmt(r.tuned.kd(3), 2) << "; wrote " << gains_out << "\n";
  });

  // report
  std::string report_log, report_out;
  double report_skip = 5.0;
  auto* report = app.add_subcommand("report", "Tables and figures of a flown mission (docs/runtime.md)");
  report->add_option("LOG", report_log, "flight log the runtime wrote")->required();
  report->add_option("--out", report_out, "directory for report.md and the figures")->required();
  report->add_option("--skip", report_skip, "settling time left out of the errors, s")->capture_default_str();
  report->callback([&] {
    if (!(report_skip >= 0)) throw InputError("--skip must be >= 0 s");
    const FlightLog fl = read_log(report_log);
    const auto figs = report::analyse(fl, report_skip);
    report::write_flight_report(report_out, fl, figs, report_skip, cmdline);
    std::cout << report::flight_table(figs) << "wrote " << (std::filesystem::path(report_out) / "report.md").string() << "\n";
  });

  // emulate
  emulator::EmulatorOptions emu;
  std::string emu_params, emu_mission;
  bool emu_no_wind = false, emu_no_video = false;
  std::vector<double> emu_silent, emu_freeze;
  auto* emulate = app.add_subcommand("emulate", "Run the simulator behind the AR.Drone's protocol on 127.0.0.1 (docs/real-drone.md)");
  emulate->add_option("--params", emu_params, "parameter file (default: colibri params defaults)");
  emulate->add_option("--plant", emu.plant, "linear or ardrone")->capture_default_str();
  emulate->add_option("--port-base", emu.port_base, "navdata port; video on +1, AT commands on +2")->capture_default_str();
  emulate->add_option("--seed", emu.seed, "master seed of every noise source")->capture_default_str();
  emulate->add_option("--mission", emu_mission, "place the landed drone where this mission starts");
  emulate->add_option("--duration", emu.duration_s, "s to run (0: until Ctrl-C)")->capture_default_str();
  emulate->add_option("--battery", emu.battery_percent, "battery at start, %")->capture_default_str();
  emulate->add_flag("--no-wind", emu_no_wind, "still air");
  emulate->add_flag("--no-video", emu_no_video, "no camera stream");
  emulate->add_option("--navdata-loss", emu.faults.navdata_loss, "probability a navdata packet is lost")->capture_default_str();
  emulate->add_option("--navdata-latency", emu.faults.navdata_latency_s, "s added to every navdata packet")->capture_default_str();
  emulate->add_option("--navdata-jitter", emu.faults.navdata_jitter_s, "s of uniform spread on top")->capture_default_str();
  emulate->add_option("--navdata-reorder", emu.faults.navdata_reorder, "probability a packet swaps with the next")->capture_default_str();
  emulate->add_option("--navdata-corrupt", emu.faults.navdata_corrupt, "probability a packet gets a flipped byte")->capture_default_str();
  emulate->add_option("--burst-every", emu.faults.burst_every_s, "s between navdata slow-downs (0: none)")->capture_default_str();
  emulate->add_option("--burst-length", emu.faults.burst_s, "s each slow-down lasts")->capture_default_str();
  emulate->add_option("--burst-rate", emu.faults.burst_rate_hz, "navdata rate during a slow-down, Hz")->capture_default_str();
  emulate->add_option("--navdata-silent", emu_silent, "no navdata from FROM to TO s")->expected(2)->delimiter(',');
  emulate->add_option("--video-freeze", emu_freeze, "no video frame from FROM to TO s")->expected(2)->delimiter(',');
  emulate->add_flag("--lockstep", emu.lockstep,
                    "no wall clock: step only when `colibri fly --lockstep` has answered each navdata packet (the same flight on every run)");
  emulate->add_option("--truth", emu.truth_log, "write the emulator's own flight log here: navdata as measured, command applied, ground truth");
  emulate->callback([&] {
    Params p = load_params(emu_params);
    emu.wind = !emu_no_wind;
    emu.video = !emu_no_video;
    if (!emu_mission.empty()) emu.set_mission(*missions::load(emu_mission));
    if (!emu_silent.empty()) emu.faults.navdata_silent_from_s = emu_silent[0], emu.faults.navdata_silent_to_s = emu_silent[1];
    if (!emu_freeze.empty()) emu.faults.video_freeze_from_s = emu_freeze[0], emu.faults.video_freeze_to_s = emu_freeze[1];
    emu.validate();
    static std::atomic<bool> stop{false};
    std::signal(SIGINT, [](int) { stop = true; });
    std::signal(SIGTERM, [](int) { stop = true; });
    const emulator::EmulatorStats st = emulator::run_emulator(p, emu, stop, [&] {
      std::cerr << "emulate: AR.Drone on " << emu.host << ", navdata " << emu.port_base << ", video " << emu.port_base + 1 << ", AT "
                << emu.port_base + 2 << (emu.lockstep ? "; lockstep: steps only for colibri fly --lockstep" : "")
                << (emu.duration_s > 0 ? "" : "; Ctrl-C stops") << "\n";
    });
    std::cout << "emulated: " << st.at_commands << " AT commands (" << st.at_errors << " malformed, " << st.at_out_of_sequence
              << " out of sequence), " << st.navdata_sent
              << " navdata packets sent (" << st.navdata_dropped << " dropped), " << st.frames_sent << " video frames, "
              << st.take_offs << " take-offs, " << st.landings << " landings, " << st.watchdog_hovers << " watchdog hovers\n";
  });

  // fly
  std::string real_mission, real_params, real_out;
  flight::ArdroneLinkOptions real_link;
  flight::FlightOptions real_opt;
  std::vector<double> real_box;
  auto* flyc = app.add_subcommand("fly", "Fly a mission on an AR.Drone 2.0 (or the emulator): take off, fly, land (docs/real-drone.md)");
  flyc->add_option("MISSION", real_mission, "hover, waypoints, circle, eight or a mission file")->required();
  flyc->add_option("--params", real_params, "parameter file (model, filter, controller, camera, marker)")->required();
  flyc->add_option("--drone", real_link.host, "the drone's IPv4 address")->capture_default_str();
  flyc->add_option("--port-base", real_link.port_base, "navdata port; video on +1, AT commands on +2")->capture_default_str();
  flyc->add_option("--out", real_out, "flight log to write")->required();
  flyc->add_option("--duration", real_opt.duration_s, "mission time flown, s (default: the mission's length)");
  flyc->add_option("--box", real_box, "xmin,xmax,ymin,ymax,zmin,zmax (m): outside, hover and land")->expected(6)->delimiter(',');
  flyc->add_flag("--lockstep", real_link.lockstep, "against `colibri emulate --lockstep` on 127.0.0.1: the same flight on every run, as fast as it computes");
  flyc->callback([&] {
    const Params p = read_params(real_params);
    const auto mission = missions::load(real_mission);
    if (flyc->count("--duration") == 0) real_opt.duration_s = mission->duration();
    if (!real_box.empty()) {
      real_opt.safety.box = flight::Box{Vec3(real_box[0], real_box[2], real_box[4]), Vec3(real_box[1], real_box[3], real_box[5])};
    }
    real_opt.vision_thread = !real_link.lockstep;  // lockstep: each image before the packet that announces it
    real_opt.validate();
    ensure_parent_dir(real_out);
    static flight::ArdroneLink* active = nullptr;
    flight::ArdroneLink link(real_link);
    active = &link;
    auto on_signal = [](int) {
      if (active) active->stop();
    };
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    LogGroups groups = flight::flight_log_groups();
    groups.gt = false;  // a real drone has no ground truth
    LogWriter w(real_out, groups);
    std::cerr << "fly: taking off\n";
    link.take_off();
    std::cerr << "fly: flying " << mission->name() << " for " << fmt(real_opt.duration_s, 1) << " s; Ctrl-C lands\n";
    flight::FlightSummary sum;
    try {
      sum = flight::fly(link, *mission, p, real_opt, &w);
    } catch (...) {
      link.land();
      throw;
    }
    link.land();
    if (!link.realtime())
      std::cerr << "fly: note: no real-time scheduling for the control loop (needs CAP_SYS_NICE, or root); cycles may "
                   "have waited for the video threads\n";
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    active = nullptr;
    w.close();
    const std::string reason = !link.end_reason().empty() ? link.end_reason() : sum.end_reason;
    const auto ls = link.stats();
    std::cout << (reason.empty() ? "flew " : "landed early (" + reason + "): flew ") << mission->name() << ": " << sum.cycles
              << " cycles, " << sum.filter.fixes << " visual fixes from " << ls.images << " images, navdata lost " << ls.lost
              << ", rejected " << ls.navdata_rejected << ", " << sum.safety_hovers << " safety hovers; wrote " << real_out << "\n";
  });

  // import
  std::string capture_file, capture_out;
  capture::CaptureOptions capture_opt;
  auto* import = app.add_subcommand("import", "Turn a capture (tcpdump, Wireshark) of a session with an AR.Drone into a flight log");
  import->add_option("CAPTURE", capture_file, "pcap file")->required();
  import->add_option("--out", capture_out, "flight log to write (atomically)")->required();
  import->add_option("--navdata-port", capture_opt.navdata_port, "UDP port the drone sends navdata from")->capture_default_str();
  import->add_option("--at-port", capture_opt.at_port, "UDP port the drone takes AT commands on")->capture_default_str();
  import->callback([&] {
    const capture::ImportedCapture c = capture::import_capture(capture_file, capture_opt);
    ensure_parent_dir(capture_out);
    write_log(capture_out, c.log);
    const capture::CaptureStats& s = c.stats;
    std::cout << c.log.rows.size() << " navdata samples over " << fmt(c.log.rows.back().t, 2) << " s from " << s.frames
              << " frames; navdata lost " << s.sequence.lost << ", reordered " << s.sequence.reordered << ", duplicated "
              << s.sequence.duplicates << ", rejected " << s.navdata_rejected << "; " << s.pcmd << " AT*PCMD in "
              << s.at_datagrams << " datagrams (" << s.at_errors << " malformed)"
              << (s.pcmd ? "" : "; no commands: u_* left empty, ident will refuse this log") << "; wrote " << capture_out << "\n";
    if (!s.first_rejection.empty()) std::cerr << "first rejected navdata: " << s.first_rejection << "\n";
  });

  // navdata
  auto* navdata = app.add_subcommand("navdata", "AR.Drone navdata (docs/real-drone.md)");
  navdata->require_subcommand(1);
  std::string navdata_file;
  auto* ndecode = navdata->add_subcommand("decode", "Print the packets of a file (one or more back to back) as JSON lines");
  ndecode->add_option("FILE", navdata_file, "navdata packets as received on UDP 5554")->required();
  ndecode->callback([&] {
    const std::vector<std::uint8_t> bytes = read_file_bytes(navdata_file);
    std::size_t at = 0;
    std::string out;  // printed whole: a bad packet further on leaves nothing half-written
    for (int n = 1; at < bytes.size(); ++n) {
      try {
        const ardrone::NavdataPacket p = ardrone::decode_navdata(std::span<const std::uint8_t>(bytes).subspan(at));
        out += ardrone::navdata_json(p) + "\n";
        at += p.size;
      } catch (const InputError& e) {
        throw InputError(navdata_file + ": packet " + std::to_string(n) + " at file byte " + std::to_string(at) + ": " + e.what());
      }
    }
    std::cout << out;
  });

  // vision
  auto* vision = app.add_subcommand("vision", "The visual mark (docs/marker.md)");
  vision->require_subcommand(1);
  std::string svg_out, svg_params;
  auto* marker = vision->add_subcommand("marker", "Write a printable drawing of the mark, to scale (SVG)");
  marker->add_option("--out", svg_out, "SVG file to write")->required();
  marker->add_option("--params", svg_params, "parameter file (default: colibri params defaults)");
  marker->callback([&] {
    const Params p = load_params(svg_params);
    ensure_parent_dir(svg_out);
    write_file_atomic(svg_out, marker_svg(require_section(p.marker, p, "marker", "vision marker")));
  });

  std::vector<std::string> locate_images;
  std::string locate_params, locate_annotate;
  std::vector<double> locate_attitude{0.0, 0.0, 0.0};
  bool locate_json = false;
  auto* locate = vision->add_subcommand("locate", "Find the mark in images and print each fix, or why there is none");
  locate->add_option("IMAGE", locate_images, "front-camera image(s), any format OpenCV reads")->required();
  locate->add_option("--params", locate_params, "parameter file (camera and marker sections; default: colibri params defaults)");
  locate->add_option("--attitude", locate_attitude, "roll,pitch,yaw of the drone at capture, rad (navdata)")
      ->expected(3)
      ->delimiter(',')
      ->capture_default_str();
  locate->add_option("--annotate", locate_annotate,
                     "write an annotated copy (blobs, matched ids, reprojected points); with several images, "
                     "each image's name is appended to this one's stem");
  locate->add_flag("--json", locate_json, "one JSON object per line: image, ok, x, y, z, yaw, reason");
  locate->callback([&] {
    const Params p = load_params(locate_params);
    const auto& cam = require_section(p.camera, p, "camera", "vision locate");
    const auto& mk = require_section(p.marker, p, "marker", "vision locate");
    if (!locate_annotate.empty()) ensure_parent_dir(locate_annotate);
    // Read every image before writing anything.
    std::vector<cv::Mat> images;
    for (const auto& f : locate_images) {
      if (!std::filesystem::is_regular_file(f)) throw InputError(f + ": no such image file");
      cv::Mat m = cv::imread(f, cv::IMREAD_COLOR);
      if (m.empty()) throw InputError(f + ": not an image OpenCV can read");
      images.push_back(m);
    }
    for (std::size_t i = 0; i < images.size(); ++i) {
      const auto obs = vision::locate_mark(images[i], locate_attitude[0], locate_attitude[1], locate_attitude[2], cam, mk);
      if (locate_json) {
        std::cout << "{\"image\": " << json_string(locate_images[i]) << ", \"ok\": " << (obs.ok ? "true" : "false");
        if (obs.ok)
          std::cout << ", \"x\": " << format_double(obs.p_w_b(0)) << ", \"y\": " << format_double(obs.p_w_b(1))
                    << ", \"z\": " << format_double(obs.p_w_b(2)) << ", \"yaw\": " << format_double(obs.yaw_from_mark)
                    << ", \"reason\": null}\n";
        else
          std::cout << ", \"x\": null, \"y\": null, \"z\": null, \"yaw\": null, \"reason\": " << json_string(obs.reason) << "}\n";
      } else if (obs.ok) {
        std::cout << locate_images[i] << ": x " << fmt(obs.p_w_b(0)) << " m, y " << fmt(obs.p_w_b(1)) << " m (z "
                  << fmt(obs.p_w_b(2)) << " m, yaw " << fmt(obs.yaw_from_mark) << " rad from the mark; reprojection "
                  << fmt(obs.reprojection_rms_px, 2) << " px RMS)\n";
      } else {
        std::cout << locate_images[i] << ": no fix: " << obs.reason << "\n";
      }
      if (!locate_annotate.empty()) {
        std::filesystem::path out(locate_annotate);
        if (images.size() > 1)
          out = out.parent_path() / (out.stem().string() + "_" + std::filesystem::path(locate_images[i]).stem().string() +
                                     out.extension().string());
        cv::Mat a = images[i].clone();
        vision::annotate(a, obs);
        std::vector<uchar> buf;
        if (!cv::imencode(out.extension().string().empty() ? ".png" : out.extension().string(), a, buf))
          throw InputError(out.string() + ": cannot encode an image of this type");
        write_file_atomic(out, std::string(buf.begin(), buf.end()));
      }
    }
  });

  // demo
  std::string demo_dir = "out/demo";
  std::uint64_t demo_seed = 1;
  auto* demo = app.add_subcommand(
      "demo", "The main job: identification flights, identification, the paper's four experiments flown and reported");
  demo->add_option("--dir", demo_dir, "where the outputs go")->capture_default_str();
  demo->add_option("--seed", demo_seed, "seed of the experiments' flights")->capture_default_str();
  bool demo_in_process = false;
  demo->add_flag("--in-process", demo_in_process,
                 "fly the experiments in the in-process simulator (colibri simulate) instead of against the emulator");
  demo->callback([&] { run_demo(demo_dir, demo_seed, demo_in_process, cmdline); });

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "colibri: " << e.what() << " (see --help)\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << "colibri: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "colibri: failed: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace colibri::apps
